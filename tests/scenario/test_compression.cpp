// compression (texture analyser) on the ci preset: regression against stored values, adhesion
// that grows with the seed-soil surface energy, none under Hertz-Mindlin or Bullet's contacts.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "compression.h"

namespace seedsim::scenario {
namespace {

// Stored ci values (see CiPresetMatchesStoredValues).
constexpr double PEAK_N = 0.563978, PULL_N = -0.0120265, WORK_J = 0.000372505;

CompressionResult run(const std::string& tag, const std::string& contacts,
                      std::vector<std::string> sets = {}) {
  CommonOptions o("compression");
  o.preset = "ci";
  o.contacts = contacts;
  o.sets = std::move(sets);
  o.out = (std::filesystem::temp_directory_path() / ("seedsim-test-compression-" + tag)).string();
  o.cache_dir = SCEN_TEST_CACHE;
  o.quiet = true;
  return run_compression(o);
}

double num(const CompressionResult& r, const char* key) {
  return r.summary[key].get<double>();
}

TEST(Compression, CiPresetMatchesStoredValues) {
  const CompressionResult r = run("ci", "eepa");
  std::printf("ci: peak %.6g N, pull-off %.6g N, ratio %.4g, hysteresis %.6g J, inertia %.3g\n",
              num(r, "peak_force_N"), num(r, "pull_off_force_N"),
              num(r, "adhesion_to_weight_ratio"), num(r, "hysteresis_work_J"),
              num(r, "inertia_ratio"));
  // Stored from the ci run of this commit (Release, GCC 12, x86-64). Tolerances: 2 % on the
  // peak and the work, 5 % on the pull-off (a difference of a few particle contacts), so a
  // changed law or bed shows, a different rounding of the same code does not.
  EXPECT_NEAR(num(r, "peak_force_N"), PEAK_N, 0.02 * PEAK_N);
  EXPECT_NEAR(num(r, "pull_off_force_N"), PULL_N, 0.05 * std::abs(PULL_N));
  EXPECT_NEAR(num(r, "hysteresis_work_J"), WORK_J, 0.02 * WORK_J);
  EXPECT_NEAR(num(r, "max_depth_reached_mm"), 1.45, 0.02);
  EXPECT_TRUE(r.summary["inertia_ok"].get<bool>()) << "the 20x faster probe must stay quasi-static";
  EXPECT_LT(num(r, "inertia_ratio"), 0.05);
  // Physics: the seed is pushed (peak > seed weight), pulled back on withdrawal, and the cycle
  // dissipates (positive work over the loop).
  EXPECT_GT(num(r, "peak_force_N"), 10 * num(r, "seed_weight_N"));
  EXPECT_LT(num(r, "pull_off_force_N"), 0.0);
  EXPECT_GT(num(r, "hysteresis_work_J"), 0.0);
  EXPECT_NEAR(num(r, "adhesion_to_weight_ratio"),
              -num(r, "pull_off_force_N") / num(r, "seed_weight_N"), 1e-12);
  // The recording set is there, in FORMAT.md's layout.
  const auto dir = std::filesystem::temp_directory_path() / "seedsim-test-compression-ci";
  EXPECT_TRUE(std::filesystem::exists(dir / "recording" / "experiment.toml"));
  EXPECT_TRUE(std::filesystem::exists(dir / "recording" / "compression_1.csv"));
  EXPECT_TRUE(std::filesystem::exists(dir / "compression.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "compression.h5"));
}

TEST(Compression, PullOffGrowsWithSurfaceEnergy) {
  double last = 0.0;
  // Up to the soil's own cohesion (soil_soil.surface_energy 3 J/m^2): above it the soil, not
  // the seed-soil interface, fails and the pull-off levels off (5 J/m^2 gives -0.0114 N).
  for (const char* dg : {"0.5", "1.0", "2.7"}) {
    const CompressionResult r =
        run(std::string("dg") + dg, "eepa", {std::string("seed_soil.surface_energy=") + dg});
    const double f = num(r, "pull_off_force_N");
    std::printf("surface energy %s J/m^2: pull-off %.5g N\n", dg, f);
    EXPECT_LT(f, last) << "pull-off must be negative and grow in size with surface energy";
    last = f;
  }
}

TEST(Compression, NoPullOffWithoutAdhesiveLaws) {
  const CompressionResult hm = run("hm", "hertz-mindlin");
  std::printf("hertz-mindlin: peak %.5g N, pull-off %.5g N\n", num(hm, "peak_force_N"),
              num(hm, "pull_off_force_N"));
  EXPECT_EQ(num(hm, "pull_off_force_N"), 0.0);
  EXPECT_GT(num(hm, "peak_force_N"), 0.0);  // it did press into the soil
  // Bullet's contacts are slow (5x); a shallower stroke keeps the test short.
  const CompressionResult bt = run(
      "bullet", "bullet", {"compression.max_depth_mm=0.5", "compression.withdraw_extra_mm=0.2"});
  std::printf("bullet: pull-off %.5g N, force measured %d\n", num(bt, "pull_off_force_N"),
              bt.summary["force_measured"].get<bool>());
  EXPECT_EQ(num(bt, "pull_off_force_N"), 0.0);
}

}  // namespace
}  // namespace seedsim::scenario
