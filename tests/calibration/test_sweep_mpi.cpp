// `mpirun -np 2 sweep ...` gives the same results as the local run: rank 0 runs one job and
// writes the file, rank 1 runs the others it is sent (identity model, 14 runs, a failed run
// among them so error records travel too).
#include <gtest/gtest.h>
#include <unistd.h>

#include "sweep/sweep_file.h"
#include "sweep_test_util.h"

using namespace seedsim::sweep;

TEST(SweepMpi, TwoRanksGiveTheSameFileAsALocalRun) {
  const auto dir = sweep_test::scratch();
  std::vector<std::vector<double>> rows;
  for (int i = 0; i < 7; ++i) rows.push_back({0.05 + 0.025 * i, 1.0 + 0.6 * i});
  sweep_test::write_design(dir / "d.csv",
                           {{"seed_soil.static_friction", "-", 0.05, 0.2},
                            {"seed_soil.surface_energy", "J/m^2", 1.0, 5.0}},
                           rows);
  const std::vector<std::string> common{SEEDSIM_SWEEP_EXE,
                                        "-d",
                                        (dir / "d.csv").string(),
                                        "-s",
                                        "identity",
                                        "-r",
                                        "2",
                                        "--set",
                                        "identity.fail_above_friction=0.18"};
  auto local = common;
  local.insert(local.end(), {"-o", (dir / "local.h5").string(), "-j", "2"});
  EXPECT_EQ(sweep_test::run(local, dir / "local.log"), 3) << sweep_test::read(dir / "local.log");

  std::vector<std::string> mpi{SEEDSIM_MPIEXEC, "-np", "2", "--oversubscribe"};
  if (::geteuid() == 0) mpi.push_back("--allow-run-as-root");  // CI runs as root
  mpi.insert(mpi.end(), common.begin(), common.end());
  mpi.insert(mpi.end(), {"-o", (dir / "mpi.h5").string(), "--work", (dir / "mpi_runs").string()});
  // Exit status 3: the sweep finished with failed runs on record.
  EXPECT_EQ(sweep_test::run(mpi, dir / "mpi.log"), 3) << sweep_test::read(dir / "mpi.log");
  const std::string log = sweep_test::read(dir / "mpi.log");
  EXPECT_NE(log.find("to run on 2 slots"), std::string::npos) << log;

  const SweepFile a = SweepFile::read(dir / "local.h5"), b = SweepFile::read(dir / "mpi.h5");
  EXPECT_EQ(a.count(Status::done), 12u);
  EXPECT_EQ(a.count(Status::failed), 2u);
  const auto diff = compare_results(a, b, {});
  EXPECT_TRUE(diff.empty()) << diff.front();
}
