#pragma once
// The sweep loop: every run of a SweepFile that is not done yet goes to an Executor; each
// result is recorded (and the file rewritten) the moment it arrives; a progress line on stderr
// shows runs done, failed, running and the estimated time left.
//
// Resuming: runs already recorded as done are never started again. Failed runs are retried
// on a resume only with RunOptions::retry_failed (their error stays on record otherwise).
// SIGINT / SIGTERM: no new runs start, the running ones are killed (their results are lost
// and they run again on a resume), the file holds every result recorded so far, and run()
// throws Interrupted.
#include <filesystem>
#include <stdexcept>
#include <string>

#include "sweep/executor.h"
#include "sweep/sweep_file.h"

namespace seedsim::sweep {

struct RunOptions {
  std::filesystem::path work_dir;  ///< run directories go here (run_<i>)
  bool keep_run_dirs = false;
  bool retry_failed = false;
  bool progress = true;
  int threads_per_run = 1;
  std::string label = "sweep";
};

struct RunStats {
  std::size_t total = 0, done_before = 0, started = 0, done = 0, failed = 0;
};

struct Interrupted : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// The job of run `run` (command line as in sweep.h).
Job make_job(const SweepSpec& spec, std::size_t run, const RunOptions& o);

/// Runs every pending run of `file` on `exec`. Returns the counts of this session.
RunStats run_sweep(SweepFile& file, Executor& exec, const RunOptions& o);

}  // namespace seedsim::sweep
