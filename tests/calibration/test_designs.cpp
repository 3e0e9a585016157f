// Structural properties of the generated designs.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "calibration/design.h"
#include "calibration/model.h"

using namespace seedsim::calibration;

namespace {
std::vector<Factor> factors(std::size_t k) {
  std::vector<Factor> f;
  for (std::size_t j = 0; j < k; ++j)
    f.push_back(Factor{"x" + std::to_string(j + 1), "-", 0.0, 1.0});
  return f;
}
}  // namespace

class CalibrationPlackettBurman : public ::testing::TestWithParam<std::size_t> {};

TEST_P(CalibrationPlackettBurman, ColumnsBalancedAndOrthogonal) {
  const std::size_t n = GetParam();
  const Design d = plackett_burman(n, factors(3));
  ASSERT_EQ(d.run_count(), n);
  ASSERT_EQ(d.factor_count(), n - 1);
  EXPECT_EQ(d.real_factors().size(), 3u);
  const Eigen::MatrixXd& x = d.coded();
  EXPECT_TRUE((x.array().abs() == 1.0).all());
  for (Eigen::Index j = 0; j < x.cols(); ++j) EXPECT_EQ(x.col(j).sum(), 0.0) << "column " << j;
  const Eigen::MatrixXd xtx = x.transpose() * x;
  EXPECT_TRUE(xtx.isApprox(static_cast<double>(n) * Eigen::MatrixXd::Identity(x.cols(), x.cols())))
      << xtx;
}

INSTANTIATE_TEST_SUITE_P(Runs, CalibrationPlackettBurman, ::testing::Values(12u, 20u, 24u));

TEST(CalibrationPlackettBurmanDesign, TwelveRunsMatchPaperTable4) {
  // Table 4's X1..X11 columns, rows 1..12 (row 13 is the centre point).
  const int t4[12][11] = {
      {1, 1, -1, 1, 1, 1, -1, -1, -1, 1, -1}, {-1, 1, 1, -1, 1, 1, 1, -1, -1, -1, 1},
      {1, -1, 1, 1, -1, 1, 1, 1, -1, -1, -1}, {-1, 1, -1, 1, 1, -1, 1, 1, 1, -1, -1},
      {-1, -1, 1, -1, 1, 1, -1, 1, 1, 1, -1}, {-1, -1, -1, 1, -1, 1, 1, -1, 1, 1, 1},
      {1, -1, -1, -1, 1, -1, 1, 1, -1, 1, 1}, {1, 1, -1, -1, -1, 1, -1, 1, 1, -1, 1},
      {1, 1, 1, -1, -1, -1, 1, -1, 1, 1, -1}, {-1, 1, 1, 1, -1, -1, -1, 1, -1, 1, 1},
      {1, -1, 1, 1, 1, -1, -1, -1, 1, -1, 1}, {-1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1}};
  const Design d = plackett_burman(12, factors(7), 1);
  ASSERT_EQ(d.run_count(), 13u);
  for (int i = 0; i < 12; ++i) {
    for (int j = 0; j < 11; ++j)
      EXPECT_EQ(d.coded()(i, j), t4[i][j]) << "row " << i + 1 << " col " << j + 1;
  }
  EXPECT_TRUE(d.coded().row(12).isZero());
  EXPECT_EQ(d.point_types()[12], PointType::centre);
  EXPECT_TRUE(d.factors()[7].dummy);
  EXPECT_FALSE(d.factors()[6].dummy);
}

TEST(CalibrationPlackettBurmanDesign, RejectsOtherSizes) {
  EXPECT_THROW(plackett_burman(16, factors(3)), std::invalid_argument);
  EXPECT_THROW(plackett_burman(12, factors(12)), std::invalid_argument);
}

TEST(CalibrationFactorial, FullAndFractional) {
  const Design full = full_factorial(factors(3), 2);
  EXPECT_EQ(full.run_count(), 10u);
  const Eigen::MatrixXd cube = full.coded().topRows(8);
  EXPECT_TRUE((cube.transpose() * cube).isApprox(8.0 * Eigen::MatrixXd::Identity(3, 3)));
  std::set<std::vector<double>> distinct;
  for (Eigen::Index i = 0; i < 8; ++i) distinct.insert({cube(i, 0), cube(i, 1), cube(i, 2)});
  EXPECT_EQ(distinct.size(), 8u);

  const Design half = fractional_factorial(factors(4), {"ABC"});
  ASSERT_EQ(half.run_count(), 8u);
  for (Eigen::Index i = 0; i < 8; ++i) {
    EXPECT_EQ(half.coded()(i, 3), half.coded()(i, 0) * half.coded()(i, 1) * half.coded()(i, 2));
  }
  const Design quarter = fractional_factorial(factors(5), {"AB", "-AC"});
  ASSERT_EQ(quarter.run_count(), 8u);
  for (Eigen::Index i = 0; i < 8; ++i) {
    EXPECT_EQ(quarter.coded()(i, 4), -quarter.coded()(i, 0) * quarter.coded()(i, 2));
  }
  EXPECT_THROW(fractional_factorial(factors(4), {"AD"}),
               std::invalid_argument);  // D is not a base factor
  EXPECT_THROW(fractional_factorial(factors(5), {"AB", "AB"}), std::invalid_argument);  // aliased
}

TEST(CalibrationCentralComposite, RotatableVarianceDependsOnlyOnRadius) {
  for (std::size_t k : {2u, 3u, 4u}) {
    const Design d = central_composite(factors(k), CompositeType::circumscribed, 4);
    EXPECT_NEAR(d.coded().cwiseAbs().maxCoeff(),
                std::pow(std::pow(2.0, static_cast<double>(k)), 0.25), 1e-12);
    const ModelSpec spec = ModelSpec::make(
        k,
        [&] {
          std::vector<std::size_t> v(k);
          for (std::size_t j = 0; j < k; ++j) v[j] = j;
          return v;
        }(),
        ModelSpec::Order::quadratic);
    for (double r : {0.5, 1.0, 1.5}) {
      std::vector<double> v;
      for (int dir = 0; dir < 6; ++dir) {
        Eigen::VectorXd u(static_cast<Eigen::Index>(k));
        for (Eigen::Index j = 0; j < u.size(); ++j)
          u(j) = std::sin(1.7 * (dir + 1) * (j + 1) + 0.3 * dir);
        v.push_back(prediction_variance(d, spec, r * u.normalized()));
      }
      for (double x : v) EXPECT_NEAR(x, v.front(), 1e-10 * v.front()) << "k " << k << " r " << r;
    }
  }
  // Contrast: the face-centred design is not rotatable.
  const Design f = central_composite(factors(3), CompositeType::face_centred, 4);
  const ModelSpec spec = ModelSpec::make(3, {0, 1, 2}, ModelSpec::Order::quadratic);
  const double on_axis = prediction_variance(f, spec, Eigen::Vector3d(1, 0, 0));
  const double diagonal = prediction_variance(f, spec, Eigen::Vector3d(1, 1, 1).normalized());
  EXPECT_GT(std::abs(on_axis - diagonal), 1e-3);
}

TEST(CalibrationCentralComposite, InscribedLevelsMatchPaperTable6) {
  // Table 6 rows gamma, 1, 0, -1, -gamma, printed to 4 decimals (0.13 is 0.125 rounded to 2).
  const std::vector<Factor> f = {{"static_friction", "-", 0.05, 0.2},
                                 {"surface_energy", "J/m^2", 1, 5},
                                 {"plasticity_ratio", "-", 0.4, 0.7}};
  const Design d = central_composite(f, CompositeType::inscribed, 6);
  EXPECT_EQ(d.run_count(), 20u);
  const double table6[3][5] = {{0.1696, 0.2, 0.13, 0.05, 0.0804},
                               {4.1892, 5, 3, 1, 1.8108},
                               {0.6392, 0.7, 0.55, 0.4, 0.4608}};
  const int decimals[3][5] = {{4, 1, 2, 2, 4}, {4, 0, 0, 0, 4}, {4, 1, 2, 1, 4}};
  const Eigen::MatrixXd a = d.actual();
  for (int j = 0; j < 3; ++j) {
    std::set<double> levels;
    for (Eigen::Index i = 0; i < a.rows(); ++i) levels.insert(std::round(a(i, j) * 1e9) / 1e9);
    ASSERT_EQ(levels.size(), 5u) << f[static_cast<std::size_t>(j)].name;
    // Sorted descending to follow the table: gamma(cube +1), +alpha(limit)... reorder.
    std::vector<double> v(levels.begin(), levels.end());    // ascending: -alpha, -1, 0, +1, +alpha
    const double ours[5] = {v[3], v[4], v[2], v[0], v[1]};  // Table 6 order
    for (int l = 0; l < 5; ++l) {
      EXPECT_NEAR(ours[l], table6[j][l], 0.5 * std::pow(10.0, -decimals[j][l]) + 1e-12)
          << f[static_cast<std::size_t>(j)].name << " level " << l;
    }
  }
}

TEST(CalibrationBoxBehnken, RunsAndBalance) {
  const std::size_t expected[] = {12, 24, 40};
  for (std::size_t k = 3; k <= 5; ++k) {
    const Design d = box_behnken(factors(k), 3);
    EXPECT_EQ(d.run_count(), expected[k - 3] + 3);
    for (Eigen::Index i = 0; i < static_cast<Eigen::Index>(expected[k - 3]); ++i) {
      EXPECT_EQ((d.coded().row(i).array() != 0.0).count(), 2);
    }
    for (Eigen::Index j = 0; j < d.coded().cols(); ++j) EXPECT_EQ(d.coded().col(j).sum(), 0.0);
    // A full quadratic model is estimable.
    std::vector<std::size_t> all(k);
    for (std::size_t j = 0; j < k; ++j) all[j] = j;
    EXPECT_NO_THROW(prediction_variance(d, ModelSpec::make(k, all, ModelSpec::Order::quadratic),
                                        Eigen::VectorXd::Zero(static_cast<Eigen::Index>(k))));
  }
  EXPECT_THROW(box_behnken(factors(2), 1), std::invalid_argument);
  EXPECT_THROW(box_behnken(factors(6), 1), std::invalid_argument);
}

TEST(CalibrationRunOrder, SeededRandomisationIsAPermutationAndReproducible) {
  Design a = central_composite(factors(3), CompositeType::face_centred, 6);
  const Design original = a;
  Design b = a;
  a.randomise(42);
  b.randomise(42);
  EXPECT_EQ(a.std_order(), b.std_order());
  EXPECT_TRUE(a.coded() == b.coded());
  EXPECT_EQ(a.seed(), std::optional<std::uint64_t>(42));
  std::vector<std::size_t> sorted = a.std_order();
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t i = 0; i < sorted.size(); ++i) EXPECT_EQ(sorted[i], i + 1);
  EXPECT_NE(a.std_order(), original.std_order());
  for (std::size_t i = 0; i < a.run_count(); ++i) {
    EXPECT_TRUE(a.coded().row(static_cast<Eigen::Index>(i)) ==
                original.coded().row(static_cast<Eigen::Index>(a.std_order()[i] - 1)));
  }
  Design c = a;
  c.randomise(43);
  EXPECT_NE(c.std_order(), a.std_order());
  a.sort_standard_order();
  EXPECT_TRUE(a.coded() == original.coded());
}

TEST(CalibrationEvaluate, CallbackSeesActualValuesInRunOrder) {
  Design d = central_composite({{"mu", "-", 0.1, 0.3}, {"gamma", "J/m^2", 1, 5}},
                               CompositeType::inscribed, 2);
  d.randomise(5);
  std::vector<std::size_t> seen;
  evaluate(d, "y", "deg", [&](const RunPoint& p) {
    seen.push_back(p.run);
    EXPECT_GE(p.value("mu"), 0.1 - 1e-12);
    EXPECT_LE(p.value("mu"), 0.3 + 1e-12);
    EXPECT_THROW((void)p.value("nope"), std::out_of_range);
    return 100.0 * p.value("mu") + p.value("gamma");
  });
  for (std::size_t i = 0; i < seen.size(); ++i) EXPECT_EQ(seen[i], i);
  const Eigen::MatrixXd a = d.actual();
  for (Eigen::Index i = 0; i < a.rows(); ++i) {
    EXPECT_NEAR(d.response("y")->values(i), 100.0 * a(i, 0) + a(i, 1), 1e-12);
  }
}

TEST(CalibrationActualUnits, PolynomialAgreesWithCodedPrediction) {
  Design d = central_composite({{"a", "-", 0.05, 0.2}, {"b", "J/m^2", 1, 5}, {"c", "-", 0.4, 0.7}},
                               CompositeType::inscribed, 3);
  evaluate(d, "y", "deg", [](const RunPoint& p) {
    return 30 + 40 * p.actual(0) - 2 * p.actual(1) * p.actual(2) + 3 * p.actual(1) * p.actual(1) +
           std::sin(7.0 * p.coded(2));  // not exactly quadratic: a real residual
  });
  const LinearModelFit fit(d, "y", ModelSpec::make(3, {0, 1, 2}, ModelSpec::Order::quadratic));
  const auto actual = fit.coefficients_actual();
  for (double s : {-1.3, -0.2, 0.4, 1.1}) {
    const Eigen::Vector3d c(s, 0.5 * s + 0.1, -0.7 * s);
    double y = 0.0;
    for (const ActualCoefficient& t : actual) {
      double m = t.value;
      for (std::size_t j = 0; j < 3; ++j)
        m *= std::pow(fit.to_actual(j, c(static_cast<Eigen::Index>(j))), t.powers[j]);
      y += m;
    }
    EXPECT_NEAR(y, fit.predict_coded(c), 1e-9);
  }
}

TEST(CalibrationLinearModel, ExactFitAndRankDeficiency) {
  Design d = full_factorial(factors(2), 3);
  evaluate(d, "y", "-",
           [](const RunPoint& p) { return 1.0 + 2.0 * p.coded(0) - 3.0 * p.coded(1); });
  const LinearModelFit fit(d, "y", ModelSpec::make(2, {0, 1}, ModelSpec::Order::interaction));
  EXPECT_NEAR(fit.beta()(1), 2.0, 1e-12);
  EXPECT_NEAR(fit.beta()(2), -3.0, 1e-12);
  EXPECT_NEAR(fit.r_squared(), 1.0, 1e-12);
  EXPECT_EQ(fit.anova_row("x1")->p, 0.0);
  // A 2^2 factorial plus centre cannot separate two pure quadratic terms.
  EXPECT_THROW(LinearModelFit(d, "y", ModelSpec::make(2, {0, 1}, ModelSpec::Order::quadratic)),
               std::invalid_argument);
}
