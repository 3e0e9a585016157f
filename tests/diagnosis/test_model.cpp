// The reduced single-contact model against closed forms, and each mechanism's term doing what
// its description says (and nothing when it is off).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "diagnosis/mechanisms.h"
#include "diagnosis/reduced_model.h"

using namespace seedsim::diag;

namespace {
std::vector<double> frames(double duration, double rate) {
  std::vector<double> t;
  for (int i = 0; i <= static_cast<int>(duration * rate); ++i) t.push_back(i / rate);
  return t;
}
double first_rebound_ratio(const ModelParams& p, double h) {
  const SeedSpec s = seed_from_mass(3.1e-4);
  const DropTrajectory d = simulate_drop(p, s, h, 0.0, frames(0.6, 500));
  return d.apex.empty() ? 0.0 : d.apex[0] / h;
}
}  // namespace

TEST(DiagnosisModel, HertzBounceGivesTheRestitution) {
  // lambda_p = 0 and no adhesion: EEPA is Hertz-Mindlin, and Tsuji's damping gives e_out = e
  ModelParams p;
  p.restitution = 0.7;
  EXPECT_NEAR(std::sqrt(first_rebound_ratio(p, 0.1)), 0.7, 0.01);
  p.restitution = 0.4;
  EXPECT_NEAR(std::sqrt(first_rebound_ratio(p, 0.1)), 0.4, 0.01);
}

TEST(DiagnosisModel, FreeFallIsExactWithoutDragAndSlowerWithIt) {
  ModelParams p;
  const SeedSpec s = seed_from_mass(3.1e-4);
  const double h = 0.1;
  const DropTrajectory d = simulate_drop(p, s, h, 0.0, frames(0.3, 500));
  ASSERT_FALSE(d.impact_time.empty());
  EXPECT_NEAR(d.impact_time[0], std::sqrt(2.0 * h / s.gravity), 1e-5);
  p.drag_area = 2e-4;
  const DropTrajectory dd = simulate_drop(p, s, h, 0.0, frames(0.3, 500));
  EXPECT_GT(dd.impact_time[0], d.impact_time[0] + 1e-4);
  EXPECT_LT(dd.impact_speed[0], d.impact_speed[0]);
}

TEST(DiagnosisModel, RateDependentDampingLowersFastBouncesMore) {
  ModelParams p;
  p.restitution = 0.8;
  const double e_lo = first_rebound_ratio(p, 0.02), e_hi = first_rebound_ratio(p, 0.2);
  EXPECT_NEAR(e_lo, e_hi, 0.01);  // constant restitution: the same ratio at both heights
  p.viscous_time = 5e-5;
  const double v_lo = first_rebound_ratio(p, 0.02), v_hi = first_rebound_ratio(p, 0.2);
  EXPECT_LT(v_lo, e_lo);
  EXPECT_LT(v_hi, v_lo - 0.02);  // Kuwabara-Kono: the restitution falls with impact speed
}

TEST(DiagnosisModel, CompressionElasticRetracesAndPlasticLeavesIndentation) {
  ModelParams p;
  const SeedSpec s = seed_from_mass(3.1e-4);
  std::vector<double> t, d;
  for (int i = 0; i <= 400; ++i) {
    t.push_back(i * 0.005);
    d.push_back(i <= 200 ? i * 5e-6 : (400 - i) * 5e-6);  // 1 mm down and back
  }
  std::vector<double> f = simulate_compression(p, s, t, d);
  EXPECT_NEAR(f[100], f[300], 1e-3 * f[100]);  // elastic: unloading = loading
  const double k1 = 4.0 / 3.0 * p.effective_modulus * std::sqrt(s.radius);
  EXPECT_NEAR(f[200], k1 * std::pow(1e-3, 1.5), 0.01 * f[200]);  // Hertz at 1 mm
  p.plasticity_ratio = 0.5;
  f = simulate_compression(p, s, t, d);
  const double dp = std::pow(0.5, 1.0 / 1.5) * 1e-3;  // delta_p = lambda_p^(1/n) delta_max
  const int i_dp = 400 - static_cast<int>(std::round(dp / 5e-6));
  EXPECT_NEAR(f[i_dp], 0.0, 0.02 * f[200]);
  EXPECT_GT(f[i_dp - 4], 0.0);
  EXPECT_NEAR(f[i_dp + 4], 0.0, 1e-9);  // below delta_p: no adhesion, no force
  p.surface_energy = 1.0;
  f = simulate_compression(p, s, t, d);
  EXPECT_LT(f[i_dp + 20], -1e-3);  // adhesion pulls during withdrawal
}

TEST(DiagnosisModel, SlideFollowsCoulombAndAdhesionRaisesTheAngle) {
  ModelParams p;
  p.static_friction = 0.3;
  const SeedSpec s = seed_from_mass(3.1e-4);
  EXPECT_NEAR(simulate_slide(p, s), std::atan(0.3) * 180.0 / std::numbers::pi, 1e-6);
  p.plasticity_ratio = 0.6;
  EXPECT_NEAR(simulate_slide(p, s), std::atan(0.3) * 180.0 / std::numbers::pi, 1e-6);
  p.surface_energy = 1.0;
  const double light = simulate_slide(p, s);
  EXPECT_GT(light, std::atan(0.3) * 180.0 / std::numbers::pi + 1.0);
  // a heavier seed: adhesion matters less against its weight
  EXPECT_LT(simulate_slide(p, seed_from_mass(3e-3)), light - 0.5);
}

TEST(DiagnosisModel, RollingResistanceShortensTheRollOut) {
  ModelParams p;
  const SeedSpec s = seed_from_mass(3.1e-4);
  const std::vector<double> t = frames(0.8, 500);
  const DropTrajectory free_roll = simulate_drop(p, s, 0.05, 0.02, t);
  p.rolling_friction = 0.05;
  const DropTrajectory resisted = simulate_drop(p, s, 0.05, 0.02, t);
  EXPECT_LT(resisted.x.back(), free_roll.x.back() - 1e-3);
}

TEST(DiagnosisModel, CatalogueIsComplete) {
  for (const char* name : {"normal_adhesion", "plasticity", "rolling_resistance",
                           "tangential_stiffness", "rate_dependent_damping", "air_drag"}) {
    const Mechanism& m = mechanism(name);
    EXPECT_FALSE(m.description.empty());
    EXPECT_LE(m.parameter.lower, m.null_value);
    EXPECT_GT(m.parameter.upper, m.null_value + m.probe_step);
  }
  EXPECT_THROW(mechanism("cohesion"), std::invalid_argument);
  EXPECT_FALSE(mechanism("tangential_stiffness").on_boundary);
}
