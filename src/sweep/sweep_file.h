#pragma once
// The sweep's HDF5 file: the spec, every run's status, error text, summary and responses.
//
// Layout (one file, h5dump-able; R runs, P points, K factors):
//   /                attributes: format "seedsim sweep v1", scenario, preset, params,
//                    contacts, seed_key, base_seed, replicates, label, fingerprint, producer
//   /factors         K strings: the config keys
//   /points          P x K doubles: actual values
//   /runs/point, /runs/replicate, /runs/seed      R int64
//   /runs/status     R int8: 0 pending, 1 done, 2 failed
//   /runs/finished   R int64: order in which the results were recorded (-1: pending)
//   /runs/wall_time_s R doubles
//   /runs/assignments, /runs/error, /runs/summary_json   R strings
//   /responses/<key> R doubles, one per numeric summary key (NaN: not done or not reported)
//
// Crash safety: the whole file is rewritten to "<file>.tmp" and renamed over the old one after
// every recorded run (rename is atomic on POSIX), so a SIGKILL at any moment leaves either the
// previous or the new complete file, never a torn one. The cost is a few milliseconds per run
// for sweeps of hundreds of runs: nothing next to a simulation. Only the parent (rank 0)
// writes.
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "sweep/sweep.h"

namespace seedsim::sweep {

class SweepFile {
 public:
  /// Opens `file` for `spec`: resumes it when it exists (throws std::runtime_error naming the
  /// file and the first line of the fingerprint that differs when it was made for another
  /// sweep), else starts empty. Nothing is written until record() or write().
  static SweepFile open(const std::filesystem::path& file, const SweepSpec& spec);
  /// Reads a file without a spec (for analysis and comparison).
  static SweepFile read(const std::filesystem::path& file);

  const SweepSpec& spec() const { return spec_; }
  const std::filesystem::path& path() const { return path_; }
  const std::vector<RunResult>& results() const { return results_; }
  std::size_t count(Status s) const;
  /// Stores run `run`'s result and rewrites the file atomically.
  void record(std::size_t run, RunResult r);
  void write() const;

  /// Response names seen in any done run, sorted.
  std::vector<std::string> response_names() const;
  /// One value per run (NaN where not done or not reported).
  std::vector<double> response(const std::string& name) const;
  /// Per point: mean over the done replicates (NaN when none is done).
  std::vector<double> point_means(const std::string& name) const;

 private:
  std::filesystem::path path_;
  SweepSpec spec_;
  std::vector<RunResult> results_;
  std::int64_t next_finished_ = 0;
};

/// Differences between two sweep files' results: status, error text and every response,
/// except the responses named in `ignore` (e.g. wall_time_s) and the recording order and wall
/// times. Empty when they agree bit for bit.
std::vector<std::string> compare_results(const SweepFile& a, const SweepFile& b,
                                         const std::vector<std::string>& ignore);

}  // namespace seedsim::sweep
