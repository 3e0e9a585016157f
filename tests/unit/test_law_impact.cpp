// Law-level impacts: a single normal Hertz-Mindlin collision of two point masses integrated
// with velocity Verlet in the test (no Bullet). Restitution (Chung & Ooi Test 3 idea) and the
// Chung & Ooi Test 1 glass peak values (validation.md 1.2).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "law_fixtures.h"
#include "laws/contact_law.h"
#include "laws/time_step.h"

namespace seedsim::law {
namespace {

struct Impact {
  double e_out = 0.0;
  double delta_max = 0.0;
  double f_max = 0.0;
  double t_c = 0.0;
};

/// Two spheres of radius r and mass m on the z axis, touching at t = 0 and approaching at
/// relative speed v. Velocity Verlet; the law sees the predicted end-of-step velocity. Tensile
/// forces are kept (the law does not clip), so e_out should equal e_in (validation.md 2.3).
Impact collide(const PairLaw& law, double r, double m, double v, double dt) {
  double z_i = 0.0, z_j = 2.0 * r, v_i = 0.5 * v, v_j = -0.5 * v;
  double a_i = 0.0, a_j = 0.0;
  ContactHistory h;
  Impact out;
  double t = 0.0, delta_old = 0.0;
  for (int k = 0; k < 10'000'000; ++k) {
    v_i += 0.5 * dt * a_i;
    v_j += 0.5 * dt * a_j;
    z_i += dt * v_i;
    z_j += dt * v_j;
    t += dt;
    const double delta = 2.0 * r - (z_j - z_i);
    if (delta <= 0.0) {
      out.t_c = t - dt + dt * delta_old / (delta_old - delta);  // linear crossing of zero
      break;
    }
    ContactGeometry g;
    g.overlap = delta;
    g.normal = Vec3(0, 0, 1);  // from i to j
    g.velocity = Vec3(0, 0, (v_i + 0.5 * dt * a_i) - (v_j + 0.5 * dt * a_j));
    g.radius_eff = effective_radius(r, r);
    g.mass_eff = effective_mass(m, m);
    g.arm_i = g.arm_j = r - 0.5 * delta;
    g.dt = dt;
    const ContactResult c = evaluate_contact(law, g, h);
    a_i = c.force.z() / m;
    a_j = -c.force.z() / m;
    v_i += 0.5 * dt * a_i;
    v_j += 0.5 * dt * a_j;
    out.delta_max = std::max(out.delta_max, delta);
    out.f_max = std::max(out.f_max, c.normal_force);
    delta_old = delta;
  }
  out.e_out = (v_j - v_i) / v;
  return out;
}

TEST(Impact, HertzMindlinRestitutionEqualsTheInput) {
  // Chung & Ooi Test 3 materials (Al oxide, R = 2.5 mm, 3.9 m/s), two equal spheres here.
  Material al2o3;
  al2o3.density = 4000.0;
  al2o3.poisson_ratio = 0.23;
  al2o3.shear_modulus = 3.8e11 / (2.0 * 1.23);
  const double r = 2.5e-3, m = 4.0 / 3.0 * std::numbers::pi * r * r * r * 4000.0, v = 3.9;
  for (double e : {0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9}) {
    Interaction p;
    p.restitution = e;
    const PairLaw law = make_pair_law(p, al2o3, al2o3);
    const double t_c = hertz_contact_time(law.e_star, r / 2, m / 2, v);
    const Impact x = collide(law, r, m, v, t_c / 2000);
    EXPECT_NEAR(x.e_out, e, 0.005 * e) << "e_in " << e;
    std::printf("HM restitution e_in %.1f e_out %.5f (rel err %.1e)\n", e, x.e_out,
                std::abs(x.e_out / e - 1));
  }
}

TEST(Impact, ChungOoiTest1GlassPeakValuesConvergeWithTheStep) {
  const Material g = test::glass();
  const double r = 0.010, m = 4.0 / 3.0 * std::numbers::pi * r * r * r * 2800.0, v = 20.0;
  Interaction p;
  p.restitution = 1.0;  // elastic, no damping
  const PairLaw law = make_pair_law(p, g, g);
  const double r_star = effective_radius(r, r), m_star = effective_mass(m, m);
  EXPECT_NEAR(m_star, 5.864e-3, 1e-6);
  // closed forms (validation.md 1.2) and the table values they round to
  const double d_ref = hertz_max_overlap(law.e_star, r_star, m_star, v);
  const double f_ref = hertz_normal(law.e_star, r_star, d_ref).f_spring;
  const double t_ref = hertz_contact_time(law.e_star, r_star, m_star, v);
  EXPECT_NEAR(d_ref, 274.11e-6, 0.01e-6);
  EXPECT_NEAR(f_ref, 10697.0, 1.0);
  // The table's 40.35 us uses the constant 2.94392; the exact 2 int_0^1 (1 - x^2.5)^-0.5 dx is
  // 2.9432752, i.e. 40.339 us. Both are well inside the 1 % asked of the impact below.
  EXPECT_NEAR(t_ref, 40.339e-6, 0.001e-6);
  EXPECT_NEAR(t_ref * v / d_ref, 2.9432752, 1e-7);
  double last[3] = {1, 1, 1};
  for (double steps : {50.0, 200.0, 800.0}) {
    const Impact x = collide(law, r, m, v, t_ref / steps);
    const double err[3] = {std::abs(x.delta_max / 274.11e-6 - 1), std::abs(x.f_max / 10697.0 - 1),
                           std::abs(x.t_c / 40.35e-6 - 1)};
    const double err_cf[3] = {std::abs(x.delta_max / d_ref - 1), std::abs(x.f_max / f_ref - 1),
                              std::abs(x.t_c / t_ref - 1)};
    for (int q = 0; q < 3; ++q) {
      EXPECT_LT(err[q], 0.01) << "quantity " << q << " at " << steps << " steps";
      // the error against the closed form shrinks with dt (down to the 1e-7 floor)
      EXPECT_TRUE(err_cf[q] < last[q] || err_cf[q] < 1e-7)
          << "quantity " << q << " at " << steps << " steps: " << err_cf[q] << " vs " << last[q];
      last[q] = err_cf[q];
    }
    EXPECT_NEAR(x.e_out, 1.0, 1e-3);
    RecordProperty(
        "steps_" + std::to_string(static_cast<int>(steps)),
        std::to_string(err[0]) + " " + std::to_string(err[1]) + " " + std::to_string(err[2]));
    std::printf(
        "T1 glass %4.0f steps/contact: vs table dmax %.2e Fmax %.2e t_c %.2e; vs closed form "
        "%.2e %.2e %.2e; e_out %.6f\n",
        steps, err[0], err[1], err[2], err_cf[0], err_cf[1], err_cf[2], x.e_out);
  }
}

TEST(TimeStep, RayleighAndHertzDurationAgainstTheTables) {
  // validation.md 1.2: 1.29e-5 s (glass, R = 10 mm), 1.38e-6 s (Al oxide, R = 2.5 mm)
  EXPECT_NEAR(rayleigh_time_step(0.010, 2800.0, 2e10, 0.2), 1.29e-5, 0.005e-5);
  EXPECT_NEAR(rayleigh_time_step(2.5e-3, 4000.0, 3.8e11 / 2.46, 0.23), 1.38e-6, 0.005e-6);
  // T3 Al oxide on a rigid wall at 3.9 m/s: delta_max 8.089 um, t_c 6.106 us
  const double e_star = 3.8e11 / (1 - 0.23 * 0.23);
  const double m = 4.0 / 3.0 * std::numbers::pi * std::pow(2.5e-3, 3) * 4000.0;
  EXPECT_NEAR(hertz_max_overlap(e_star, 2.5e-3, m, 3.9), 8.089e-6, 0.001e-6);
  EXPECT_NEAR(hertz_contact_time(e_star, 2.5e-3, m, 3.9), 6.106e-6, 0.002e-6);
  EXPECT_NEAR(steps_per_oscillation(1e-3, 1e5, 1e-6), 2.0 * std::numbers::pi * 1e-4 / 1e-6, 1e-9);
}

}  // namespace
}  // namespace seedsim::law
