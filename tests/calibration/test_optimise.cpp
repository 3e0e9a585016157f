// The optimisation loop first on "identity" models whose answer is known in closed form, then
// on the paper's surface.
#include <gtest/gtest.h>

#include "calibration/design.h"
#include "calibration/model.h"
#include "calibration/optimise.h"

using namespace seedsim::calibration;

namespace {

// The whole loop a sweep runner will run: design -> callback per run -> fit.
LinearModelFit run_loop(Design& d, const ResponseFunction& fn, const std::string& name = "y") {
  evaluate(d, name, "deg", fn);
  std::vector<std::size_t> all;
  for (std::size_t j = 0; j < d.factor_count(); ++j) all.push_back(j);
  return LinearModelFit(d, name,
                        ModelSpec::make(d.factor_count(), all, ModelSpec::Order::quadratic));
}

}  // namespace

TEST(CalibrationIdentityModel, PlaneFamilyAndClosestToCentre) {
  // y = 10 + 6a + 3b on a in [0, 1], b in [0, 2]; in coded units y = 16 + 3a' + 3b'.
  Design d =
      central_composite({{"a", "-", 0, 1}, {"b", "m", 0, 2}}, CompositeType::face_centred, 3);
  d.randomise(3);
  const LinearModelFit fit =
      run_loop(d, [](const RunPoint& p) { return 10 + 6 * p.value("a") + 3 * p.value("b"); });
  EXPECT_NEAR(fit.r_squared(), 1.0, 1e-12);
  const Region region = design_region(fit);
  const TargetFamily fam = target_family(fit, 17.5, region);
  ASSERT_GT(fam.points.size(), 20u);
  for (const FamilyPoint& p : fam.points) {
    EXPECT_NEAR(6 * p.actual(0) + 3 * p.actual(1), 7.5, 1e-9);  // the line a' + b' = 0.5
    EXPECT_GE(p.coded(0), -1 - 1e-12);
    EXPECT_LE(p.coded(1), 1 + 1e-12);
  }
  // The span of the family: a' from -0.5 to 1 (b' from 1 to -0.5).
  const auto span = fam.actual_span();
  EXPECT_NEAR(span[0].first, 0.25, 1e-6);
  EXPECT_NEAR(span[0].second, 1.0, 1e-6);
  // Closest to the centre: the foot of the perpendicular, (0.25, 0.25) coded.
  const Selection s = select_on_family(fit, fam, region, centre_distance_score(fit));
  EXPECT_TRUE(s.polished);
  EXPECT_NEAR(s.point.actual(0), 0.625, 1e-5);
  EXPECT_NEAR(s.point.actual(1), 1.25, 1e-5);
  EXPECT_NEAR(s.point.predicted, 17.5, 1e-7);
}

TEST(CalibrationIdentityModel, SecondResponsePicksTheMemberItHits) {
  Design d =
      central_composite({{"a", "-", 0, 1}, {"b", "m", 0, 2}}, CompositeType::circumscribed, 3);
  const LinearModelFit fit =
      run_loop(d, [](const RunPoint& p) { return 10 + 6 * p.value("a") + 3 * p.value("b"); });
  // A second experiment (think: the slide angle) that reads a directly.
  const LinearModelFit slide = run_loop(
      d, [](const RunPoint& p) { return p.value("a"); }, "slide");
  const Region region = design_region(fit);
  const TargetFamily fam = target_family(fit, 17.5, region);
  const Selection s = select_on_family(fit, fam, region, second_response_score(slide, 0.8));
  EXPECT_NEAR(s.point.actual(0), 0.8, 1e-5);
  EXPECT_NEAR(s.point.actual(1), 0.9, 1e-5);  // 6(0.8) + 3b = 7.5
  const Selection dz = select_on_family(fit, fam, region, desirability_score(slide, 0.5, 0.8, 1.0));
  EXPECT_NEAR(dz.point.actual(0), 0.8, 1e-3);
}

TEST(CalibrationIdentityModel, SphereFamilyInThreeFactors) {
  // y = |x|^2 in coded units: the level y = 1 is the unit sphere, a surface of solutions.
  Design d = central_composite({{"p", "-", -1, 1}, {"q", "-", -1, 1}, {"r", "-", -1, 1}},
                               CompositeType::circumscribed, 2);
  const LinearModelFit fit = run_loop(d, [](const RunPoint& p) { return p.coded.squaredNorm(); });
  const TargetFamily fam = target_family(fit, 1.0, design_region(fit), 21);
  ASSERT_GT(fam.points.size(), 200u);
  for (const FamilyPoint& p : fam.points) EXPECT_NEAR(p.coded.norm(), 1.0, 1e-9);
  const Selection s = select_on_family(fit, fam, design_region(fit), centre_distance_score(fit));
  EXPECT_NEAR(s.score, 1.0, 1e-9);
  EXPECT_THROW(select_on_family(fit, target_family(fit, 99.0, design_region(fit)),
                                design_region(fit), centre_distance_score(fit)),
               std::invalid_argument);
}

TEST(CalibrationPaperSurface, FamilyForTheMeasuredAngles) {
  // Equation 12 as the surface (coded units), design region = the paper's inscribed ranges.
  Design d = central_composite({{"static_friction", "-", 0.05, 0.2},
                                {"surface_energy", "J/m^2", 1, 5},
                                {"plasticity_ratio", "-", 0.4, 0.7}},
                               CompositeType::inscribed, 6);
  const LinearModelFit fit = run_loop(d, [](const RunPoint& p) {
    const double a = p.coded(0), b = p.coded(1), c = p.coded(2);
    return 38.64 + 2.12 * a + 2.76 * b + 0.73 * c + 0.64 * a * b - 0.43 * a * c + 0.68 * b * c -
           1.12 * a * a - 0.93 * b * b - 0.49 * c * c;
  });
  // Table 2 averages (15, 20, 25 % moisture): 33.6973, 36.0503, 34.0365 deg.
  for (double target : {33.6973, 36.0503, 34.0365}) {
    const TargetFamily fam = target_family(fit, target, design_region(fit));
    ASSERT_FALSE(fam.points.empty()) << target;
    for (const FamilyPoint& p : fam.points) EXPECT_NEAR(p.predicted, target, 1e-8);
    const Selection s = select_on_family(fit, fam, design_region(fit), centre_distance_score(fit));
    EXPECT_NEAR(s.point.predicted, target, 1e-7);
    for (const FamilyPoint& p : fam.points) EXPECT_GE(p.coded.squaredNorm(), s.score - 1e-6);
  }
}
