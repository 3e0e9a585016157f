// Checkpoints and determinism: a run resumed from a checkpoint, even one whose writer was
// killed with SIGKILL, ends in the same state bit for bit as the uninterrupted run.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include "common/error.h"
#include "fixtures.h"

namespace seedsim::test {
namespace {

/// 200 EEPA spheres with Type C rolling falling into a box: every history slot is in use.
std::unique_ptr<World> make_world(double restitution = 0.5) {
  WorldConfig cfg;
  cfg.dt = 1e-5;
  auto w = std::make_unique<World>(cfg);
  const int s = w->add_type("soil", material(1e7, 0.3, 2600));
  const int f = w->add_type("wall", material(1e7, 0.3, 2600));
  law::Interaction p;
  p.normal = law::NormalModel::eepa;
  p.restitution = restitution;
  p.static_friction = 0.5;
  p.rolling_friction = 0.05;
  p.rolling = law::RollingModel::epsd;
  p.plasticity_ratio = 0.5;
  p.surface_energy = 0.5;
  p.tangential_spring = law::TangentialSpring::incremental_force;
  w->set_interaction(s, s, p);
  w->set_interaction(s, f, p);
  w->add_wall(make_plane("floor", f, Vec3::Zero(), Vec3::UnitZ()));
  w->add_wall(make_cylinder("tube", f, Vec3(11e-3, 11e-3, 0), 12e-3, 0.05));
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> jit(-0.05e-3, 0.05e-3);
  for (int l = 0; l < 2; ++l)
    for (int i = 0; i < 10; ++i)
      for (int k = 0; k < 10; ++k)
        w->add_body(sphere_body(1e-3, 2600, s,
                                Vec3(2.2e-3 * i + 1.1e-3 + jit(rng), 2.2e-3 * k + 1.1e-3 + jit(rng),
                                     1.1e-3 + 2.2e-3 * l + jit(rng))));
  w->initialize();
  return w;
}

std::filesystem::path temp(const char* name) {
  return std::filesystem::temp_directory_path() / (std::string("seedsim_") + name);
}

TEST(Determinism, SameInputsSameStateBitForBit) {
  auto a = make_world();
  auto b = make_world();
  a->run(1500);
  b->run(1500);
  EXPECT_EQ(a->state_hash(), b->state_hash());
  EXPECT_EQ(a->energy().hysteresis, b->energy().hysteresis);
}

TEST(Checkpoint, ResumedRunEqualsUninterruptedRun) {
  const auto path = temp("resume.ckp");
  auto ref = make_world();
  ref->run(600);
  ref->save_checkpoint(path);
  ref->run(900);
  auto resumed = make_world();
  resumed->load_checkpoint(path);
  EXPECT_EQ(resumed->step_count(), 600);
  resumed->run(900);
  EXPECT_EQ(resumed->state_hash(), ref->state_hash());
  EXPECT_EQ(resumed->energy().balance(), ref->energy().balance());
  EXPECT_GT(ref->contact_count(), 100u);  // the history table really was in use
  std::filesystem::remove(path);
}

TEST(Checkpoint, RefusesAnotherSetupAndBrokenFiles) {
  const auto path = temp("other.ckp");
  auto a = make_world(0.5);
  a->run(10);
  a->save_checkpoint(path);
  auto b = make_world(0.6);
  try {
    b->load_checkpoint(path);
    FAIL() << "a checkpoint of another set-up was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("different set-up"), std::string::npos) << e.what();
  }
  std::filesystem::resize_file(path, 100);
  auto c = make_world(0.5);
  EXPECT_THROW(c->load_checkpoint(path), InputError);
  std::ofstream(path) << "not a checkpoint";
  EXPECT_THROW(c->load_checkpoint(path), InputError);
  std::filesystem::remove(path);
}

TEST(Checkpoint, SurvivesSigkillOfTheWriter) {
  const auto path = temp("killed.ckp");
  std::filesystem::remove(path);
  const long total = 3000, every = 100;
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    auto w = make_world();
    for (long k = 1; k <= total; ++k) {
      w->step();
      if (k % every == 0) w->save_checkpoint(path);
    }
    _exit(0);
  }
  // Kill it somewhere in the middle, while it may be writing a checkpoint.
  while (!std::filesystem::exists(path)) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  std::this_thread::sleep_for(std::chrono::milliseconds(150));
  kill(child, SIGKILL);
  int status = 0;
  waitpid(child, &status, 0);
  auto resumed = make_world();
  resumed->load_checkpoint(path);
  const std::int64_t at = resumed->step_count();
  EXPECT_GT(at, 0);
  resumed->run(total - at);
  auto ref = make_world();
  ref->run(total);
  std::printf("killed writer: resumed from step %lld of %ld\n", static_cast<long long>(at), total);
  EXPECT_EQ(resumed->state_hash(), ref->state_hash());
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace seedsim::test
