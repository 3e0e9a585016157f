// Reproduces the paper's own statistics from its own data (the typed-in tables below).
//
// How the extracted tables were read (/work/shared/paper/maize-seed-soil-eepa-calibration.txt):
//
// Table 4 (Plackett-Burman): 13 rows, columns X1..X11 then the angle of repose. The extraction
// wrote some -1 cells as "$^{-1}$"; they are -1. Row 1 is the standard N = 12 generator
// ++-+++---+-, rows 2..11 its right shifts, row 12 all -1, row 13 a centre point (all 0).
//
// Table 5 (PB ANOVA): model 7 df = the seven real factors X1..X7 only. 13 runs give 12 total
// df, so the residual's 5 df are the four dummy columns X8..X11 pooled into error plus the one
// df of the centre point (curvature); no lack-of-fit split is possible (no replicates). Its
// "Equation of Squares" column is the sum of squares, "Synthesis" the corrected total.
// Table 4 prints the responses to 3 decimals while the paper's ANOVA used unrounded values:
// most Table 5 entries agree at the printed precision, a few F and p values differ by a
// little more (X2's F is 74.3085 from the printed data, printed 74.30). The PB test therefore
// allows, besides half a unit of the last printed digit, the first-order effect of rounding
// every response by up to 0.0005 (computed below from the fit itself, not hand-tuned).
//
// Table 7 (CCD): 8 cube + 6 axial + 6 centre runs. The axial level is printed 1.682, but the
// paper's software used the exact rotatable alpha = 8^(1/4) = 1.681793: with 1.682 the model SS
// comes out 210.6455 (printed 210.64), the residual 30.3992 (printed 30.41) and the lack of fit
// 16.7635 (printed 16.77); with the exact alpha every entry of Table 8 agrees. Table 6 reveals the
// design is *inscribed*: the user's limits (0.05/0.2, 1/5, 0.4/0.7) are the axial points (coded
// +-1.682) and the cube sits at +-1/1.682 of the half range (0.0804/0.1696, ...). Table 6's row
// labels "1"/"-1" and "gamma" refer to the range-normalised scale (limits at +-1, cube at +-gamma =
// +-1/1.682); its centre 0.13 is 0.125 rounded.
//
// Table 8 (CCD ANOVA): Type III SS of the full quadratic model in coded units; "Misfit term"
// is lack of fit, "Error term" pure error from the six centre points (5 df), "Total deviation"
// the corrected total. Equation 12 is the same model's coefficients in coded units.
#include <gtest/gtest.h>

#include <cmath>

#include "calibration/design.h"
#include "calibration/model.h"

using namespace seedsim::calibration;

namespace {

// |value - printed| within half a unit of the last printed digit (plus a hair for binary).
void expect_printed(double value, double printed, int decimals, const std::string& what) {
  const double half_ulp = 0.5 * std::pow(10.0, -decimals) * (1.0 + 1e-9);
  EXPECT_NEAR(value, printed, half_ulp) << what;
}

Design paper_pb() {
  const double t4[13][12] = {{1, 1, -1, 1, 1, 1, -1, -1, -1, 1, -1, 35.078},
                             {-1, 1, 1, -1, 1, 1, 1, -1, -1, -1, 1, 27.013},
                             {1, -1, 1, 1, -1, 1, 1, 1, -1, -1, -1, 25.500},
                             {-1, 1, -1, 1, 1, -1, 1, 1, 1, -1, -1, 36.182},
                             {-1, -1, 1, -1, 1, 1, -1, 1, 1, 1, -1, 24.046},
                             {-1, -1, -1, 1, -1, 1, 1, -1, 1, 1, 1, 26.196},
                             {1, -1, -1, -1, 1, -1, 1, 1, -1, 1, 1, 24.238},
                             {1, 1, -1, -1, -1, 1, -1, 1, 1, -1, 1, 29.434},
                             {1, 1, 1, -1, -1, -1, 1, -1, 1, 1, -1, 28.520},
                             {-1, 1, 1, 1, -1, -1, -1, 1, -1, 1, 1, 31.467},
                             {1, -1, 1, 1, 1, -1, -1, -1, 1, -1, 1, 29.366},
                             {-1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, 23.727},
                             {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 28.937}};
  // Table 3 ranges for X1..X7; X8..X11 are the virtual parameters.
  const double lo[7] = {0.2, 0.05, 0.01, 1, 0.4, 1, 0.5};
  const double hi[7] = {0.7, 0.2, 0.1, 5, 0.7, 4, 0.9};
  std::vector<Factor> f;
  for (int j = 0; j < 11; ++j) {
    const bool dummy = j >= 7;
    f.push_back(
        Factor{"X" + std::to_string(j + 1), "-", dummy ? -1.0 : lo[j], dummy ? 1.0 : hi[j], dummy});
  }
  Eigen::MatrixXd coded(13, 11);
  Eigen::VectorXd y(13);
  std::vector<PointType> types(12, PointType::screening);
  types.push_back(PointType::centre);
  for (int i = 0; i < 13; ++i) {
    for (int j = 0; j < 11; ++j) coded(i, j) = t4[i][j];
    y(i) = t4[i][11];
  }
  Design d("plackett_burman", f, coded, types);
  d.set_response(Response{"angle", "deg", y});
  return d;
}

Design paper_ccd(double alpha) {
  const double t7[20][4] = {
      {-1, -1, -1, 32.6869}, {1, -1, -1, 36.3865}, {-1, 1, -1, 35.6033}, {1, 1, -1, 40.1298},
      {-1, -1, 1, 33.7951},  {1, -1, 1, 34.022},   {-1, 1, 1, 37.6747},  {1, 1, 1, 42.2059},
      {-9, 0, 0, 30.0701},   {9, 0, 0, 39.5794},   {0, -9, 0, 29.6997},  {0, 9, 0, 41.0097},
      {0, 0, -9, 34.4625},   {0, 0, 9, 38.6959},   {0, 0, 0, 38.1124},   {0, 0, 0, 40.5867},
      {0, 0, 0, 40.421},     {0, 0, 0, 36.2433},   {0, 0, 0, 38.8288},   {0, 0, 0, 37.8508}};
  std::vector<Factor> f = {{"X2", "-", 0.05, 0.2}, {"X4", "J/m^2", 1, 5}, {"X5", "-", 0.4, 0.7}};
  Eigen::MatrixXd coded(20, 3);
  Eigen::VectorXd y(20);
  std::vector<PointType> types;
  for (int i = 0; i < 20; ++i) {
    for (int j = 0; j < 3; ++j)
      coded(i, j) = t7[i][j] == 9 ? alpha : t7[i][j] == -9 ? -alpha : t7[i][j];
    y(i) = t7[i][3];
    types.push_back(i < 8 ? PointType::factorial : i < 14 ? PointType::axial : PointType::centre);
  }
  Design d("ccd_inscribed", f, coded, types, alpha);
  d.set_response(Response{"angle", "deg", y});
  return d;
}

}  // namespace

// Linearised bound on how much `q` can move when every response moves by up to `half_step`.
template <class Q>
double rounding_bound(const Design& d, Q q, double half_step) {
  const Eigen::VectorXd y = d.response("angle")->values;
  const double h = 1e-6;
  double bound = 0.0;
  for (Eigen::Index i = 0; i < y.size(); ++i) {
    Design up = d;
    Design dn = d;
    Eigen::VectorXd yu = y, yd = y;
    yu(i) += h;
    yd(i) -= h;
    up.set_response(Response{"angle", "deg", yu});
    dn.set_response(Response{"angle", "deg", yd});
    bound += std::abs(q(up) - q(dn)) / (2.0 * h) * half_step;
  }
  return bound;
}

TEST(CalibrationPaperTable5, PlackettBurmanAnova) {
  const Design d = paper_pb();
  const ModelSpec spec = ModelSpec::make(11, d.real_factors(), ModelSpec::Order::linear);
  const LinearModelFit fit(d, "angle", spec);
  auto column = [&](const std::string& src, double AnovaRow::*field) {
    return [=](const Design& dd) {
      return (LinearModelFit(dd, "angle", spec).anova_row(src)->*field);
    };
  };
  auto expect_rounded = [&](const std::string& src, double AnovaRow::*field, double printed,
                            int decimals, const char* what) {
    const double value = fit.anova_row(src)->*field;
    const double tol =
        0.5 * std::pow(10.0, -decimals) + rounding_bound(d, column(src, field), 0.0005);
    EXPECT_NEAR(value, printed, tol) << src << " " << what;
  };
  struct Row {
    const char* src;
    double ss;
    double ms;
    double f;
    double p;
  };
  // Table 5, printed to 2 decimals (SS, MS, F) and 4 decimals (p).
  const Row rows[] = {{"Model", 183.43, 26.20, 19.49, 0.0024}, {"X1", 1.02, 1.02, 0.76, 0.4228},
                      {"X2", 99.88, 99.88, 74.30, 0.0003},     {"X3", 6.67, 6.67, 4.96, 0.0765},
                      {"X4", 59.90, 59.90, 44.55, 0.0011},     {"X5", 10.23, 10.23, 7.61, 0.0399},
                      {"X6", 3.24, 3.24, 2.41, 0.1815},        {"X7", 2.49, 2.49, 1.85, 0.2315}};
  for (const Row& r : rows) {
    const AnovaRow* a = fit.anova_row(r.src);
    ASSERT_NE(a, nullptr) << r.src;
    expect_rounded(r.src, &AnovaRow::ss, r.ss, 2, "SS");
    expect_rounded(r.src, &AnovaRow::ms, r.ms, 2, "MS");
    expect_rounded(r.src, &AnovaRow::f, r.f, 2, "F");
    expect_rounded(r.src, &AnovaRow::p, r.p, 4, "p");
  }
  // The numbers the issue names, at the printed precision with no allowance at all.
  expect_printed(fit.anova_row("Model")->ss, 183.43, 2, "model SS");
  expect_printed(fit.anova_row("X2")->ss, 99.88, 2, "X2 SS");
  expect_printed(fit.anova_row("X2")->p, 0.0003, 4, "X2 p");
  EXPECT_NEAR(fit.anova_row("X2")->f, 74.30, 0.01) << "74.3085 from the 3-decimal responses";
  EXPECT_EQ(fit.anova_row("Model")->df, 7.0);
  const AnovaRow* res = fit.anova_row("Residual");
  ASSERT_NE(res, nullptr);
  expect_printed(res->ss, 6.72, 2, "residual SS");
  EXPECT_EQ(res->df, 5.0);
  expect_printed(res->ms, 1.34, 2, "residual MS");
  const AnovaRow* tot = fit.anova_row("Corrected total");
  expect_rounded("Corrected total", &AnovaRow::ss, 190.15, 2, "SS");
  EXPECT_EQ(tot->df, 12.0);
  EXPECT_EQ(fit.anova_row("Lack of fit"), nullptr) << "one centre point: no pure error";
}

TEST(CalibrationPaperEquation12, CodedCoefficients) {
  const Design d = paper_ccd(rotatable_alpha(3));
  const LinearModelFit fit(d, "angle", ModelSpec::make(3, {0, 1, 2}, ModelSpec::Order::quadratic));
  // Term order of ModelSpec::make: 1, X2, X4, X5, X2X4, X2X5, X4X5, X2^2, X4^2, X5^2 -- the
  // order of equation 12.
  const double eq12[10] = {38.64, 2.12, 2.76, 0.73, 0.64, -0.43, 0.68, -1.12, -0.93, -0.49};
  for (int j = 0; j < 10; ++j) {
    expect_printed(fit.beta()(j), eq12[j], 2, fit.coefficients()[static_cast<std::size_t>(j)].term);
  }
}

TEST(CalibrationPaperTable8, CompositeAnova) {
  const Design d = paper_ccd(rotatable_alpha(3));
  const LinearModelFit fit(d, "angle", ModelSpec::make(3, {0, 1, 2}, ModelSpec::Order::quadratic));
  struct Row {
    const char* src;
    double ss;
    int ss_dec;
    double df;
    double ms;
    int ms_dec;
    double f;
    int f_dec;
    double p;
    int p_dec;
  };
  // Table 8 prints with varying precision (23.4, 7.7, 0.498, 0.071): each row carries its own.
  const Row rows[] = {{"Model", 210.64, 2, 9, 23.4, 1, 7.7, 1, 0.0019, 4},
                      {"X2", 61.48, 2, 1, 61.48, 2, 20.22, 2, 0.0011, 4},
                      {"X4", 104.32, 2, 1, 104.32, 2, 34.3, 1, 0.0002, 4},
                      {"X5", 7.34, 2, 1, 7.34, 2, 2.41, 2, 0.1514, 4},
                      {"X2*X4", 3.29, 2, 1, 3.29, 2, 1.08, 2, 0.3227, 4},
                      {"X2*X5", 1.5, 1, 1, 1.5, 1, 0.49, 2, 0.498, 3},
                      {"X4*X5", 3.65, 2, 1, 3.65, 2, 1.2, 1, 0.2989, 4},
                      {"X2^2", 17.92, 2, 1, 17.92, 2, 5.89, 2, 0.0356, 4},
                      {"X4^2", 12.41, 2, 1, 12.41, 2, 4.08, 2, 0.071, 3},
                      {"X5^2", 3.53, 2, 1, 3.53, 2, 1.16, 2, 0.3066, 4},
                      {"Lack of fit", 16.77, 2, 5, 3.35, 2, 1.23, 2, 0.4129, 4}};
  for (const Row& r : rows) {
    const AnovaRow* a = fit.anova_row(r.src);
    ASSERT_NE(a, nullptr) << r.src;
    expect_printed(a->ss, r.ss, r.ss_dec, std::string(r.src) + " SS");
    EXPECT_EQ(a->df, r.df) << r.src;
    expect_printed(a->ms, r.ms, r.ms_dec, std::string(r.src) + " MS");
    expect_printed(a->f, r.f, r.f_dec, std::string(r.src) + " F");
    expect_printed(a->p, r.p, r.p_dec, std::string(r.src) + " p");
  }
  const AnovaRow* res = fit.anova_row("Residual");
  expect_printed(res->ss, 30.41, 2, "residual SS");
  EXPECT_EQ(res->df, 10.0);
  expect_printed(res->ms, 3.04, 2, "residual MS");
  const AnovaRow* pe = fit.anova_row("Pure error");
  ASSERT_NE(pe, nullptr);
  expect_printed(pe->ss, 13.64, 2, "pure error SS");
  EXPECT_EQ(pe->df, 5.0);
  expect_printed(pe->ms, 2.73, 2, "pure error MS");
  const AnovaRow* tot = fit.anova_row("Corrected total");
  expect_printed(tot->ss, 241.04, 2, "total SS");
  EXPECT_EQ(tot->df, 19.0);
}
