// Chung & Ooi (2011) tests 1-3 with Bullet in the loop, against the closed-form Hertz impact
// (validation.md 1.2), plus restitution and energy conservation.
#include <gtest/gtest.h>

#include <cmath>

#include "common/error.h"
#include "fixtures.h"
#include "laws/time_step.h"

namespace seedsim::test {
namespace {

struct Expected {
  double delta_max, f_max, t_c;
};

Expected hertz(double e_star, double r_star, double m_star, double v) {
  const double d = law::hertz_max_overlap(e_star, r_star, m_star, v);
  return {d, 4.0 / 3.0 * e_star * std::sqrt(r_star) * std::pow(d, 1.5),
          law::hertz_contact_time(e_star, r_star, m_star, v)};
}

// Test 1: two identical glass spheres, R = 10 mm, +-10 m/s.
ImpactTrace glass_pair(double dt_fraction, double* rayleigh = nullptr) {
  WorldConfig cfg;
  cfg.gravity.setZero();
  cfg.default_dt_fraction = dt_fraction;
  World w(cfg);
  const int glass = w.add_type("glass", material(4.8e10, 0.2, 2800));
  w.set_interaction(glass, glass, elastic());
  const double r = 0.01;
  BodyDef a = sphere_body(r, 2800, glass, Vec3(-r - 1e-6, 0, 0));
  BodyDef b = sphere_body(r, 2800, glass, Vec3(r + 1e-6, 0, 0));
  a.velocity = Vec3(10, 0, 0);
  b.velocity = Vec3(-10, 0, 0);
  w.add_body(a);
  w.add_body(b);
  w.initialize();
  if (rayleigh) *rayleigh = w.rayleigh_time_step();
  return trace_impact(w, 100000, [&] { return (w.position(1) - w.position(0)).norm() - 2 * r; });
}

TEST(ChungOoi, Test1GlassSpheresMatchHertz) {
  const ImpactTrace tr = glass_pair(0.005);
  // E* = E / (2 (1 - nu^2)), R* = R/2, m* = m/2, approach speed 20 m/s.
  const double m = 2800 * 4.0 / 3.0 * M_PI * 1e-6;
  const Expected ex = hertz(4.8e10 / (2 * (1 - 0.04)), 0.005, m / 2, 20.0);
  EXPECT_NEAR(ex.delta_max, 274.11e-6, 0.01e-6);  // validation.md table
  EXPECT_NEAR(tr.max_overlap / ex.delta_max, 1.0, 0.01);
  EXPECT_NEAR(tr.max_force / ex.f_max, 1.0, 0.01);
  EXPECT_NEAR(tr.duration() / ex.t_c, 1.0, 0.01);
  RecordProperty("delta_max_rel_err", std::to_string(tr.max_overlap / ex.delta_max - 1));
  RecordProperty("f_max_rel_err", std::to_string(tr.max_force / ex.f_max - 1));
  RecordProperty("t_c_rel_err", std::to_string(tr.duration() / ex.t_c - 1));
  std::printf(
      "T1 glass: delta_max %.5g um (err %.3g%%), F_max %.6g N (err %.3g%%), t_c %.5g us (err "
      "%.3g%%)\n",
      tr.max_overlap * 1e6, 100 * (tr.max_overlap / ex.delta_max - 1), tr.max_force,
      100 * (tr.max_force / ex.f_max - 1), tr.duration() * 1e6, 100 * (tr.duration() / ex.t_c - 1));
}

TEST(ChungOoi, Test1ErrorShrinksWithTimeStep) {
  const double m = 2800 * 4.0 / 3.0 * M_PI * 1e-6;
  const Expected ex = hertz(4.8e10 / (2 * (1 - 0.04)), 0.005, m / 2, 20.0);
  double prev_f = 1e300, prev_t = 1e300;
  for (double frac : {0.08, 0.04, 0.02}) {
    const ImpactTrace tr = glass_pair(frac);
    const double ef = std::abs(tr.max_force / ex.f_max - 1);
    const double et = std::abs(tr.duration() / ex.t_c - 1);
    std::printf("dt = %.3f T_R: F_max err %.3e, t_c err %.3e\n", frac, ef, et);
    EXPECT_LT(ef, prev_f);
    EXPECT_LT(et, prev_t);
    prev_f = ef;
    prev_t = et;
  }
}

// Test 2: Al alloy sphere, R = 0.1 m, 0.2 m/s onto a rigid plane.
TEST(ChungOoi, Test2AluminiumOnRigidWall) {
  WorldConfig cfg;
  cfg.gravity.setZero();
  cfg.default_dt_fraction = 0.005;
  World w(cfg);
  const int al = w.add_type("al", material(7.0e10, 0.3, 2699));
  const int wall = w.add_type("wall", rigid_wall());
  w.set_interaction(al, wall, elastic());
  const double r = 0.1;
  BodyDef s = sphere_body(r, 2699, al, Vec3(0, 0, r + 1e-7));
  s.velocity = Vec3(0, 0, -0.2);
  w.add_body(s);
  w.add_wall(make_plane("floor", wall, Vec3::Zero(), Vec3::UnitZ()));
  w.initialize();
  const ImpactTrace tr = trace_impact(w, 1000000, [&] { return w.position(0).z() - r; });
  const double m = 2699 * 4.0 / 3.0 * M_PI * r * r * r;
  const Expected ex = hertz(7.0e10 / (1 - 0.09), r, m, 0.2);
  EXPECT_NEAR(ex.delta_max, 49.72e-6, 0.01e-6);
  EXPECT_NEAR(ex.f_max, 11370, 1);
  EXPECT_NEAR(tr.max_overlap / ex.delta_max, 1.0, 0.01);
  EXPECT_NEAR(tr.max_force / ex.f_max, 1.0, 0.01);
  EXPECT_NEAR(tr.duration() / ex.t_c, 1.0, 0.01);
  EXPECT_NEAR(w.velocity(0).z(), 0.2, 0.2 * 1e-4);  // elastic: comes back at 0.2 m/s
  std::printf("T2 Al: delta_max err %.3g%%, F_max err %.3g%%, t_c err %.3g%%\n",
              100 * (tr.max_overlap / ex.delta_max - 1), 100 * (tr.max_force / ex.f_max - 1),
              100 * (tr.duration() / ex.t_c - 1));
}

// Test 3: Al oxide sphere R = 2.5 mm at 3.9 m/s onto a rigid plane, e = 0.1 ... 0.9. The
// attractive damping force near the end of contact is kept (not clipped), which is what makes
// e_out = e_in for Tsuji's damping (validation.md 2.3); contact ends at zero overlap.
TEST(ChungOoi, Test3RestitutionOutEqualsIn) {
  for (double e_in : {0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9}) {
    WorldConfig cfg;
    cfg.gravity.setZero();
    cfg.default_dt_fraction = 0.01;
    World w(cfg);
    const int ox = w.add_type("oxide", material(3.8e11, 0.23, 4000));
    const int wall = w.add_type("wall", rigid_wall());
    w.set_interaction(ox, wall, elastic(e_in));
    const double r = 2.5e-3;
    BodyDef s = sphere_body(r, 4000, ox, Vec3(0, 0, r + 1e-8));
    s.velocity = Vec3(0, 0, -3.9);
    w.add_body(s);
    w.add_wall(make_plane("floor", wall, Vec3::Zero(), Vec3::UnitZ()));
    w.initialize();
    const ImpactTrace tr = trace_impact(w, 100000, [&] { return w.position(0).z() - r; });
    ASSERT_GT(tr.t_end, 0);
    const double e_out = w.velocity(0).z() / 3.9;
    std::printf("e_in %.1f e_out %.5f\n", e_in, e_out);
    EXPECT_NEAR(e_out / e_in, 1.0, 0.01) << "e_in = " << e_in;
  }
}

TEST(Energy, ElasticObliqueCollisionConservesEnergy) {
  WorldConfig cfg;
  cfg.gravity.setZero();
  cfg.default_dt_fraction = 0.01;
  World w(cfg);
  const int glass = w.add_type("glass", material(4.8e10, 0.2, 2800));
  w.set_interaction(glass, glass, elastic(1.0, 0.0));
  const double r = 0.01;
  BodyDef a = sphere_body(r, 2800, glass, Vec3(-r - 1e-6, 0, 0));
  BodyDef b = sphere_body(r * 0.7, 2800, glass, Vec3(0.7 * r + 1e-6, 0.006, 0.002));
  a.velocity = Vec3(2, 0.1, 0);
  b.velocity = Vec3(-2, 0, 0.3);
  w.add_body(a);
  w.add_body(b);
  w.initialize();
  const double e0 = w.kinetic_energy();
  const Vec3 p0 = w.mass(0) * w.velocity(0) + w.mass(1) * w.velocity(1);
  const ImpactTrace tr =
      trace_impact(w, 100000, [&] { return (w.position(1) - w.position(0)).norm() - 1.7 * r; });
  ASSERT_GT(tr.t_end, 0);
  const double rel = std::abs(w.kinetic_energy() - e0) / e0;
  const Vec3 p1 = w.mass(0) * w.velocity(0) + w.mass(1) * w.velocity(1);
  std::printf("elastic oblique collision: relative energy change %.3e, momentum change %.3e\n", rel,
              (p1 - p0).norm() / p0.norm());
  EXPECT_LT(rel, 1e-6);
  EXPECT_LT((p1 - p0).norm(), 1e-12 * (w.mass(0) + w.mass(1)));
}

TEST(Energy, ElasticHeadOnCollisionReturnsKineticEnergy) {
  WorldConfig cfg;
  cfg.gravity.setZero();
  cfg.default_dt_fraction = 0.01;
  World w(cfg);
  const int glass = w.add_type("glass", material(4.8e10, 0.2, 2800));
  w.set_interaction(glass, glass, elastic(1.0, 0.0));
  const double r = 0.01;
  BodyDef a = sphere_body(r, 2800, glass, Vec3(-r - 1e-6, 0, 0));
  BodyDef b = sphere_body(r, 2800, glass, Vec3(r + 1e-6, 0, 0));
  a.velocity = Vec3(3, 0, 0);
  b.velocity = Vec3(-1, 0, 0);
  w.add_body(a);
  w.add_body(b);
  w.initialize();
  const double e0 = w.kinetic_energy();
  trace_impact(w, 100000, [&] { return (w.position(1) - w.position(0)).norm() - 2 * r; });
  const double rel = std::abs(w.kinetic_energy() - e0) / e0;
  std::printf("elastic head-on collision: relative kinetic energy change %.3e\n", rel);
  EXPECT_LT(rel, 1e-6);
  // Equal masses, elastic: velocities exchange.
  EXPECT_NEAR(w.velocity(0).x(), -1.0, 1e-5);
  EXPECT_NEAR(w.velocity(1).x(), 3.0, 1e-5);
}

TEST(TimeStep, RefusesUnsafeStepNamingTheNumbers) {
  WorldConfig cfg;
  cfg.dt = 1e-4;
  World w(cfg);
  const int s = w.add_type("soil", material(1e7, 0.3, 2600));
  w.set_interaction(s, s, elastic(0.5));
  w.add_body(sphere_body(1e-3, 2600, s, Vec3::Zero()));
  try {
    w.initialize();
    FAIL() << "expected a refusal";
  } catch (const ParameterError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("dt = 0.0001 s"), std::string::npos) << m;
    EXPECT_NE(m.find("Rayleigh"), std::string::npos) << m;
    EXPECT_NE(m.find("8.8"), std::string::npos) << m;  // T_R = 8.83e-05 s for this sphere
  }
  WorldConfig ok = cfg;
  ok.allow_unsafe_dt = true;
  World w2(ok);
  const int s2 = w2.add_type("soil", material(1e7, 0.3, 2600));
  w2.set_interaction(s2, s2, elastic(0.5));
  w2.add_body(sphere_body(1e-3, 2600, s2, Vec3::Zero()));
  EXPECT_NO_THROW(w2.initialize());
}

TEST(TimeStep, DefaultIsTwentyPercentOfRayleigh) {
  World w(WorldConfig{});
  const int s = w.add_type("soil", material(1e7, 0.3, 2600));
  w.set_interaction(s, s, elastic(0.5));
  w.add_body(sphere_body(1e-3, 2600, s, Vec3::Zero()));
  w.initialize();
  // T_R = pi R sqrt(rho/G) / (0.1631 nu + 0.8766), G = E / 2.6
  const double tr = M_PI * 1e-3 * std::sqrt(2600 / (1e7 / 2.6)) / (0.1631 * 0.3 + 0.8766);
  EXPECT_NEAR(w.rayleigh_time_step(), tr, 1e-12);
  EXPECT_NEAR(w.dt(), 0.2 * tr, 1e-12);
}

}  // namespace
}  // namespace seedsim::test
