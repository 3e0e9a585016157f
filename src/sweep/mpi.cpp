#include "sweep/mpi.h"

#include <cstdlib>
#include <stdexcept>

#ifdef SEEDSIM_HAVE_MPI
// The C API only: OpenMPI's deprecated C++ bindings need a library we do not link.
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>

#include <chrono>
#include <thread>
#endif

namespace seedsim::sweep {

bool launched_by_mpirun() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"})
    if (const char* e = std::getenv(v); e && *e) return true;
  return false;
}

#ifdef SEEDSIM_HAVE_MPI

namespace {

constexpr int kTagJob = 1, kTagResult = 2, kTagStop = 3;

void send_text(const std::string& s, int dest, int tag) {
  MPI_Send(s.data(), static_cast<int>(s.size()), MPI_CHAR, dest, tag, MPI_COMM_WORLD);
}

std::string receive_text(const MPI_Status& probe) {
  int n = 0;
  MPI_Get_count(&probe, MPI_CHAR, &n);
  std::string s(static_cast<std::size_t>(n), '\0');
  MPI_Recv(s.data(), n, MPI_CHAR, probe.MPI_SOURCE, probe.MPI_TAG, MPI_COMM_WORLD,
           MPI_STATUS_IGNORE);
  return s;
}

// Rank 0's executor: local children plus one slot per worker rank.
class MpiExecutor : public Executor {
 public:
  MpiExecutor(std::size_t local_slots, int size)
      : local_(local_slots), worker_busy_(static_cast<std::size_t>(size), false) {
    worker_busy_[0] = true;  // rank 0 is not a remote slot
  }
  ~MpiExecutor() override = default;
  std::size_t slots() const override { return local_.slots() + worker_busy_.size() - 1; }
  std::size_t busy() const override {
    std::size_t n = local_.busy();
    for (std::size_t r = 1; r < worker_busy_.size(); ++r) n += worker_busy_[r] ? 1 : 0;
    return n;
  }
  void start(const Job& job) override {
    // Remote slots first: rank 0 keeps its core for bookkeeping when it has helpers.
    for (std::size_t r = 1; r < worker_busy_.size(); ++r)
      if (!worker_busy_[r]) {
        send_text(to_json(job), static_cast<int>(r), kTagJob);
        worker_busy_[r] = true;
        return;
      }
    local_.start(job);
  }
  std::vector<JobResult> poll(int timeout_ms) override {
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    while (true) {
      std::vector<JobResult> done = local_.poll(0);
      int flag = 0;
      MPI_Status st;
      MPI_Iprobe(MPI_ANY_SOURCE, kTagResult, MPI_COMM_WORLD, &flag, &st);
      while (flag) {
        done.push_back(job_result_from_json(receive_text(st)));
        worker_busy_[static_cast<std::size_t>(st.MPI_SOURCE)] = false;
        MPI_Iprobe(MPI_ANY_SOURCE, kTagResult, MPI_COMM_WORLD, &flag, &st);
      }
      if (!done.empty() || busy() == 0 || std::chrono::steady_clock::now() >= until) return done;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  void kill_all() override {
    local_.kill_all();
    // Remote runs cannot be recalled: their results are received and dropped, so the next
    // sweep starts with idle workers.
    while (busy() > 0) poll(1000);
  }

 private:
  LocalExecutor local_;
  std::vector<bool> worker_busy_;
};

}  // namespace

bool mpi_available() {
  return true;
}

MpiSession::MpiSession(int& argc, char**& argv) {
  if (!launched_by_mpirun()) return;
  MPI_Init(&argc, &argv);
  active_ = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

MpiSession::~MpiSession() {
  if (!active_) return;
  if (rank_ == 0)
    for (int r = 1; r < size_; ++r) send_text({}, r, kTagStop);
  MPI_Finalize();
}

int MpiSession::serve() {
  while (true) {
    MPI_Status st;
    MPI_Probe(0, MPI_ANY_TAG, MPI_COMM_WORLD, &st);
    const std::string text = receive_text(st);
    if (st.MPI_TAG == kTagStop) return 0;
    JobResult r;
    try {
      r = run_job_blocking(job_from_json(text));
    } catch (const std::exception& e) {
      r.ok = false;
      r.error = std::string("rank ") + std::to_string(rank_) + ": " + e.what();
      try {
        r.run = job_from_json(text).run;
      } catch (...) {
      }
    }
    send_text(to_json(r), 0, kTagResult);
  }
}

std::unique_ptr<Executor> MpiSession::executor(std::size_t local_slots) {
  if (!active_ || size_ == 1) return std::make_unique<LocalExecutor>(local_slots);
  return std::make_unique<MpiExecutor>(local_slots, size_);
}

#else

bool mpi_available() {
  return false;
}

MpiSession::MpiSession(int&, char**&) {
  if (launched_by_mpirun())
    throw std::runtime_error(
        "launched by mpirun, but this build has no MPI (install libopenmpi-dev and "
        "reconfigure)");
}
MpiSession::~MpiSession() = default;
int MpiSession::serve() {
  return 0;
}
std::unique_ptr<Executor> MpiSession::executor(std::size_t local_slots) {
  return std::make_unique<LocalExecutor>(local_slots);
}

#endif

}  // namespace seedsim::sweep
