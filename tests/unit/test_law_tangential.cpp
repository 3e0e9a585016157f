// Tangential spring, Coulomb limit, rolling resistance, and objectivity of the composed law.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <vector>

#include "law_fixtures.h"
#include "laws/contact_law.h"
#include "laws/tangential.h"

namespace seedsim::law {
namespace {

ContactGeometry sliding_geometry(const Vec3& v_t, double dt) {
  ContactGeometry g;
  g.overlap = 1e-5;
  g.normal = Vec3(0, 0, 1);
  g.velocity = v_t + Vec3(0, 0, 0.0);
  g.dt = dt;
  return g;
}

TEST(Tangential, SticksBelowTheLimitWithForceMinusKtXi) {
  const double k_t = 2e5, dt = 1e-5;
  const Vec3 v(0.01, -0.02, 0.0);
  for (TangentialSpring form :
       {TangentialSpring::total_displacement, TangentialSpring::incremental_force}) {
    Vec3 spring = Vec3::Zero();
    TangentialResult r;
    for (int k = 1; k <= 50; ++k) {
      r = tangential_step(form, k_t, 0.0, 1e3, sliding_geometry(v, dt), spring);
      const Vec3 xi = v * (k * dt);
      ASSERT_FALSE(r.sliding);
      ASSERT_NEAR((r.force + k_t * xi).norm(), 0.0, 1e-12 * k_t * xi.norm()) << to_string(form);
    }
    EXPECT_NEAR(r.stored, 0.5 * k_t * (v * 50 * dt).squaredNorm(), 1e-12);
    EXPECT_EQ(r.dissipated_sliding, 0.0);
  }
}

TEST(Tangential, SlidesAtTheLimitAndDissipatesLimitTimesSlip) {
  const double k_t = 2e5, dt = 1e-5, limit = 0.3;
  const Vec3 v(0.03, 0.04, 0.0);  // |v| = 0.05 m/s
  for (TangentialSpring form :
       {TangentialSpring::total_displacement, TangentialSpring::incremental_force}) {
    Vec3 spring = Vec3::Zero();
    double dissipated = 0.0;
    const int steps = 400;  // travel 2e-4 m, elastic part limit / k_t = 1.5e-6 m
    TangentialResult r;
    for (int k = 0; k < steps; ++k) {
      r = tangential_step(form, k_t, 0.0, limit, sliding_geometry(v, dt), spring);
      dissipated += r.dissipated_sliding;
    }
    EXPECT_TRUE(r.sliding);
    EXPECT_NEAR(r.force.norm(), limit, 1e-12);
    EXPECT_NEAR(r.force.normalized().dot(-v.normalized()), 1.0, 1e-12) << "opposes the slip";
    const double slip = v.norm() * steps * dt - limit / k_t;
    EXPECT_NEAR(dissipated, limit * slip, 1e-9 * limit * slip) << to_string(form);
    // after a slip only the elastic part is kept: the spring holds exactly the limit
    const double spring_force =
        form == TangentialSpring::total_displacement ? k_t * spring.norm() : spring.norm();
    EXPECT_NEAR(spring_force, limit, 1e-12);
  }
}

TEST(Tangential, ComposedLawUsesMindlinStiffnessAndMuFn) {
  Interaction p;
  p.restitution = 1.0;  // no damping, so the spring is seen alone
  p.static_friction = 0.4;
  const PairLaw law = make_pair_law(p, test::glass(), test::glass());
  ContactGeometry g;
  g.overlap = 1e-5;
  g.radius_eff = 5e-3;
  g.mass_eff = 5.864e-3;
  g.dt = 1e-8;
  g.velocity = Vec3(0.5, 0.0, 0.0);
  ContactHistory h;
  ContactResult r = evaluate_contact(law, g, h);
  const double s_t = 8.0 * law.g_star * std::sqrt(5e-3 * 1e-5);  // S_t = 8 G* sqrt(R* delta)
  EXPECT_NEAR(r.force.x(), -s_t * 0.5 * 1e-8, 1e-12 * s_t * 0.5e-8);
  EXPECT_FALSE(r.sliding);
  // A long push slides at mu F_n.
  g.dt = 1e-4;
  for (int k = 0; k < 5; ++k) r = evaluate_contact(law, g, h);
  const double f_n = hertz_normal(law.e_star, 5e-3, 1e-5).f_spring;
  EXPECT_TRUE(r.sliding);
  EXPECT_NEAR(std::abs(r.force.x()), 0.4 * f_n, 1e-12 * f_n);
  EXPECT_NEAR(r.force.z(), -f_n, 1e-12 * f_n);
}

TEST(Tangential, RotatingTheFrameRotatesTheSpringAndKeepsItsLength) {
  const Vec3 n0(0, 0, 1);
  const double theta = 0.3;
  const Eigen::AngleAxisd q(theta, Vec3::UnitY());
  const Vec3 n1 = q * n0;
  // A spring along the tilt direction, and one along the tilt axis: the new plane holds
  // exactly the rotated spring.
  for (const Vec3& s : {Vec3(2e-6, 0, 0), Vec3(0, 2e-6, 0)}) {
    const Vec3 r = rotate_onto_plane(s, n1);
    EXPECT_NEAR((r - q * s).norm(), 0.0, 1e-12 * s.norm());
  }
  // A general spring: length kept exactly, in the new plane, direction right to O(theta^2)
  // for a small per-step rotation (the projection-and-rescale of LAMMPS/LIGGGHTS).
  const Vec3 s(1.5e-6, -2e-6, 0);
  const double small = 1e-3;
  const Eigen::AngleAxisd qs(small, Vec3(1, 1, 0).normalized());
  const Vec3 r = rotate_onto_plane(s, qs * n0);
  EXPECT_NEAR(r.norm(), s.norm(), 1e-15 * s.norm());
  EXPECT_NEAR(r.dot(qs * n0), 0.0, 1e-15 * s.norm());
  EXPECT_NEAR((r - qs * s).norm(), 0.0, small * small * s.norm());
  // A spring that is all normal has no tangential part left.
  EXPECT_EQ(rotate_onto_plane(Vec3(0, 0, 1e-6), n0), Vec3::Zero());
}

TEST(Tangential, EepaCoulombLimitIncludesAdhesionAndVanishesOnTheAdhesiveBranch) {
  Interaction p;
  p.normal = NormalModel::eepa;
  p.plasticity_ratio = 0.6;
  p.surface_energy = 5.0;
  p.pull_off_force = -2e-3;
  p.tensile_exponent = 1.2;
  const double e_star = effective_youngs_modulus(test::soft(), test::rigid_wall());
  const EepaConstants c = eepa_constants(p, e_star, 1e-3);
  ContactHistory h;
  bool seen[5] = {};
  for (double d : test::walk({0.0, 50e-6, 1e-7}, 0.1e-6)) {
    const NormalResult r = eepa_normal(c, d, h);
    seen[static_cast<int>(r.branch)] = true;
    const double dx = std::pow(d, 1.2);
    if (r.branch == Branch::adhesive) {
      ASSERT_EQ(r.limit_force, 0.0) << d;
    } else {
      // mu | f_hys + k_adh delta^chi - f0 | (Thakur 2014 eq. 13)
      ASSERT_NEAR(r.limit_force, std::abs(r.f_spring + h.k_adh * dx - c.f0), 1e-15) << d;
      if (r.branch == Branch::loading) {
        ASSERT_NEAR(r.limit_force, c.k1 * std::pow(d, 1.5) + h.k_adh * dx, 1e-12);
      }
    }
  }
  EXPECT_TRUE(seen[2] && seen[3] && seen[4]);
  // Through the composed law: a sliding EEPA contact on the unloading branch slides at
  // mu (k2 (d^n - dp^n) + k_adh d^chi).
  p.static_friction = 0.5;
  p.restitution = 1.0;
  const PairLaw law = make_pair_law(p, test::soft(), test::rigid_wall());
  ContactHistory hc;
  for (double d : test::walk({0.0, 50e-6, 40e-6}, 1e-6)) {
    evaluate_contact(law, test::quasi_static(d, 1e-3), hc);
  }
  ContactGeometry g = test::quasi_static(40e-6, 1e-3);
  g.velocity = Vec3(1.0, 0, 0);
  g.dt = 1e-3;
  const ContactResult r = evaluate_contact(law, g, hc);
  ASSERT_EQ(r.branch, Branch::unloading);
  const double lim = 0.5 * (c.k2 * (std::pow(40e-6, 1.5) - std::pow(hc.delta_p, 1.5)) +
                            hc.k_adh * std::pow(40e-6, 1.2));
  EXPECT_TRUE(r.sliding);
  EXPECT_NEAR(std::abs(r.force.x()), lim, 1e-12 * lim);
}

// ---- rolling ------------------------------------------------------------------------------------

TEST(Rolling, ConstantTorqueIsMinusMuRFnRiOmegaHat) {
  ContactGeometry g;
  g.omega_i = Vec3(0, 3.0, 4.0);
  g.omega_j = Vec3(-1.0, 0, 0);
  g.arm_i = 2e-3;
  g.arm_j = 5e-3;
  g.dt = 1e-5;
  g.rolling_inertia_i = 1e-6;
  g.rolling_inertia_j = 1e-6;
  const RollingResult r = rolling_constant_torque(0.1, 20.0, g);
  // each body brakes its own spin: tau_i = -mu_r F_n R_i omega_i / |omega_i|
  EXPECT_NEAR((r.torque_i - (-0.1 * 20.0 * 2e-3) * Vec3(0, 0.6, 0.8)).norm(), 0.0, 1e-15);
  EXPECT_NEAR((r.torque_j - (-0.1 * 20.0 * 5e-3) * Vec3(-1, 0, 0)).norm(), 0.0, 1e-15);
  EXPECT_NEAR(r.dissipated, (0.1 * 20.0 * 2e-3 * 5.0 + 0.1 * 20.0 * 5e-3 * 1.0) * 1e-5, 1e-15);
  // a wall gets nothing; omega = 0 gets nothing
  g.j_is_wall = true;
  EXPECT_EQ(rolling_constant_torque(0.1, 20.0, g).torque_j, Vec3::Zero());
  g.omega_i = Vec3::Zero();
  EXPECT_EQ(rolling_constant_torque(0.1, 20.0, g).torque_i, Vec3::Zero());
}

TEST(Rolling, ConstantTorqueCannotReverseTheSpinInOneStep) {
  ContactGeometry g;
  g.omega_i = Vec3(0, 1e-3, 0);  // nearly stopped
  g.arm_i = 2e-3;
  g.dt = 1e-4;
  g.rolling_inertia_i = 1e-7;
  g.j_is_wall = true;
  const RollingResult r = rolling_constant_torque(0.1, 20.0, g);
  // unclipped |tau| = 4e-3 N m would reverse omega; clipped to I omega / dt = 1e-6 N m
  EXPECT_NEAR(r.torque_i.norm(), 1e-7 * 1e-3 / 1e-4, 1e-18);
  const Vec3 omega_next = g.omega_i + r.torque_i * g.dt / g.rolling_inertia_i;
  EXPECT_NEAR(omega_next.norm(), 0.0, 1e-15);
  EXPECT_GE(omega_next.y(), -1e-18);
}

TEST(Rolling, TypeCStiffnessAndLimit) {
  const double k_n = 3e5, mu_r = 0.2, f_n = 10.0, r_star = 4e-3;
  ContactGeometry g;
  g.radius_eff = r_star;
  g.omega_i = Vec3(2.0, 0, 0.7);  // the 0.7 about the normal is twisting, not rolling
  g.dt = 1e-5;
  Vec3 spring = Vec3::Zero();
  RollingResult r = rolling_epsd(mu_r, 0.0, k_n, f_n, g, spring);
  const double k_r = 2.25 * k_n * mu_r * mu_r * r_star * r_star;
  EXPECT_NEAR((r.torque_i - Vec3(-k_r * 2.0 * 1e-5, 0, 0)).norm(), 0.0, 1e-15 * k_r);
  EXPECT_EQ(r.torque_j, -r.torque_i);
  // keep rolling: the spring saturates at mu_r R* F_n and dissipates limit * excess rotation
  double dissipated = r.dissipated;
  for (int k = 0; k < 2000; ++k) {
    r = rolling_epsd(mu_r, 0.0, k_n, f_n, g, spring);
    dissipated += r.dissipated;
  }
  const double limit = mu_r * r_star * f_n;
  EXPECT_NEAR(r.torque_i.norm(), limit, 1e-12 * limit);
  EXPECT_NEAR(dissipated, limit * (2001 * 2.0 * 1e-5 - limit / k_r), 1e-9 * limit);
  // damping: -eta 2 sqrt(I_r k_r) omega_r, with I_r of two bodies in series
  g.rolling_inertia_i = 2e-7;
  g.rolling_inertia_j = 3e-7;
  spring = Vec3::Zero();
  r = rolling_epsd(mu_r, 0.3, k_n, f_n, g, spring);
  const double c_r = 0.3 * 2.0 * std::sqrt(1.2e-7 * k_r);
  EXPECT_NEAR(r.torque_i.x(), -k_r * 2.0 * 1e-5 - c_r * 2.0, 1e-12 * c_r);
}

TEST(Rolling, RelativeCdtOpposesTheRelativeRollingVelocityWithMuRFnRStar) {
  const double mu_r = 0.05, f_n = 12.0, r_star = 0.5e-3;
  ContactGeometry g;
  g.normal = Vec3(0, 0, 1);
  g.radius_eff = r_star;
  g.omega_i = Vec3(3.0, 1.0, 7.0);  // 7 about the normal on i and 2 on j: torsion, no rolling
  g.omega_j = Vec3(-1.0, 4.0, 2.0);
  g.arm_i = g.arm_j = 1e-3;
  g.rolling_inertia_i = g.rolling_inertia_j = 1e-12;  // tiny: a clip would show
  g.dt = 1e-5;
  const RollingResult r = rolling_relative_cdt(mu_r, f_n, g);
  // w_r = (4, -3, 0): the torque on i is -mu_r F_n R* (0.8, -0.6, 0), on j the opposite
  const double m = mu_r * f_n * r_star;
  EXPECT_NEAR((r.torque_i - (-m) * Vec3(0.8, -0.6, 0)).norm(), 0.0, 1e-15 * m);
  EXPECT_EQ(r.torque_j, -r.torque_i);
  EXPECT_NEAR(r.torque_i.norm(), m, 1e-15 * m);  // full size: no clip, whatever the inertia
  // dissipation M |w_r| dt, the work of the pair of torques on the relative rotation
  EXPECT_NEAR(r.dissipated, m * 5.0 * 1e-5, 1e-12 * m * 5e-5);
  // the sign of the normal force does not matter (it enters by its size), its size does
  EXPECT_EQ(rolling_relative_cdt(mu_r, -f_n, g).torque_i, r.torque_i);
  EXPECT_NEAR(rolling_relative_cdt(mu_r, 2 * f_n, g).torque_i.norm(), 2 * m, 1e-15 * m);
}

TEST(Rolling, RelativeCdtIsZeroWithoutRelativeRollingAndTheWallTakesNothing) {
  ContactGeometry g;
  g.normal = Vec3(0.6, 0, 0.8);
  g.radius_eff = 1e-3;
  g.dt = 1e-5;
  // two spheres turning together at the same rate: constant_torque brakes both, cdt neither
  g.omega_i = g.omega_j = Vec3(0, 5.0, 0);
  g.arm_i = g.arm_j = 1e-3;
  const RollingResult same = rolling_relative_cdt(0.1, 10.0, g);
  EXPECT_EQ(same.torque_i, Vec3::Zero());
  EXPECT_EQ(same.torque_j, Vec3::Zero());
  EXPECT_EQ(same.dissipated, 0.0);
  EXPECT_GT(rolling_constant_torque(0.1, 10.0, g).torque_i.norm(), 0.0);
  // relative rotation about the normal only (twisting): removed, no torque
  g.omega_i = g.omega_j + 3.0 * g.normal;
  EXPECT_EQ(rolling_relative_cdt(0.1, 10.0, g).torque_i.norm(), 0.0);
  // a sphere rolling on a static wall: omega_j = 0, the torque on i only, against omega_i
  g.omega_j = Vec3::Zero();
  g.omega_i = Vec3(0, 2.0, 0);
  g.j_is_wall = true;
  const RollingResult w = rolling_relative_cdt(0.1, 10.0, g);
  EXPECT_NEAR((w.torque_i - Vec3(0, -0.1 * 10.0 * 1e-3, 0)).norm(), 0.0, 1e-18);
  EXPECT_EQ(w.torque_j, Vec3::Zero());
  // no normal force, no torque
  EXPECT_EQ(rolling_relative_cdt(0.1, 0.0, g).torque_i, Vec3::Zero());
}

TEST(Rolling, ComposedRelativeCdtGivesEqualAndOppositeTorquesFromTheSpringForce) {
  Interaction p;
  p.restitution = 0.5;
  p.static_friction = 0.5;
  p.rolling_friction = 0.05;
  p.rolling = RollingModel::relative_cdt;
  const PairLaw law = make_pair_law(p, test::soft(), test::soft());
  ContactGeometry g;
  g.overlap = 10e-6;
  g.normal = Vec3(0, 0, 1);
  g.velocity = Vec3(0, 0, 0.01);  // approaching: damping adds to the normal force
  g.omega_i = Vec3(1.0, 0, 0);
  g.omega_j = Vec3(0, 1.0, 0);
  g.radius_eff = 0.5e-3;
  g.mass_eff = 1e-6;
  g.arm_i = g.arm_j = 1e-3;
  g.dt = 1e-6;
  ContactHistory h;
  const ContactResult r = evaluate_contact(law, g, h);
  EXPECT_EQ(r.torque_j, -r.torque_i);
  // the size uses the spring force (as constant_torque does), not spring + damping
  EXPECT_NEAR(r.torque_i.norm(), 0.05 * r.f_spring * 0.5e-3, 1e-12 * r.torque_i.norm());
  EXPECT_NE(r.f_spring, r.normal_force);
  EXPECT_NEAR(r.torque_i.normalized().dot(Vec3(-1, 1, 0).normalized()), 1.0, 1e-12);
  EXPECT_NEAR(r.energy.rolling, r.torque_i.norm() * std::sqrt(2.0) * 1e-6,
              1e-12 * r.energy.rolling);
}

// ---- objectivity --------------------------------------------------------------------------------

PairLaw full_law(RollingModel rolling) {
  Interaction p;
  p.normal = NormalModel::eepa;
  p.plasticity_ratio = 0.5;
  p.surface_energy = 2.0;
  p.pull_off_force = -1e-3;
  p.restitution = 0.5;
  p.static_friction = 0.3;
  p.rolling_friction = 0.1;
  p.rolling = rolling;
  return make_pair_law(p, test::soft(), test::soft());
}

ContactGeometry pair_geometry(int step) {
  ContactGeometry g;
  const double s = step;
  g.overlap = 20e-6 + 3e-6 * std::sin(0.7 * s);
  g.normal = Vec3(0.1 * std::sin(0.05 * s), 0.05 * s * 0.01, 1.0).normalized();
  g.velocity = Vec3(0.03, -0.01 + 0.002 * s, 0.02 * std::cos(0.7 * s));
  g.omega_i = Vec3(1.0, 2.0 - 0.1 * s, -0.5);
  g.omega_j = Vec3(-0.3, 0.4, 1.5);
  g.arm_i = 2e-3;
  g.arm_j = 3e-3;
  g.radius_eff = 1.2e-3;
  g.mass_eff = 1e-4;
  g.rolling_inertia_i = 3e-9;
  g.rolling_inertia_j = 8e-9;
  g.dt = 2e-6;
  return g;
}

TEST(Objectivity, SwappingTheBodiesFlipsTheForceAndSwapsTheTorques) {
  for (RollingModel rm :
       {RollingModel::constant_torque, RollingModel::epsd, RollingModel::relative_cdt}) {
    const PairLaw law = full_law(rm);
    ContactHistory a, b;
    for (int k = 0; k < 40; ++k) {
      const ContactGeometry g = pair_geometry(k);
      ContactGeometry s = g;
      s.normal = -g.normal;
      s.velocity = -g.velocity;
      std::swap(s.omega_i, s.omega_j);
      std::swap(s.arm_i, s.arm_j);
      std::swap(s.rolling_inertia_i, s.rolling_inertia_j);
      const ContactResult ra = evaluate_contact(law, g, a);
      const ContactResult rb = evaluate_contact(law, s, b);
      const double f = ra.force.norm();
      ASSERT_NEAR((rb.force + ra.force).norm(), 0.0, 1e-12 * f) << k;
      ASSERT_NEAR((rb.torque_i - ra.torque_j).norm(), 0.0, 1e-12 * ra.torque_i.norm() + 1e-20);
      ASSERT_NEAR((rb.torque_j - ra.torque_i).norm(), 0.0, 1e-12 * ra.torque_i.norm() + 1e-20);
      ASSERT_EQ(ra.branch, rb.branch);
      // the history of the swapped contact holds the flipped vectors
      ASSERT_NEAR((b.tangential_spring + a.tangential_spring).norm(), 0.0,
                  1e-12 * a.tangential_spring.norm() + 1e-24);
      ASSERT_NEAR((b.rolling_spring + a.rolling_spring).norm(), 0.0,
                  1e-12 * a.rolling_spring.norm() + 1e-24);
    }
    EXPECT_GT(a.tangential_spring.norm(), 0.0);
  }
}

TEST(Objectivity, RotatingTheLoadedContactRotatesTheForceThroughManySteps) {
  const Eigen::Matrix3d q =
      Eigen::AngleAxisd(1.1, Vec3(0.3, -0.5, 0.8).normalized()).toRotationMatrix();
  for (RollingModel rm :
       {RollingModel::constant_torque, RollingModel::epsd, RollingModel::relative_cdt}) {
    const PairLaw law = full_law(rm);
    ContactHistory a, b;
    bool slid = false;
    for (int k = 0; k < 40; ++k) {
      const ContactGeometry g = pair_geometry(k);
      ContactGeometry s = g;
      s.normal = q * g.normal;
      s.velocity = q * g.velocity;
      s.omega_i = q * g.omega_i;
      s.omega_j = q * g.omega_j;
      const ContactResult ra = evaluate_contact(law, g, a);
      const ContactResult rb = evaluate_contact(law, s, b);
      slid = slid || ra.sliding;
      const double f = ra.force.norm();
      ASSERT_NEAR(rb.force.norm(), f, 1e-12 * f) << k;
      ASSERT_NEAR((rb.force - q * ra.force).norm(), 0.0, 1e-12 * f) << k;
      ASSERT_NEAR((rb.torque_i - q * ra.torque_i).norm(), 0.0, 1e-12 * ra.torque_i.norm() + 1e-20);
      ASSERT_NEAR((rb.torque_j - q * ra.torque_j).norm(), 0.0, 1e-12 * ra.torque_j.norm() + 1e-20);
      ASSERT_NEAR((b.tangential_spring - q * a.tangential_spring).norm(), 0.0,
                  1e-12 * a.tangential_spring.norm() + 1e-24);
    }
    EXPECT_GT(a.tangential_spring.norm(), 0.0);
    EXPECT_TRUE(slid) << "the path includes Coulomb slips";
  }
}

}  // namespace
}  // namespace seedsim::law
