// The sweep runner on the identity model (src/sweep/identity.h): every run's responses are the
// closed form at its parameters plus the noise of its seed; failed runs (an exception, a
// crash, an unknown key) are recorded with their error while the others finish; a sweep
// killed with SIGKILL half-way and started again recomputes nothing and ends with the same
// results as an uninterrupted one.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <thread>

#include "sweep/identity.h"
#include "sweep/runner.h"
#include "sweep/sweep_file.h"
#include "sweep_test_util.h"

using namespace seedsim::sweep;

namespace {

SweepSpec identity_spec(const std::vector<std::vector<double>>& mu_gamma,
                        std::size_t replicates = 1) {
  SweepSpec s;
  s.scenario.name = "identity";
  s.scenario.exe = SEEDSIM_IDENTITY_EXE;
  s.scenario.seed_key = "identity.seed";
  s.factor_keys = {"seed_soil.static_friction", "seed_soil.surface_energy"};
  s.points.resize(static_cast<Eigen::Index>(mu_gamma.size()), 2);
  for (std::size_t i = 0; i < mu_gamma.size(); ++i)
    for (std::size_t j = 0; j < 2; ++j)
      s.points(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = mu_gamma[i][j];
  s.replicates = replicates;
  s.base_seed = 7;
  return s;
}

RunStats run_local(SweepFile& f, const std::filesystem::path& dir, std::size_t slots = 2) {
  LocalExecutor exec(slots);
  RunOptions o;
  o.work_dir = dir / "runs";
  o.progress = false;
  return run_sweep(f, exec, o);
}

}  // namespace

TEST(SweepIdentity, ResponsesAreTheClosedFormPlusTheSeedsNoise) {
  const auto dir = sweep_test::scratch();
  const SweepSpec spec =
      identity_spec({{0.05, 1.0}, {0.2, 1.0}, {0.125, 3.0}, {0.05, 5.0}, {0.2, 5.0}}, 2);
  SweepFile f = SweepFile::open(dir / "s.h5", spec);
  const RunStats st = run_local(f, dir);
  EXPECT_EQ(st.done, 10u);
  EXPECT_EQ(st.failed, 0u);
  // Read back from the file, not from memory.
  const SweepFile back = SweepFile::read(dir / "s.h5");
  ASSERT_EQ(back.results().size(), 10u);
  EXPECT_EQ(back.spec().fingerprint(), spec.fingerprint());
  const auto angle = back.response("repose_angle_deg");
  const auto slip = back.response("slip_angle_deg");
  for (std::size_t i = 0; i < 10; ++i) {
    ASSERT_EQ(back.results()[i].status, Status::done) << back.results()[i].error;
    identity::Inputs x;  // soil_20's seed-soil values for the factors not swept
    x.static_friction = spec.points(static_cast<Eigen::Index>(spec.point_of(i)), 0);
    x.surface_energy = spec.points(static_cast<Eigen::Index>(spec.point_of(i)), 1);
    x.plasticity_ratio = 0.63;
    const auto seed = static_cast<std::uint64_t>(7 + i);  // base_seed + run index
    EXPECT_NEAR(angle[i], identity::repose_deg(x) + 0.3 * identity::normal(seed, 0), 1e-12) << i;
    EXPECT_NEAR(slip[i], identity::slip_deg(x) + 0.3 * identity::normal(seed, 1), 1e-12) << i;
  }
  // Replicates are distinct draws; their mean is what the design sees.
  EXPECT_NE(angle[0], angle[1]);
  EXPECT_DOUBLE_EQ(back.point_means("repose_angle_deg")[0], 0.5 * (angle[0] + angle[1]));
}

TEST(SweepIdentity, FailedRunsAreRecordedWhileTheOthersFinish) {
  const auto dir = sweep_test::scratch();
  SweepSpec spec = identity_spec({{0.06, 2.0}, {0.15, 2.0}, {0.10, 2.0}, {0.19, 2.0}, {0.08, 2.0}});
  spec.scenario.sets = {"identity.fail_above_friction=0.12", "identity.crash_above_friction=0.17"};
  SweepFile f = SweepFile::open(dir / "s.h5", spec);
  const RunStats st = run_local(f, dir);
  EXPECT_EQ(st.done, 3u);
  EXPECT_EQ(st.failed, 2u);
  const SweepFile back = SweepFile::read(dir / "s.h5");
  const auto& r = back.results();
  for (std::size_t i : {0u, 2u, 4u}) EXPECT_EQ(r[i].status, Status::done) << r[i].error;
  ASSERT_EQ(r[1].status, Status::failed);
  EXPECT_NE(r[1].error.find("exit status 1"), std::string::npos) << r[1].error;
  EXPECT_NE(r[1].error.find("identity.fail_above_friction"), std::string::npos) << r[1].error;
  ASSERT_EQ(r[3].status, Status::failed);
  EXPECT_NE(r[3].error.find("SIGABRT"), std::string::npos) << r[3].error;
  EXPECT_TRUE(std::isnan(back.response("repose_angle_deg")[1]));
  // A failed run's directory stays for inspection; a done run's is removed.
  EXPECT_TRUE(std::filesystem::exists(dir / "runs" / "run_1" / "stderr.txt"));
  EXPECT_FALSE(std::filesystem::exists(dir / "runs" / "run_0"));

  // A resume does not retry failed runs unless asked to.
  SweepFile again = SweepFile::open(dir / "s.h5", spec);
  EXPECT_EQ(run_local(again, dir).started, 0u);
}

TEST(SweepIdentity, UnknownKeyFailsEveryRunNamingTheKey) {
  const auto dir = sweep_test::scratch();
  SweepSpec spec = identity_spec({{0.1, 2.0}, {0.2, 2.0}});
  spec.scenario.sets = {"seed_soil.no_such_key=1.0"};
  SweepFile f = SweepFile::open(dir / "s.h5", spec);
  EXPECT_EQ(run_local(f, dir).failed, 2u);
  const SweepFile back = SweepFile::read(dir / "s.h5");
  for (const auto& r : back.results())
    EXPECT_NE(r.error.find("unknown key 'seed_soil.no_such_key'"), std::string::npos) << r.error;
}

TEST(SweepIdentity, ResumeRefusesAnotherSweep) {
  const auto dir = sweep_test::scratch();
  SweepFile f = SweepFile::open(dir / "s.h5", identity_spec({{0.1, 2.0}}));
  run_local(f, dir);
  try {
    SweepFile::open(dir / "s.h5", identity_spec({{0.1, 2.5}}));
    FAIL() << "a different sweep was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("made for a different sweep"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("point 0.1 2.5"), std::string::npos) << e.what();
  }
}

// The `sweep` tool, killed with SIGKILL after some runs are recorded, then started again.
TEST(SweepIdentity, SigkillHalfWayThenResumeGivesTheSameFileAndRecomputesNothing) {
  const auto dir = sweep_test::scratch();
  std::vector<std::vector<double>> rows;
  for (int i = 0; i < 12; ++i) rows.push_back({0.05 + 0.0125 * i, 1.0 + 0.3 * i});
  sweep_test::write_design(dir / "d.csv",
                           {{"seed_soil.static_friction", "-", 0.05, 0.2},
                            {"seed_soil.surface_energy", "J/m^2", 1.0, 5.0}},
                           rows);
  const auto args = [&](const std::string& out) {
    return std::vector<std::string>{SEEDSIM_SWEEP_EXE,
                                    "-d",
                                    (dir / "d.csv").string(),
                                    "-s",
                                    "identity",
                                    "-o",
                                    (dir / out).string(),
                                    "-j",
                                    "2",
                                    "--set",
                                    "identity.sleep_s=0.2"};
  };
  // Uninterrupted reference.
  ASSERT_EQ(sweep_test::run(args("ref.h5"), dir / "ref.log"), 0)
      << sweep_test::read(dir / "ref.log");

  // Killed: wait until at least 4 of 12 runs are on record (polling the file, which is only
  // ever replaced whole), then SIGKILL.
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const auto a = args("cut.h5");
    std::vector<char*> argv;
    for (const auto& s : a) argv.push_back(const_cast<char*>(s.c_str()));
    argv.push_back(nullptr);
    const int fd = ::open((dir / "cut1.log").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  std::size_t at_kill = 0;
  for (int k = 0; k < 6000 && at_kill < 4; ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    if (std::filesystem::exists(dir / "cut.h5")) {
      try {
        at_kill = SweepFile::read(dir / "cut.h5").count(Status::done);
      } catch (const std::exception&) {
      }
    }
  }
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the sweep ended before it was killed";
  const std::size_t recorded = SweepFile::read(dir / "cut.h5").count(Status::done);
  ASSERT_GE(recorded, 4u);
  ASSERT_LT(recorded, 12u) << "nothing left to resume";

  // Restart: exactly the runs not on record are run.
  ASSERT_EQ(sweep_test::run(args("cut.h5"), dir / "cut2.log"), 0)
      << sweep_test::read(dir / "cut2.log");
  const std::string log = sweep_test::read(dir / "cut2.log");
  const std::string expect = "12 runs: " + std::to_string(recorded) + " done before, " +
                             std::to_string(12 - recorded) + " run now";
  EXPECT_NE(log.find(expect), std::string::npos) << log;

  const SweepFile ref = SweepFile::read(dir / "ref.h5"), cut = SweepFile::read(dir / "cut.h5");
  EXPECT_EQ(cut.count(Status::done), 12u);
  const auto diff = compare_results(ref, cut, {});
  EXPECT_TRUE(diff.empty()) << diff.front();
}
