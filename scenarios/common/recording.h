#pragma once
// A recording set as ../shared/recordings/FORMAT.md defines it: a folder with experiment.toml
// and one CSV per recording, so a simulated experiment is read by the same tools as a lab one.
// The scenarios fill rows in the units of their column names; write() converts them to the one
// data model of a recording set (src/diagnosis/recording_set.h, library seedsim_recording) and
// writes through its writer, the same as `synthesize`.
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace seedsim::scenario {

struct Recording {
  std::string kind;  ///< compression, drop, slide, repose
  std::string file;  ///< CSV name inside the folder
  /// The kind's required keys in FORMAT.md's order, e.g. {"trial", 1}, {"probe_speed_mm_s", 1.0}.
  std::vector<std::pair<std::string, std::variant<std::int64_t, double>>> keys;
  std::vector<std::string> columns;       ///< with units: time_s, force_N, ...
  std::vector<std::vector<double>> rows;  ///< one value per column
  std::vector<std::string> comments;      ///< "# ..." lines before the header
};

struct RecordingSet {
  std::string name;                   ///< [experiment] name
  std::string seed;                   ///< a shipped seed shape or a mesh path
  double seed_mass_g = 0;             ///< optional; written when > 0
  double soil_moisture_percent = -1;  ///< optional; written when >= 0
  std::vector<Recording> recordings;
  /// Writes <dir>/experiment.toml and the CSV files (directory created) through
  /// diag::write_recording_set. Throws std::invalid_argument for a kind, key, column or unit
  /// that FORMAT.md does not have, seedsim::InputError for a file it cannot write.
  void write(const std::filesystem::path& dir) const;
};

}  // namespace seedsim::scenario
