#pragma once
// Sweeps across machines: `mpirun -np N sweep ...` (or calibrate). Rank 0 is the one that
// reads the options, runs the workflow, owns the HDF5 file and decides which run goes where;
// every other rank is a worker that waits for a job, runs it as a child process on its own
// machine, sends back the summary (or the error) and waits again. Rank 0 also runs jobs
// itself (its own slots), so -np 2 on two cores uses both.
//
// Messages (MPI_COMM_WORLD, MPI_CHAR, JSON text): tag 1 root -> worker: a Job; tag 2 worker
// -> root: its JobResult; tag 3 root -> worker: stop. Workers need no copy of the spec:
// a job carries its full command line. Run directories are paths on the worker's machine (the
// same path on every machine; no shared filesystem is needed, only the executables and the
// presets at the same paths).
//
// A process is taken to be under mpirun when OpenMPI's (OMPI_COMM_WORLD_SIZE) or PMI's
// (PMI_SIZE, PMIX_RANK) variables are set; otherwise MPI is not initialised at all and the
// same executable runs locally.
#include <memory>

#include "sweep/executor.h"

namespace seedsim::sweep {

/// True when started by mpirun (see above).
bool launched_by_mpirun();
/// True when this build has MPI support.
bool mpi_available();

class MpiSession {
 public:
  /// Initialises MPI when launched_by_mpirun(); a no-op otherwise. Throws when launched by
  /// mpirun in a build without MPI.
  MpiSession(int& argc, char**& argv);
  /// On rank 0: tells the workers to stop. Then MPI_Finalize.
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  bool active() const { return active_; }
  int rank() const { return rank_; }
  int size() const { return size_; }
  bool is_worker() const { return active_ && rank_ != 0; }
  /// Worker ranks: serve jobs until rank 0 says stop. Returns the exit status.
  int serve();
  /// Rank 0: an executor with `local_slots` here and one slot on each worker rank (plain
  /// LocalExecutor when MPI is not active).
  std::unique_ptr<Executor> executor(std::size_t local_slots);

 private:
  bool active_ = false;
  int rank_ = 0, size_ = 1;
};

}  // namespace seedsim::sweep
