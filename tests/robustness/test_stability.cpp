// Instability detection (src/engine/stability.h): a run that goes wrong stops at the step where
// it goes wrong, names the step, the bodies and the contact and the likely cause, and writes
// its state; a normal run never trips it.
#include <gtest/gtest.h>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <string>

#include "engine/settle_case.h"
#include "engine/stability.h"
#include "engine/world.h"
#include "laws/time_step.h"

namespace seedsim::test {
namespace {

namespace fs = std::filesystem;

// Soft soil grain: E = 10 MPa, nu = 0.3, rho = 2600 kg/m^3, R = 1 mm: T_R = 8.83e-5 s.
constexpr double kRadius = 1e-3;
constexpr double kDensity = 2600;

law::Material soil() {
  law::Material m;
  m.density = kDensity;
  m.poisson_ratio = 0.3;
  m.shear_modulus = 1e7 / 2.6;
  return m;
}

law::Material rigid() {
  law::Material m;
  m.density = 1;
  m.shear_modulus = 1;
  m.rigid = true;
  return m;
}

law::Interaction elastic() {
  law::Interaction p;
  p.restitution = 0.9;
  p.static_friction = 0.0;
  p.rolling = law::RollingModel::none;
  return p;
}

fs::path dump_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("seedsim-stability-" + name);
  fs::remove_all(d);
  return d;
}

/// A sphere moving down at v0 towards the plane z = 0, its lowest point `gap` above it, no
/// gravity: it touches after gap / v0 exactly, so the first step in contact is known.
struct Approach {
  World w;
  int sphere = -1;
  Approach(WorldConfig cfg, const law::Interaction& p, double gap, double v0) : w(cfg) {
    const int s = w.add_type("soil", soil());
    const int wall = w.add_type("wall", rigid());
    w.set_interaction(s, wall, p);
    w.add_wall(make_plane("floor", wall, Vec3::Zero(), Vec3(0, 0, 1)));
    BodyDef b = sphere_body(kRadius, kDensity, s, Vec3(0, 0, kRadius + gap));
    b.velocity = Vec3(0, 0, -v0);
    sphere = w.add_body(b);
  }
};

double rayleigh() {
  const law::Material m = soil();
  return law::rayleigh_time_step(kRadius, m.density, m.shear_modulus, m.poisson_ratio);
}

// With dt = 1.5 T_R (allowed by the override) the Hertz contact (duration ~2.3 T_R at 0.5 m/s)
// is crossed in about one step: the sphere goes deep into the wall in the first step of contact
// and is shot back with more energy than it brought. The monitor must stop the run during that
// first contact (not later), name the contact with the wall, and give the time step as the cause.
TEST(Stability, TooLargeTimeStepIsCaughtInTheFirstContact) {
  WorldConfig cfg;
  cfg.gravity = Vec3::Zero();
  cfg.dt = 1.5 * rayleigh();
  cfg.allow_unsafe_dt = true;
  cfg.stability.dump_dir = dump_dir("dt");
  const double gap = 0.2e-3, v0 = 0.5;
  Approach a(cfg, elastic(), gap, v0);
  a.w.initialize();
  // First step whose end position overlaps the wall.
  const auto first_contact = static_cast<std::int64_t>(std::floor(gap / (v0 * cfg.dt))) + 1;
  try {
    a.w.run(first_contact + 50);
    FAIL() << "the unstable run was not stopped";
  } catch (const InstabilityError& e) {
    const std::string m = e.what();
    std::printf("%s\n", m.c_str());  // the message a user gets, for the log
    EXPECT_GE(e.step(), first_contact) << m;
    EXPECT_LE(e.step(), first_contact + 2) << m;  // within the first contact (~1.6 steps long)
    EXPECT_NE(m.find("step " + std::to_string(e.step())), std::string::npos) << m;
    EXPECT_NE(m.find("wall 0"), std::string::npos) << m;
    EXPECT_NE(m.find("body 0"), std::string::npos) << m;
    EXPECT_NE(m.find("time step: dt = "), std::string::npos) << m;
    EXPECT_NE(m.find("1.5 of the Rayleigh time step"), std::string::npos) << m;
    ASSERT_FALSE(e.dump().empty()) << m;
    EXPECT_TRUE(fs::exists(e.dump())) << m;
    EXPECT_NE(m.find(e.dump().string()), std::string::npos) << m;
    // The dump is a checkpoint of that very state: it loads into the same set-up.
    Approach b(cfg, elastic(), gap, v0);
    b.w.initialize();
    b.w.load_checkpoint(e.dump());
    EXPECT_EQ(b.w.step_count(), e.step());
    EXPECT_EQ(b.w.state_hash(), a.w.state_hash());
  }
}

// The same approach at the default 0.2 T_R: the contact is resolved in ~12 steps, the sphere
// leaves with e = 0.9 of its speed, and the monitor (checking every step) stays silent.
TEST(Stability, NormalImpactNeverTriggers) {
  WorldConfig cfg;
  cfg.gravity = Vec3::Zero();
  Approach a(cfg, elastic(), 0.2e-3, 0.5);
  ASSERT_NO_THROW(a.w.run(400));
  EXPECT_GT(a.w.velocity(a.sphere).z(), 0.8 * 0.5);  // rebounded
  EXPECT_LT(a.w.velocity(a.sphere).z(), 0.5);
}

// Stiff spheres: the Rayleigh step is fine, but an EEPA contact with a direct stiffness k1
// 10^4 times the Hertz one oscillates with a period of a few steps. Caught in the first
// contact, with "stiffness" and the period in steps as the cause.
TEST(Stability, StiffContactIsCaughtWithStiffnessAsCause) {
  WorldConfig cfg;
  cfg.gravity = Vec3::Zero();
  cfg.stability.dump_dir = dump_dir("stiff");
  law::Interaction p = elastic();
  p.normal = law::NormalModel::eepa;
  // Hertz: k1 = 4/3 E* sqrt(R*) = 4/3 * 1.1e7 * sqrt(1e-3) = 4.6e5 N/m^1.5.
  p.k1_direct = 4.6e9;
  const double gap = 0.1e-3, v0 = 0.5;
  Approach a(cfg, p, gap, v0);
  a.w.initialize();
  const auto first_contact = static_cast<std::int64_t>(std::floor(gap / (v0 * a.w.dt()))) + 1;
  try {
    a.w.run(first_contact + 200);
    FAIL() << "the stiff contact was not caught";
  } catch (const InstabilityError& e) {
    const std::string m = e.what();
    EXPECT_GE(e.step(), first_contact) << m;
    EXPECT_LE(e.step(), first_contact + 5) << m;
    EXPECT_NE(m.find("stiffness: this contact's oscillation period"), std::string::npos) << m;
    EXPECT_NE(m.find("wall 0"), std::string::npos) << m;
    EXPECT_EQ(m.find("time step: dt"), std::string::npos) << m;  // dt is 0.2 T_R: not the cause
  }
}

// Bodies placed overlapping by 60 % of the radius: the set-up's choice, not an instability.
// The run starts (with a warning), the pair is pushed apart, and the run is watched for
// overlaps above 1.25 x 0.6 = 0.75 of the radius.
TEST(Stability, InitialOverlapIsWatchedFromItsOwnDepth) {
  WorldConfig cfg;
  cfg.gravity = Vec3::Zero();
  World w(cfg);
  const int s = w.add_type("soil", soil());
  w.set_interaction(s, s, elastic());
  w.add_body(sphere_body(kRadius, kDensity, s, Vec3::Zero()));
  w.add_body(sphere_body(kRadius, kDensity, s, Vec3(1.4 * kRadius, 0, 0)));
  ASSERT_NO_THROW(w.run(200));
  EXPECT_GT(w.position(1).x() - w.position(0).x(), 2 * kRadius);  // apart
}

// A sphere placed 45 % of its radius into a wall (below the limit) at an override step of
// 1.5 T_R: the stored energy is thrown back in too few steps and energy is created. The
// message gives the initial overlap among the causes, with the step it was seen at.
TEST(Stability, InitialOverlapIsNamedAsACause) {
  WorldConfig cfg;
  cfg.gravity = Vec3::Zero();
  cfg.dt = 1.5 * rayleigh();
  cfg.allow_unsafe_dt = true;
  cfg.stability.dump_dir = dump_dir("initial");
  Approach a(cfg, elastic(), -0.45 * kRadius, 0.0);
  try {
    a.w.run(50);
    FAIL() << "not caught";
  } catch (const InstabilityError& e) {
    const std::string m = e.what();
    EXPECT_LE(e.step(), 3) << m;
    EXPECT_NE(m.find("initial overlap: at step 0 a contact already overlapped by 0.45"),
              std::string::npos)
        << m;
  }
}

// A NaN born in one body (as from pow(negative, 1.5)) is caught in the step it appears in and
// the body is named; the state files are written.
TEST(Stability, NonFiniteVelocityIsCaughtAtItsStep) {
  WorldConfig cfg;
  cfg.stability.dump_dir = dump_dir("nan");
  World w(cfg);
  const int s = w.add_type("soil", soil());
  w.set_interaction(s, s, elastic());
  w.add_body(sphere_body(kRadius, kDensity, s, Vec3::Zero()));
  w.add_body(sphere_body(kRadius, kDensity, s, Vec3(0.01, 0, 0)));
  w.run(10);
  w.set_velocity(1, Vec3(0, std::nan(""), 0));
  try {
    w.step();
    FAIL() << "the NaN was not caught";
  } catch (const InstabilityError& e) {
    const std::string m = e.what();
    EXPECT_EQ(e.kind(), InstabilityError::Kind::non_finite);
    EXPECT_EQ(e.step(), 11);
    EXPECT_NE(m.find("non-finite position of body 1"), std::string::npos) << m;
    EXPECT_NE(m.find("unstable run stopped at step 11"), std::string::npos) << m;
    EXPECT_TRUE(fs::exists(cfg.stability.dump_dir / "unstable_step11_bodies.csv"));
    EXPECT_TRUE(fs::exists(cfg.stability.dump_dir / "unstable_step11_contacts.csv"));
  }
}

// With the overlap symptom switched off, the too-large step is still caught by its energy: the
// balance grows by more than half of what the run had, within the first contacts.
TEST(Stability, EnergyCreatedFromNothingIsCaught) {
  WorldConfig cfg;
  cfg.gravity = Vec3::Zero();
  cfg.dt = 1.5 * rayleigh();
  cfg.allow_unsafe_dt = true;
  cfg.stability.max_overlap_fraction = 1e9;
  cfg.stability.energy_interval = 1;
  cfg.stability.dump_dir = dump_dir("energy");
  const double gap = 0.2e-3, v0 = 0.5;
  Approach a(cfg, elastic(), gap, v0);
  a.w.initialize();
  const auto first_contact = static_cast<std::int64_t>(std::floor(gap / (v0 * cfg.dt))) + 1;
  try {
    a.w.run(first_contact + 50);
    FAIL() << "the energy growth was not caught";
  } catch (const InstabilityError& e) {
    const std::string m = e.what();
    EXPECT_EQ(e.kind(), InstabilityError::Kind::energy) << m;
    EXPECT_GE(e.step(), first_contact) << m;
    EXPECT_LE(e.step(), first_contact + 3) << m;
    EXPECT_NE(m.find("energy created from nothing"), std::string::npos) << m;
  }
}

// settle-1k (968 spheres falling into a box, Hertz-Mindlin and EEPA) at the benchmark's time
// step: 2000 steps (0.02 s: the spheres fall, hit the floor and each other) without a trip.
TEST(Stability, SettlingPackingNeverTriggers) {
  for (const law::NormalModel normal : {law::NormalModel::hertz_mindlin, law::NormalModel::eepa}) {
    SettleCase c;
    c.normal = normal;
    World w(settle_config(c, ContactMode::dem));
    build_settle_case(w, c);
    ASSERT_NO_THROW(w.run(2000)) << law::to_string(normal);
    EXPECT_GT(w.contact_count(), 100u);
  }
}

// The check's cost against a step, on settle-1k in contact (968 spheres, ~2000 contacts): the
// monitor's check called alone, with and without the energy books. Informative (printed); the
// gate is loose because other builds share this machine's cores.
TEST(Stability, CheckCostIsSmallAgainstAStep) {
  SettleCase c;
  WorldConfig cfg = settle_config(c, ContactMode::dem);
  cfg.stability.enabled = false;
  World w(cfg);
  build_settle_case(w, c);
  w.run(1500);  // into contact
  const auto seconds = [](auto&& f, int n) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int k = 0; k < n; ++k) f();
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / n;
  };
  const double step = seconds([&] { w.step(); }, 300);
  StabilityConfig sc;
  sc.energy_interval = 1;
  StabilityMonitor with_energy(sc);
  with_energy.check(w);  // reference
  const double full = seconds([&] { with_energy.check(w); }, 2000);
  sc.energy_interval = 1000000;
  StabilityMonitor without_energy(sc);
  without_energy.check(w);
  const double quick = seconds([&] { without_energy.check(w); }, 2000);
  std::printf(
      "settle-1k, %zu contacts: step %.1f us; check %.2f us (%.2f %%), without the energy books "
      "%.2f us (%.2f %%)\n",
      w.contact_count(), 1e6 * step, 1e6 * full, 100 * full / step, 1e6 * quick,
      100 * quick / step);
  EXPECT_LT(full, 0.1 * step);
}

}  // namespace
}  // namespace seedsim::test
