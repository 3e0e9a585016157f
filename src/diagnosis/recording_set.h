#pragma once
// A recording set as ../shared/recordings/FORMAT.md defines it, read strictly: a folder with
// experiment.toml and one CSV per recording. Every problem is an InputError naming the file and
// the line (an unknown key, a missing required key, a negative speed or mass, a missing file, a
// non-numeric cell, a short row, time going backwards). Nothing is guessed.
//
// The reader lives here, in seedsim_diagnosis, because the diagnosis is its first user; it
// depends on toml++ and the standard library only, so other tools can link it without Bullet.
// scenarios/common/recording.{h,cpp} writes the same format from the full scenarios.
//
// Columns are converted to SI on reading (s, m, N); angles stay in degrees (FORMAT.md accepts
// no other angle unit).
#include <cstddef>
#include <filesystem>
#include <string>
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
  std::vector<std::size_t> lines;    ///< CSV line of each row (for messages)
};

struct RecordingSet {
  std::filesystem::path dir;
  std::string name;
  std::string seed;
  double seed_mass_g = 0.0;             ///< 0 when not given (unit: g)
  double soil_moisture_percent = -1.0;  ///< < 0 when not given (unit: %)
  std::vector<Recording> recordings;
};

/// Reads <dir>/experiment.toml and every CSV it names. Throws seedsim::InputError.
RecordingSet read_recording_set(const std::filesystem::path& dir);

/// Reads one CSV of the given kind into `r` (its data fields). Throws seedsim::InputError.
void read_recording_csv(const std::filesystem::path& file, Recording& r);

/// Writes a recording set in the same format (used by `synthesize`); the manifest carries the
/// kind's required keys only, the CSVs SI columns (time_s, displacement_mm, force_N, x_mm, z_mm,
/// trial, slip_angle_deg, angle_deg). `comment` goes to the top of experiment.toml.
void write_recording_set(const std::filesystem::path& dir, const RecordingSet& set,
                         const std::string& comment);

}  // namespace seedsim::diag
