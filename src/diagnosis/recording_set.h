#pragma once
// A recording set as ../shared/recordings/FORMAT.md defines it, read strictly: a folder with
// experiment.toml and one CSV per recording. Every problem is an InputError naming the file and
// the line (an unknown key, a missing required key, a negative speed or mass, a missing file, a
// non-numeric cell, a short row, time going backwards). Nothing is guessed.
//
// This is the one data model of a recording set, with its reader and its writer, in a library
// of its own (seedsim_recording: toml++ and seedsim_io's CSV helpers, no Bullet), linked by the
// diagnosis and by the scenarios (scenarios/common/recording.{h,cpp} is a thin adapter from the
// scenarios' rows to this model, so every set the project writes goes through
// write_recording_set).
//
// Columns are converted to SI on reading (s, m, N); angles stay in degrees (FORMAT.md accepts
// no other angle unit).
#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace seedsim::diag {

enum class Kind { compression, drop, slide, repose };
const char* to_string(Kind k);

struct Recording {
  Kind kind = Kind::compression;
  std::string file;               ///< CSV name as written in the manifest
  std::filesystem::path path;     ///< resolved path
  std::size_t manifest_line = 0;  ///< line of the [[recording]] header in experiment.toml
  int trial = 1;                  ///< replicate number (compression, drop)
  // compression
  double probe_speed_mm_s = 0.0;  ///< (unit: mm/s)
  double max_depth_mm = 0.0;      ///< (unit: mm)
  // drop
  double drop_height_mm = 0.0;  ///< lowest point of the seed above the soil at release (unit: mm)
  double frame_rate_hz = 0.0;   ///< (unit: Hz)
  // slide
  double tilt_rate_deg_s = 0.0;  ///< (unit: deg/s)
  // repose
  double cylinder_diameter_mm = 0.0;  ///< (unit: mm)
  double lift_speed_mm_min = 0.0;     ///< (unit: mm/min)
  double seed_mass_kg = 0.0;          ///< (unit: kg)
  double soil_mass_kg = 0.0;          ///< (unit: kg)

  // ---- data, SI ----------------------------------------------------------------------------
  std::vector<double> time;          ///< compression, drop (unit: s)
  std::vector<double> displacement;  ///< compression: probe travel past first touch (unit: m)
  std::vector<double> force;         ///< compression: + into the soil (unit: N)
  std::vector<double> x, z;          ///< drop: centroid, z up from the soil surface (unit: m)
  std::vector<int> trials;           ///< slide, repose: trial per row
  std::vector<double> angle_deg;     ///< slide: slip angle; repose: angle of repose (unit: deg)
  /// slide, simulated only: no seed slipped, and angle_deg holds the tilt they held to
  /// (full_scenario.cpp censor_slide), a lower bound on the slip angle
  bool censored = false;
  std::vector<std::size_t> lines;     ///< CSV line of each row (for messages)
  std::vector<std::string> comments;  ///< written as "# ..." lines before the CSV header
};

struct RecordingSet {
  std::filesystem::path dir;
  std::string name;
  std::string seed;
  double seed_mass_g = 0.0;             ///< 0 when not given (unit: g)
  double soil_moisture_percent = -1.0;  ///< < 0 when not given (unit: %)
  std::vector<Recording> recordings;
};

/// The field of `r` that holds the manifest's numeric key `key` (every FORMAT.md key but `kind`,
/// `file` and `trial`, whichever kind it belongs to), or nullptr when `key` is none of them.
double* numeric_key(Recording& r, std::string_view key);

/// Reads <dir>/experiment.toml and every CSV it names. Throws seedsim::InputError.
RecordingSet read_recording_set(const std::filesystem::path& dir);

/// One recording set of several, e.g. lab sessions of the same seed and soil, or a condition
/// recorded later: the recordings of every set in order (a file name an earlier set uses is
/// replaced by the file's path), the first set's folder and name. The
/// sets must describe the same seed (experiment.seed, seed_mass_g and soil_moisture_percent
/// alike where given); otherwise a seedsim::InputError names the set that differs and the key.
RecordingSet merge_recording_sets(const std::vector<RecordingSet>& sets);

/// Reads one CSV of the given kind into `r` (its data fields). Throws seedsim::InputError.
void read_recording_csv(const std::filesystem::path& file, Recording& r);

/// Writes a recording set in the same format (used by `synthesize` and, through
/// scenarios/common/recording.h, by the scenarios); the manifest carries the kind's required
/// keys only, the CSVs the columns time_s, displacement_mm, force_N, x_mm, z_mm, trial,
/// slip_angle_deg, angle_deg (10 significant digits) after each recording's comments.
/// `comment` goes to the top of experiment.toml.
void write_recording_set(const std::filesystem::path& dir, const RecordingSet& set,
                         const std::string& comment);

}  // namespace seedsim::diag
