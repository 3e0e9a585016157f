#pragma once
// Executing runs: a Job is one child process (an executable and its arguments); an Executor
// runs several at once and reports them as they finish.
//
//   LocalExecutor  `slots` children on this machine (fork + exec).
//   MpiExecutor    (mpi.h) the same on rank 0 plus one slot on every other rank of
//                  MPI_COMM_WORLD; the other ranks run their jobs in their own child processes
//                  and send the results back. Only rank 0 sees results, so only it writes.
//
// A child is started with PR_SET_PDEATHSIG = SIGKILL, so a killed sweep leaves no simulation
// running behind it. Its stdout goes to <run_dir>/stdout.txt, its stderr to
// <run_dir>/stderr.txt; a failed run's error text is the exit status or signal and the last
// lines of its stderr.
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace seedsim::sweep {

struct Job {
  std::size_t run = 0;  ///< index in the sweep
  std::filesystem::path exe;
  std::vector<std::string> args;  ///< without argv[0]
  std::filesystem::path run_dir;  ///< created; holds stdout.txt, stderr.txt
  std::filesystem::path summary;  ///< the JSON the child must write
  bool keep_run_dir = false;      ///< keep the child's files after a successful run
  int threads = 1;                ///< OMP_NUM_THREADS of the child (unless already set)
};

struct JobResult {
  std::size_t run = 0;
  bool ok = false;
  std::string error;         ///< when !ok
  std::string summary_json;  ///< when ok
  double wall_time_s = 0.0;
};

class Executor {
 public:
  virtual ~Executor() = default;
  virtual std::size_t slots() const = 0;
  virtual std::size_t busy() const = 0;
  /// Requires busy() < slots().
  virtual void start(const Job& job) = 0;
  /// Finished jobs; waits up to `timeout_ms` when none has finished yet.
  virtual std::vector<JobResult> poll(int timeout_ms) = 0;
  /// Kills every running job (their results are dropped).
  virtual void kill_all() = 0;
};

/// Runs child processes on this machine.
class LocalExecutor : public Executor {
 public:
  explicit LocalExecutor(std::size_t slots);
  ~LocalExecutor() override;
  std::size_t slots() const override { return slots_; }
  std::size_t busy() const override { return running_.size(); }
  void start(const Job& job) override;
  std::vector<JobResult> poll(int timeout_ms) override;
  void kill_all() override;

 private:
  struct Running {
    Job job;
    double started = 0.0;
  };
  std::size_t slots_;
  std::map<int, Running> running_;  ///< by pid
};

/// Runs one job to its end on this thread (used by MPI worker ranks).
JobResult run_job_blocking(const Job& job);

/// Job <-> JSON text (the MPI messages).
std::string to_json(const Job& job);
Job job_from_json(const std::string& text);
std::string to_json(const JobResult& r);
JobResult job_result_from_json(const std::string& text);

}  // namespace seedsim::sweep
