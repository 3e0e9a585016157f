// Hertz normal law and the mixing rules against closed forms and hand values.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "law_fixtures.h"
#include "laws/contact_law.h"
#include "laws/normal.h"
#include "laws/parameters.h"

namespace seedsim::law {
namespace {

constexpr double kEStar = 2.5e10;  // glass-glass, Chung & Ooi Test 1
constexpr double kRStar = 5e-3;

double hertz_closed_form(double d) {
  return 4.0 / 3.0 * kEStar * std::sqrt(kRStar) * std::pow(d, 1.5);
}

TEST(Hertz, ForceIsFourThirdsEStarSqrtRDeltaToThreeHalves) {
  for (double d : {1e-9, 1e-7, 1e-5, 2.7411e-4, 1e-3}) {
    const NormalResult r = hertz_normal(kEStar, kRStar, d);
    EXPECT_NEAR(r.f_spring, hertz_closed_form(d), 1e-13 * hertz_closed_form(d)) << d;
    EXPECT_EQ(r.branch, Branch::hertz);
    EXPECT_DOUBLE_EQ(r.limit_force, r.f_spring);
  }
  // The Chung & Ooi Test 1 peak (validation.md 1.2): 274.11 um -> 10 697 N (5 digits given).
  EXPECT_NEAR(hertz_normal(kEStar, kRStar, 274.11e-6).f_spring, 10697.0, 0.5);
}

TEST(Hertz, NoForceAtOrBeyondSeparation) {
  for (double d : {0.0, -1e-9, -1e-3}) {
    const NormalResult r = hertz_normal(kEStar, kRStar, d);
    EXPECT_EQ(r.f_spring, 0.0);
    EXPECT_EQ(r.k_tangent, 0.0);
    EXPECT_EQ(r.stored, 0.0);
    EXPECT_EQ(r.branch, Branch::none);
  }
}

TEST(Hertz, TangentStiffnessIsTheDerivativeOfTheForce) {
  for (double d : {1e-7, 3e-6, 1e-4, 5e-4}) {
    const double h = 1e-4 * d;
    const double fd = (hertz_normal(kEStar, kRStar, d + h).f_spring -
                       hertz_normal(kEStar, kRStar, d - h).f_spring) /
                      (2.0 * h);
    const double s_n = hertz_normal(kEStar, kRStar, d).k_tangent;
    EXPECT_NEAR(s_n, fd, 1e-7 * s_n) << d;
    EXPECT_NEAR(s_n, 2.0 * kEStar * std::sqrt(kRStar * d), 1e-13 * s_n);
  }
}

TEST(Hertz, StoredEnergyIsTheIntegralOfTheForce) {
  // Simpson on the substitution x = t^2 (smooth integrand 2 t F(t^2)), 400 intervals.
  for (double d : {1e-6, 2.7411e-4}) {
    const int m = 400;
    const double b = std::sqrt(d), h = b / m;
    double s = 0.0;
    for (int k = 0; k <= m; ++k) {
      const double t = k * h;
      const double w = (k == 0 || k == m) ? 1.0 : (k % 2 == 1 ? 4.0 : 2.0);
      s += w * 2.0 * t * hertz_normal(kEStar, kRStar, t * t).f_spring;
    }
    s *= h / 3.0;
    const double stored = hertz_normal(kEStar, kRStar, d).stored;
    EXPECT_NEAR(stored, s, 1e-9 * s) << d;
  }
}

// ---- mixing rules -------------------------------------------------------------------------------

Material make(double g, double nu) {
  Material m;
  m.density = 1000.0;
  m.shear_modulus = g;
  m.poisson_ratio = nu;
  return m;
}

TEST(Mixing, YoungsModulusFromShearModulusAndPoisson) {
  EXPECT_DOUBLE_EQ(make(1e6, 0.25).youngs_modulus(), 2.5e6);
  EXPECT_DOUBLE_EQ(test::glass().youngs_modulus(), 4.8e10);
}

TEST(Mixing, EffectiveModuliAgainstHandValues) {
  const Material a = make(1e6, 0.25);  // E = 2.5 MPa
  const Material b = make(3e6, 0.40);  // E = 8.4 MPa
  // 1/E* = 0.9375/2.5e6 + 0.84/8.4e6 = 0.475e-6;  1/G* = 1.75/1e6 + 1.6/3e6
  EXPECT_NEAR(effective_youngs_modulus(a, b), 2105263.1578947366, 1e-6);
  EXPECT_NEAR(effective_shear_modulus(a, b), 437956.20437956206, 1e-6);
  EXPECT_NEAR(effective_youngs_modulus(b, a), 2105263.1578947366, 1e-6);  // symmetric
  // Same material, two spheres: E* = E / (2 (1 - nu^2)) (validation.md 2.1).
  EXPECT_NEAR(effective_youngs_modulus(test::glass(), test::glass()), 2.5e10, 1e-3);
}

TEST(Mixing, RigidWallContributesNothing) {
  const Material a = make(1e6, 0.25);
  const Material w = test::rigid_wall();
  EXPECT_NEAR(effective_youngs_modulus(a, w), 2.5e6 / 0.9375, 1e-6);
  EXPECT_NEAR(effective_youngs_modulus(w, a), 2.5e6 / 0.9375, 1e-6);
  EXPECT_NEAR(effective_shear_modulus(a, w), 1e6 / 1.75, 1e-6);
  EXPECT_NEAR(effective_shear_modulus(w, a), 1e6 / 1.75, 1e-6);
}

TEST(Mixing, EffectiveRadiusAndMass) {
  EXPECT_NEAR(effective_radius(2e-3, 3e-3), 1.2e-3, 1e-18);
  EXPECT_NEAR(effective_radius(5e-3, 5e-3), 2.5e-3, 1e-18);
  EXPECT_EQ(effective_radius(2e-3, 0.0), 2e-3);  // wall
  EXPECT_EQ(effective_radius(2e-3, std::numeric_limits<double>::infinity()), 2e-3);
  EXPECT_NEAR(effective_mass(2.0, 3.0), 1.2, 1e-15);
  EXPECT_EQ(effective_mass(2.0, std::numeric_limits<double>::infinity()), 2.0);
  EXPECT_EQ(effective_mass(0.0, 2.0), 2.0);  // 0 = infinite (a wall)
}

TEST(Mixing, TsujiBeta) {
  EXPECT_NEAR(damping_beta(0.5), -0.2154537619662468, 1e-15);
  EXPECT_EQ(damping_beta(1.0), 0.0);
  EXPECT_LT(damping_beta(0.1), damping_beta(0.9));
}

TEST(Mixing, PairLawCarriesTheMixedConstants) {
  Interaction p;
  p.restitution = 0.5;
  const PairLaw law = make_pair_law(p, test::glass(), test::glass());
  EXPECT_NEAR(law.e_star, 2.5e10, 1e-3);
  // 1/G* = 2 (2 - 0.2) / 2e10
  EXPECT_NEAR(law.g_star, 2e10 / 3.6, 1e-3);
  EXPECT_NEAR(law.beta, -0.2154537619662468, 1e-15);
}

TEST(Mixing, HertzMindlinDampingCoefficient) {
  // c_n = -2 sqrt(5/6) beta sqrt(S_n m*) (EDEM Hertz-Mindlin).
  const double beta = damping_beta(0.5), m = 2e-3, s = 1e6;
  EXPECT_NEAR(damping_coefficient(beta, m, s, 1.5),
              2.0 * std::sqrt(5.0 / 6.0) * 0.2154537619662468 * std::sqrt(2e3), 1e-12);
  // Linear spring-dashpot (n = 1): c = -2 beta sqrt(k m) exactly.
  EXPECT_NEAR(damping_coefficient(beta, m, s, 1.0), 2.0 * 0.2154537619662468 * std::sqrt(2e3),
              1e-12);
  EXPECT_EQ(damping_coefficient(0.0, m, s, 1.5), 0.0);
  EXPECT_EQ(damping_coefficient(beta, m, 0.0, 1.5), 0.0);
}

}  // namespace
}  // namespace seedsim::law
