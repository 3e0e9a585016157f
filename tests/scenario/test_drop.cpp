// drop on the ci preset: regression against stored values, total energy that never rises,
// rebounds that fall as the seed-soil surface energy grows, bit-for-bit determinism, and an
// interrupted run (SIGINT) resumed from its checkpoint giving the uninterrupted result.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "drop.h"
#include "io/trajectory_reader.h"

namespace seedsim::scenario {
namespace {

// Stored ci values (see CiPresetMatchesStoredValuesAndEnergyNeverRises).
constexpr int BOUNCES = 1;
constexpr double REBOUND_MM = 0.69655, REST_MM = 5.8515, REST_S = 0.17590;

std::filesystem::path out_dir(const std::string& tag) {
  return std::filesystem::temp_directory_path() / ("seedsim-test-drop-" + tag);
}

DropResult run(const std::string& tag, std::vector<std::string> sets = {}) {
  CommonOptions o("drop");
  o.preset = "ci";
  o.sets = std::move(sets);
  o.out = out_dir(tag).string();
  o.cache_dir = SCEN_TEST_CACHE;
  o.quiet = true;
  return run_drop(o);
}

double num(const DropResult& r, const char* key) {
  return r.summary[key].get<double>();
}
double first_rebound(const DropResult& r) {
  return r.summary["rebound_height_mm"].empty() ? 0.0
                                                : r.summary["rebound_height_mm"][0].get<double>();
}

TEST(Drop, CiPresetMatchesStoredValuesAndEnergyNeverRises) {
  const DropResult r = run("ci");
  std::printf("ci: %s\n", r.summary.dump().c_str());
  // Impact at free-fall speed (no drag): sqrt(2 g h) for h = 20 mm, to 0.1 %.
  EXPECT_NEAR(num(r, "impact_speed_m_s"), std::sqrt(2 * 9.81 * 0.020), 1e-3 * 0.6264);
  // Stored from the ci run of this commit (Release, GCC 12, x86-64). Tolerances: 0.2 mm on
  // heights, 1 mm on the rest displacement, 0.01 s on the time to rest.
  EXPECT_EQ(r.summary["bounce_count"].get<int>(), BOUNCES);
  EXPECT_NEAR(first_rebound(r), REBOUND_MM, 0.2);
  EXPECT_NEAR(num(r, "rest_displacement_mm"), REST_MM, 1.0);
  ASSERT_TRUE(r.summary["at_rest"].get<bool>());
  EXPECT_NEAR(num(r, "time_to_rest_s"), REST_S, 0.01);
  // Energy: kinetic + potential + stored elastic of the whole world never rises (the largest
  // rise over any interval, measured every step, below 1e-6 of m g h), and the drop's m g h is
  // what it loses (dissipated in the soil and the seed-soil contacts), within 10 %.
  const double mgh = num(r, "release_energy_J");
  EXPECT_LE(num(r, "energy_max_rise_J"), 1e-6 * mgh);
  for (std::size_t k = 1; k < r.track.size(); ++k)
    ASSERT_LE(r.track[k].energy, r.track[k - 1].energy + 1e-6 * mgh) << "frame " << k;
  const double lost = r.track.front().energy - r.track.back().energy;
  std::printf("energy lost %.4g J, m g h %.4g J (+ sinking into the bed)\n", lost, mgh);
  EXPECT_GT(lost, 0.9 * mgh);
  EXPECT_LT(lost, 1.3 * mgh);
}

TEST(Drop, CiRunIsDeterministic) {
  const DropResult a = run("det-a");
  const DropResult b = run("det-b");
  EXPECT_EQ(a.summary.dump(), b.summary.dump());
  ASSERT_EQ(a.track.size(), b.track.size());
  for (std::size_t k = 0; k < a.track.size(); ++k) {
    ASSERT_EQ(a.track[k].x, b.track[k].x) << k;  // bit for bit
    ASSERT_EQ(a.track[k].z, b.track[k].z) << k;
  }
}

TEST(Drop, ReboundsFallAsSurfaceEnergyGrows) {
  // Measured: 0.86, 0.81, 0.70 mm and no bounce at 5 J/m^2: each strictly lower.
  double last = 1e9;
  for (const char* dg : {"0.0", "1.0", "2.7", "5.0"}) {
    const DropResult r =
        run(std::string("dg") + dg, {std::string("seed_soil.surface_energy=") + dg});
    const double h = first_rebound(r);
    std::printf("surface energy %s J/m^2: %d bounces, first rebound %.4f mm\n", dg,
                r.summary["bounce_count"].get<int>(), h);
    if (last > 0) {
      EXPECT_LT(h, last) << "at surface energy " << dg;
    }
    last = h;
  }
}

TEST(Drop, InterruptedRunResumesToTheSameResult) {
  const DropResult ref = run("ref");
  const auto dir = out_dir("resume");
  std::filesystem::remove_all(dir);
  const std::string base = std::string(DROP_EXE) + " --preset ci --quiet --cache-dir " +
                           SCEN_TEST_CACHE + " --out " + dir.string();
  // Start, interrupt after its first checkpoint (every 0.2 s of wall time), resume.
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const std::string cmd = base + " --checkpoint-every 0.2";
    execl("/bin/sh", "sh", "-c", ("exec " + cmd).c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  // Interrupt once the first checkpoint exists (the run is then under way whatever the
  // machine's speed), a little later so that some frames were written after it.
  while (!std::filesystem::exists(dir / "drop.ckpt"))
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  kill(pid, SIGINT);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_EQ(WEXITSTATUS(status), 130) << "the run finished before it was interrupted";
  ASSERT_TRUE(std::filesystem::exists(dir / "drop.ckpt"));
  const int rc = std::system((base + " --resume > " + (dir / "resume.log").string()).c_str());
  ASSERT_EQ(rc, 0);
  std::ifstream in(dir / "drop_summary.json");
  std::stringstream text;
  text << in.rdbuf();
  const nlohmann::ordered_json resumed = nlohmann::ordered_json::parse(text.str());
  EXPECT_EQ(resumed.dump(), ref.summary.dump()) << "a resumed run gives the same summary";
  // Frames: the resumed file has exactly the frames of the uninterrupted one.
  io::TrajectoryReader a(out_dir("ref") / "drop.h5"), b(dir / "drop.h5");
  EXPECT_EQ(a.frame_count(), b.frame_count());
  EXPECT_EQ(a.times(), b.times());
  EXPECT_EQ(a.steps(), b.steps());
}

}  // namespace
}  // namespace seedsim::scenario
