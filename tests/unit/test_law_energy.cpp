// Energy books of the normal laws: the EEPA hysteresis tally of a closed cycle equals the
// analytic loop area; Hertz dissipates nothing; no step creates energy.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "law_fixtures.h"
#include "laws/contact_law.h"

namespace seedsim::law {
namespace {

constexpr double kR = 1e-3;

struct Tally {
  double hysteresis = 0.0;
  double min_step = 0.0;  // most negative single-step hysteresis
  double peak_stored = 0.0;
};

/// Drive evaluate_contact quasi-statically (no velocity, so no damping) along `path`, then end
/// the contact; returns the hysteresis tally including finish_contact.
Tally cycle(const PairLaw& law, const std::vector<double>& path, double r_star = kR) {
  ContactHistory h;
  Tally t;
  for (double d : path) {
    const ContactResult r = evaluate_contact(law, test::quasi_static(d, r_star), h);
    t.hysteresis += r.energy.hysteresis;
    t.min_step = std::min(t.min_step, r.energy.hysteresis);
    t.peak_stored = std::max(t.peak_stored, r.stored_normal);
    EXPECT_EQ(r.energy.normal_damping, 0.0);
  }
  const EnergyStep fin = finish_contact(law, h);
  t.hysteresis += fin.hysteresis;
  t.min_step = std::min(t.min_step, fin.hysteresis);
  return t;
}

PairLaw eepa_law(double lambda_p, double gamma, double f0, double chi) {
  Interaction p;
  p.normal = NormalModel::eepa;
  p.plasticity_ratio = lambda_p;
  p.surface_energy = gamma;
  p.pull_off_force = f0;
  p.tensile_exponent = chi;
  return make_pair_law(p, test::soft(), test::rigid_wall());
}

/// Loop area of load 0 -> dmax on k1, unload dmax -> 0 on k2 then the adhesive branch
/// (eepa.md 4.4-4.5): int f_load - int f_unload; f0 cancels.
double loop_area(const EepaConstants& c, double dmax) {
  const double n = c.n, chi = c.chi;
  const double dp = std::pow(c.lambda_p, 1.0 / n) * dmax;
  const double ka = eepa_adhesive_stiffness(c, dp);
  // delta_min: where the k2 line meets -k_adh delta^chi; bisection (exact to round-off).
  double lo = 0.0, hi = dp;
  for (int i = 0; i < 200; ++i) {
    const double m = 0.5 * (lo + hi);
    (c.k2 * (std::pow(m, n) - std::pow(dp, n)) > -ka * std::pow(m, chi) ? hi : lo) = m;
  }
  const double dmin = ka > 0.0 ? 0.5 * (lo + hi) : dp;
  const double load = c.k1 * std::pow(dmax, n + 1) / (n + 1);
  const double unload_k2 = c.k2 * ((std::pow(dmax, n + 1) - std::pow(dmin, n + 1)) / (n + 1) -
                                   std::pow(dp, n) * (dmax - dmin));
  const double unload_adh = -ka * std::pow(dmin, chi + 1) / (chi + 1);
  return load - unload_k2 - unload_adh;
}

TEST(Energy, EepaClosedCycleHysteresisEqualsLoopArea) {
  const double dmax = 50e-6;
  for (double chi : {1.5, 1.2}) {
    for (double gamma : {5.0, 0.0}) {
      const PairLaw law = eepa_law(0.6, gamma, -2e-3, chi);
      const EepaConstants c = eepa_constants(law.p, law.e_star, kR);
      const double area = loop_area(c, dmax);
      const Tally t = cycle(law, test::walk({0.0, dmax, 1e-9}, dmax / 2000));
      EXPECT_NEAR(t.hysteresis, area, 1e-3 * area) << "chi " << chi << " gamma " << gamma;
      std::printf("EEPA loop chi %.1f gamma %.0f: tally %.6e J, area %.6e J, rel err %.1e\n", chi,
                  gamma, t.hysteresis, area, std::abs(t.hysteresis / area - 1));
      EXPECT_GT(t.hysteresis, 0.0);
    }
  }
}

// A step's hysteresis (trapezoid work minus exact change of stored energy) may dip below zero
// only by the trapezoid's own truncation where the path crosses a kink of the force curve,
// O(slope * h^2). A stored energy that forgets recoverable energy fails this by O(force * h).
TEST(Energy, EepaNoStepCreatesMoreThanTruncationEnergy) {
  // load, unload into the tensile part of the k2 line (between delta_min and delta_p), reload
  // along it, unload into the adhesive branch, reload from there past delta_max, separate.
  const double dmax = 50e-6;
  const PairLaw law = eepa_law(0.6, 5.0, -2e-3, 1.5);
  const EepaConstants c = eepa_constants(law.p, law.e_star, kR);
  const double dp = std::pow(0.6, 1.0 / 1.5) * dmax;
  const double f_a = 1.5 * std::numbers::pi * 5.0 * std::sqrt(2.0 * kR * dp);
  const double dmin = std::pow(std::pow(dp, 1.5) - f_a / c.k2, 1.0 / 1.5);
  const std::vector<double> path = {0.0,        dmax, 0.5 * (dmin + dp), 0.9 * dmax, 3e-6,
                                    1.2 * dmax, 1e-9};
  const double slope = 1.5 * c.k2 * std::sqrt(1.2 * dmax);  // steepest branch on the path
  double worst[2];
  int k = 0;
  for (double h : {0.02e-6, 0.01e-6}) {
    const Tally t = cycle(law, test::walk(path, h));
    EXPECT_GT(t.min_step, -slope * h * h) << "a step released more than it stored, h " << h;
    EXPECT_GT(t.hysteresis, 0.0);
    worst[k++] = t.min_step;
  }
  EXPECT_LT(std::abs(worst[1]), 0.35 * std::abs(worst[0])) << "quadratic in the step";
}

TEST(Energy, HertzCycleDissipatesNothing) {
  Interaction p;
  const PairLaw law = make_pair_law(p, test::glass(), test::glass());
  const double dmax = 274.11e-6;
  // Different steps on the way in and out, so the trapezoid errors do not cancel by symmetry.
  std::vector<double> path = test::walk({0.0, dmax}, dmax / 4000);
  for (double d : test::walk({dmax, 1e-9}, dmax / 2900)) path.push_back(d);
  const Tally t = cycle(law, path, 5e-3);
  EXPECT_NEAR(t.peak_stored, 0.4 * 10697.0 * dmax, 1e-3 * t.peak_stored);
  EXPECT_LT(std::abs(t.hysteresis), 1e-6 * t.peak_stored);
  std::printf("Hertz cycle: tally / peak stored = %.1e\n", std::abs(t.hysteresis) / t.peak_stored);
}

}  // namespace
}  // namespace seedsim::law
