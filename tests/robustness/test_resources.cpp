// Resources before a run (scenarios/common/resources.h): an output directory that cannot be
// created or written is refused with its name and the reason; a run that needs more memory or
// disk than there is is refused with the estimate; the estimate scales with the world.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "common/error.h"
#include "resources.h"

namespace seedsim::test {
namespace {

namespace fs = std::filesystem;
using namespace seedsim::scenario;

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("seedsim-resources-" + name);
  std::error_code ec;
  fs::permissions(d, fs::perms::owner_all, fs::perm_options::add, ec);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string error_of(const fs::path& dir, double needed = 0) {
  try {
    check_output_dir(dir, needed);
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), dir) << e.what();
    return e.what();
  }
  return "";
}

TEST(Resources, OutputDirectoryIsCreatedAndProvedWritable) {
  const fs::path d = fresh_dir("ok") / "a" / "b";
  EXPECT_EQ(error_of(d), "");
  EXPECT_TRUE(fs::is_directory(d));
  EXPECT_TRUE(fs::is_empty(d));  // the probe file is gone
}

TEST(Resources, OutputUnderAFileIsRefused) {
  // Works as root too (permission bits do not stop root; a file in the path does).
  const fs::path base = fresh_dir("file");
  std::ofstream(base / "results.txt") << "not a directory";
  const fs::path out = base / "results.txt" / "run1";
  const std::string m = error_of(out);
  EXPECT_NE(m.find(out.string() + ": cannot create the output directory"), std::string::npos) << m;
  const std::string n = error_of(base / "results.txt");
  EXPECT_NE(n.find("exists and is not a directory"), std::string::npos) << n;
}

TEST(Resources, ReadOnlyOutputDirectoryIsRefused) {
  if (::geteuid() == 0) GTEST_SKIP() << "root writes into read-only directories";
  const fs::path d = fresh_dir("readonly");
  fs::permissions(d, fs::perms::owner_read | fs::perms::owner_exec);
  const std::string m = error_of(d);
  fs::permissions(d, fs::perms::owner_all);
  EXPECT_NE(m.find("the output directory is not writable: Permission denied"), std::string::npos)
      << m;
}

TEST(Resources, ReadOnlyFileSystemIsRefused) {
  // /proc/self is on procfs, which refuses new files for everyone, root included.
  const std::string m = error_of("/proc/self");
  EXPECT_NE(m.find("not writable"), std::string::npos) << m;
}

TEST(Resources, NotEnoughDiskIsRefusedWithTheFigures) {
  const fs::path d = fresh_dir("disk");
  ASSERT_GT(available_disk_bytes(d), 0u);
  const std::string m = error_of(d, 1e18);  // an exabyte
  EXPECT_NE(m.find("the run's output needs about 1000000000000 MB"), std::string::npos) << m;
  EXPECT_NE(m.find("MB free"), std::string::npos) << m;
  EXPECT_EQ(error_of(d, 1e3), "");
}

TEST(Resources, AvailableMemoryIsRead) {
  const std::uint64_t m = available_memory_bytes();
  EXPECT_GT(m, 16u << 20);  // more than 16 MB
  EXPECT_LT(m, std::uint64_t(1) << 50);
}

/// Fills an empty world with n soil spheres 1 cm apart.
void spheres(World& w, int n) {
  law::Material m;
  m.density = 2600;
  m.shear_modulus = 1e7;
  m.poisson_ratio = 0.3;
  const int t = w.add_type("soil", m);
  w.set_interaction(t, t, law::Interaction{});
  for (int i = 0; i < n; ++i) w.add_body(sphere_body(1e-3, 2600, t, Vec3(0.01 * i, 0, 0)));
}

TEST(Resources, EstimateScalesWithTheWorldAndTheRun) {
  World a(WorldConfig{}), b(WorldConfig{}), c(WorldConfig{});
  spheres(a, 10);
  spheres(b, 1000);
  spheres(c, 100);
  c.initialize();  // dt is chosen here
  const ResourceEstimate ea = estimate_run(a, 0.0, 0.0, false);
  const ResourceEstimate eb = estimate_run(b, 0.0, 0.0, false);
  EXPECT_EQ(eb.spheres, 1000u);
  EXPECT_GT(eb.memory_bytes, ea.memory_bytes);
  const double per_sphere = (eb.memory_bytes - ea.memory_bytes) / 990.0;
  EXPECT_GT(per_sphere, 1000.0);  // bodies, spheres, ~3 contacts each: kilobytes a sphere
  EXPECT_LT(per_sphere, 10000.0);
  const ResourceEstimate ec = estimate_run(c, 1.0, 0.01, true);
  EXPECT_EQ(ec.steps, static_cast<std::int64_t>(std::ceil(1.0 / c.dt())));
  EXPECT_EQ(ec.frames, 101);
  EXPECT_GT(ec.output_bytes, 101 * 100 * (104.0 + 24.0));
  EXPECT_GT(ec.seconds_high, ec.seconds_low);
  EXPECT_NE(ec.text().find("100 spheres"), std::string::npos) << ec.text();
}

TEST(Resources, RunThatDoesNotFitIsRefusedWithTheEstimate) {
  World w(WorldConfig{});
  spheres(w, 100);
  w.initialize();
  const ResourceEstimate e = estimate_run(w, 0.01, 0.0, false);
  EXPECT_NO_THROW(check_memory(e, std::uint64_t(64) << 30, false));
  try {
    check_memory(e, std::uint64_t(1) << 20, false);  // 1 MB available
    FAIL() << "refusal expected";
  } catch (const ResourceError& x) {
    const std::string m = x.what();
    EXPECT_NE(m.find("does not fit in memory"), std::string::npos) << m;
    EXPECT_NE(m.find("100 spheres"), std::string::npos) << m;
    EXPECT_NE(m.find("1.0 MB available"), std::string::npos) << m;
  }
}

}  // namespace
}  // namespace seedsim::test
