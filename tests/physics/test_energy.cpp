// Energy accounting: each mechanism's tally against its closed form, and the balance
// kinetic + potential + stored + dissipated + numerical - boundary work = const in a packing.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "fixtures.h"

namespace seedsim::test {
namespace {

law::Material soil_material() {
  return material(1e7, 0.3, 2600);
}

/// 200 spheres rained onto a floor (two jittered layers), 0.05 s.
EnergyTally packing(law::Interaction p, double dt, EnergyTally* start) {
  WorldConfig cfg;
  cfg.dt = dt;
  World w(cfg);
  const int s = w.add_type("soil", soil_material());
  const int floor = w.add_type("floor", soil_material());
  w.set_interaction(s, s, p);
  w.set_interaction(s, floor, p);
  w.add_wall(make_plane("floor", floor, Vec3::Zero(), Vec3::UnitZ()));
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> jit(-0.05e-3, 0.05e-3);
  for (int l = 0; l < 2; ++l)
    for (int i = 0; i < 10; ++i)
      for (int k = 0; k < 10; ++k)
        w.add_body(sphere_body(
            1e-3, 2600, s,
            Vec3(2.2e-3 * i + jit(rng), 2.2e-3 * k + jit(rng), 1.1e-3 + 2.2e-3 * l + jit(rng))));
  w.initialize();
  *start = w.energy();
  w.run(static_cast<long>(0.05 / dt));
  return w.energy();
}

TEST(EnergyBalance, SettlingPackingClosesForEveryLaw) {
  struct Case {
    const char* name;
    law::Interaction p;
  };
  std::vector<Case> cases;
  law::Interaction hm;
  hm.restitution = 0.5;
  hm.static_friction = 0.5;
  hm.rolling_friction = 0.05;
  hm.rolling = law::RollingModel::constant_torque;
  cases.push_back({"hertz-mindlin + constant torque", hm});
  law::Interaction epsd = hm;
  epsd.rolling = law::RollingModel::epsd;
  cases.push_back({"hertz-mindlin + type C", epsd});
  law::Interaction eepa = hm;
  eepa.normal = law::NormalModel::eepa;
  eepa.plasticity_ratio = 0.5;
  eepa.surface_energy = 0.5;
  eepa.tangential_spring = law::TangentialSpring::incremental_force;
  cases.push_back({"eepa", eepa});
  for (const Case& c : cases) {
    EnergyTally e0, e1, f0, f1;
    e1 = packing(c.p, 1e-5, &e0);
    f1 = packing(c.p, 0.5e-5, &f0);
    const double released = e0.potential - e1.potential;
    const double err = (e1.balance() - e0.balance()) / released;
    std::printf(
        "%-32s released %.3e J: balance error %.2e, numerical %.2e (dt/2: %.2e), damping %.3e "
        "sliding %.3e rolling %.3e hysteresis %.3e\n",
        c.name, released, err, e1.numerical / released,
        f1.numerical / (f0.potential - f1.potential), e1.normal_damping, e1.sliding, e1.rolling,
        e1.hysteresis);
    EXPECT_LT(std::abs(err), 1e-3) << c.name;
    // The integration residual is small against the physical losses and shrinks with dt.
    EXPECT_LT(std::abs(e1.numerical), 0.02 * e1.dissipated()) << c.name;
    EXPECT_LT(std::abs(f1.numerical / (f0.potential - f1.potential)),
              std::abs(e1.numerical / released))
        << c.name;
  }
}

TEST(EnergyMechanism, DampingTakesOneMinusESquaredOfTheImpact) {
  for (double e : {0.3, 0.7}) {
    WorldConfig cfg;
    cfg.gravity.setZero();
    cfg.default_dt_fraction = 0.01;
    World w(cfg);
    const int s = w.add_type("s", soil_material());
    const int wall = w.add_type("wall", rigid_wall());
    w.set_interaction(s, wall, elastic(e));
    BodyDef b = sphere_body(1e-3, 2600, s, Vec3(0, 0, 1e-3 + 1e-7));
    b.velocity = Vec3(0, 0, -0.5);
    w.add_body(b);
    w.add_wall(make_plane("floor", wall, Vec3::Zero(), Vec3::UnitZ()));
    w.initialize();
    const double k0 = w.kinetic_energy();
    trace_impact(w, 1000000, [&] { return w.position(0).z() - 1e-3; });
    const EnergyTally t = w.energy();
    const double expected = (1 - e * e) * k0;
    std::printf("e = %.1f: damping tally %.5e J, (1 - e^2) KE0 = %.5e J\n", e, t.normal_damping,
                expected);
    EXPECT_NEAR(t.normal_damping / expected, 1.0, 0.01);
    std::printf("  hysteresis tally (Hertz: the trapezoid error only) %.3e of KE0\n",
                t.hysteresis / k0);
    EXPECT_NEAR(t.hysteresis, 0.0, 1e-4 * k0);
  }
}

TEST(EnergyMechanism, SlidingTakesFrictionTimesDistance) {
  // A flat clump sliding on a level plate from 0.2 m/s stops after v0^2 / (2 mu g); all its
  // kinetic energy goes to sliding, mu m g times the distance.
  WorldConfig cfg;
  World w(cfg);
  const int s = w.add_type("seed", material(5e7, 0.3, 1400));
  const int plate = w.add_type("plate", material(2e11, 0.3, 7800));
  law::Interaction p;
  p.restitution = 0.3;
  p.static_friction = 0.4;
  p.rolling = law::RollingModel::none;
  w.set_interaction(s, plate, p);
  BodyDef b;
  const double r = 1e-3, ms = 1400 * 4.0 / 3.0 * M_PI * r * r * r;
  for (int i = 0; i < 4; ++i) b.spheres.push_back({Vec3((i - 1.5) * 1.5 * r, 0, 0), r});
  b.mass = 4 * ms;
  b.inertia = Eigen::Vector3d(1.2 * ms * r * r, 5 * ms * r * r, 5 * ms * r * r).asDiagonal();
  b.type = s;
  // Start at the static overlap of each sphere (one quarter of the weight) so it does not bounce.
  const double e_star = 1.0 / ((1 - 0.09) / 5e7 + (1 - 0.09) / 2e11);
  const double d = std::pow(ms * 9.81 / (4.0 / 3.0 * e_star * std::sqrt(r)), 2.0 / 3.0);
  b.position = Vec3(0, 0, r - d);
  b.velocity = Vec3(0.2, 0, 0);
  w.add_body(b);
  w.add_wall(make_plane("plate", plate, Vec3::Zero(), Vec3::UnitZ()));
  w.initialize();
  const double k0 = w.kinetic_energy();
  w.run(static_cast<long>(0.1 / w.dt()));
  const EnergyTally t = w.energy();
  const double dist = w.position(0).x();
  std::printf(
      "sliding: distance %.5f m (v0^2/2mu g = %.5f), sliding tally %.5e J, mu m g d = %.5e J, KE0 "
      "%.5e J\n",
      dist, 0.04 / (2 * 0.4 * 9.81), t.sliding, 0.4 * b.mass * 9.81 * dist, k0);
  EXPECT_NEAR(dist / (0.04 / (2 * 0.4 * 9.81)), 1.0, 0.01);
  EXPECT_NEAR(t.sliding / (0.4 * b.mass * 9.81 * dist), 1.0, 0.01);
  EXPECT_NEAR(t.sliding / k0, 1.0, 0.01);
}

TEST(EnergyMechanism, RollingResistanceTakesTheRollingEnergy) {
  WorldConfig cfg;
  World w(cfg);
  const int ball = w.add_type("ball", soil_material());
  const int floor = w.add_type("floor", rigid_wall());
  law::Interaction p;
  p.restitution = 0.5;
  p.static_friction = 0.5;
  p.rolling_friction = 0.05;
  p.rolling = law::RollingModel::constant_torque;
  w.set_interaction(ball, floor, p);
  const double r = 2e-3, m = 2600 * 4.0 / 3.0 * M_PI * r * r * r;
  const double e_star = 1e7 / (1 - 0.09);
  const double d = std::pow(m * 9.81 / (4.0 / 3.0 * e_star * std::sqrt(r)), 2.0 / 3.0);
  BodyDef b = sphere_body(r, 2600, ball, Vec3(0, 0, r - d));
  b.velocity = Vec3(0.2, 0, 0);
  b.angular_velocity = Vec3(0, 0.2 / (r - d / 2), 0);
  w.add_body(b);
  w.add_wall(make_plane("floor", floor, Vec3::Zero(), Vec3::UnitZ()));
  w.initialize();
  const double k0 = w.kinetic_energy();
  while (w.velocity(0).x() > 1e-5) w.step();
  const EnergyTally t = w.energy();
  std::printf("rolling: rolling tally %.5e J of KE0 %.5e J, sliding %.2e J\n", t.rolling, k0,
              t.sliding);
  EXPECT_NEAR(t.rolling / k0, 1.0, 0.01);
  EXPECT_LT(t.sliding, 1e-3 * k0);
}

TEST(EnergyMechanism, EepaImpactLosesHysteresisAndKeepsTheBalance) {
  WorldConfig cfg;
  cfg.gravity.setZero();
  cfg.default_dt_fraction = 0.01;
  World w(cfg);
  const int s = w.add_type("s", soil_material());
  const int wall = w.add_type("wall", rigid_wall());
  law::Interaction p = elastic(1.0);  // no viscous damping: every loss is hysteresis
  p.normal = law::NormalModel::eepa;
  p.plasticity_ratio = 0.6;
  w.set_interaction(s, wall, p);
  BodyDef b = sphere_body(1e-3, 2600, s, Vec3(0, 0, 1e-3 + 1e-7));
  b.velocity = Vec3(0, 0, -0.5);
  w.add_body(b);
  w.add_wall(make_plane("floor", wall, Vec3::Zero(), Vec3::UnitZ()));
  w.initialize();
  const double k0 = w.kinetic_energy();
  trace_impact(w, 1000000, [&] { return w.position(0).z() - 1e-3; });
  const EnergyTally t = w.energy();
  // With e = 1 there is no viscous damping, so the bounce loses exactly the EEPA loop. Loading
  // to d stores k1 d^(n+1)/(n+1); unloading along k2 to dp = lambda^(1/n) d returns
  // k2 [(d^(n+1) - dp^(n+1))/(n+1) - dp^n (d - dp)], so the kinetic energy returned is
  // KE1/KE0 = [1 - (n+1) lambda + n lambda^((n+1)/n)] / (1 - lambda), whatever the speed.
  const double lam = 0.6, n = 1.5;
  const double returned = (1 - (n + 1) * lam + n * std::pow(lam, (n + 1) / n)) / (1 - lam);
  std::printf("EEPA impact: KE0 %.5e J, KE1 %.5e J, hysteresis %.5e J, numerical %.2e J\n", k0,
              t.kinetic, t.hysteresis, t.numerical);
  std::printf("  KE1/KE0 = %.5f, closed form %.5f\n", t.kinetic / k0, returned);
  EXPECT_NEAR(t.kinetic / k0, returned, 1e-3);
  EXPECT_NEAR((k0 - t.kinetic) / t.hysteresis, 1.0, 1e-3);
  EXPECT_GT(t.hysteresis, 0.3 * k0);
  EXPECT_LT(std::abs(t.numerical), 1e-3 * k0);
}

}  // namespace
}  // namespace seedsim::test
