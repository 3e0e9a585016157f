#pragma once
// Sweeps of simulations: one scenario run at every point of a design, with replicates, the
// results in one HDF5 file.
//
// A run is a child process of the scenario's executable (repose, slide, ..., identity_model)
// with the command line every scenario shares:
//
//   <exe> --preset P [--params S] [--contacts C] --set <fixed>... --set <factor>=<value>...
//         --set <seed_key>=<seed> --out <work>/run_<i> --summary <work>/run_<i>/summary.json
//         --quiet
//
// so parameters are set by name exactly as a user's --set does, a key the scenario does not
// know is refused by the scenario itself (the run fails with that sentence), and a crash of
// one run (a signal, an abort) cannot take the sweep down. Why processes and not threads: the
// scenarios are whole programs (they read presets, write files, install signal handlers), and
// a child's crash must be an error record, not the end of the sweep.
//
// Seeds: run i (point p, replicate r, i = p * replicates + r) gets seed base_seed + i, so
// every run, centre points and replicates included, is a distinct draw and repeated points
// estimate pure error. The same run index gives the same seed on any machine and any rank.
//
// Responses: every numeric top-level key of the scenario's JSON summary.
#include <Eigen/Dense>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace seedsim::sweep {

/// What to run and how: the fixed part of every run's command line.
struct ScenarioSpec {
  std::string name;                 ///< "repose", "slide", "identity", ... (recorded)
  std::filesystem::path exe;        ///< the executable (not part of the fingerprint)
  std::string preset = "ci";        ///< --preset
  std::string params;               ///< --params (empty: the preset's)
  std::string contacts;             ///< --contacts (empty: the scenario's default)
  std::vector<std::string> sets;    ///< fixed --set key=value overrides of every run
  std::string seed_key;             ///< config key that takes the run's seed; empty: none
  std::filesystem::path cache_dir;  ///< --cache-dir (empty: the scenario's default)
};

struct SweepSpec {
  ScenarioSpec scenario;
  std::vector<std::string> factor_keys;  ///< config key of each column of `points`
  Eigen::MatrixXd points;                ///< actual values, points x factors
  std::size_t replicates = 1;
  std::int64_t base_seed = 1;
  std::string label;  ///< free text (recorded), e.g. the design kind

  std::size_t run_count() const { return static_cast<std::size_t>(points.rows()) * replicates; }
  std::size_t point_of(std::size_t run) const { return run / replicates; }
  std::size_t replicate_of(std::size_t run) const { return run % replicates; }
  std::int64_t seed_of(std::size_t run) const { return base_seed + static_cast<std::int64_t>(run); }
  /// The --set assignments of run `run` (fixed ones first, then factors, then the seed).
  std::vector<std::string> assignments(std::size_t run) const;
  /// Canonical text of everything that defines the results; a resumed sweep must match it.
  std::string fingerprint() const;
  /// Throws std::invalid_argument naming the problem (no points, bad key, ...).
  void validate() const;
};

/// The seed key of a known scenario ("repose" -> "repose.fill_seed", "identity" ->
/// "identity.seed"); empty when the scenario has none.
std::string default_seed_key(const std::string& scenario);

/// A number as --set writes it: shortest text that reads back to the same double.
std::string format_value(double v);

enum class Status : std::int8_t { pending = 0, done = 1, failed = 2 };

struct RunResult {
  Status status = Status::pending;
  double wall_time_s = 0.0;    ///< of the child process (unit: s)
  std::string error;           ///< failed runs: what went wrong (the child's last stderr lines)
  std::string summary_json;    ///< done runs: the scenario's summary, verbatim
  std::int64_t finished = -1;  ///< order in which results were recorded (0, 1, ...)
};

/// Every numeric top-level value of a JSON summary (NaN for null); other values are skipped.
std::map<std::string, double> numeric_summary(const std::string& summary_json);

}  // namespace seedsim::sweep
