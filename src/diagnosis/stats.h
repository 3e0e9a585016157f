#pragma once
// The statistics the decisions rest on, each a small function with a hand-checked unit test
// (diagnosis.md pitfall 6: formula bugs in reference code).
#include <vector>

namespace seedsim::diag {

/// Upper tail P(X > x) of chi-square with `dof` degrees of freedom (dof > 0, may be fractional).
double chi2_upper(double x, double dof);
/// p-value of a likelihood-ratio statistic for one parameter whose null value sits on the
/// boundary of its range: the 50:50 mixture of chi2_0 and chi2_1 (Self & Liang 1987), i.e.
/// 0.5 P(chi2_1 > lrt) for lrt > 0 and 1 for lrt <= 0.
double chibar2_p(double lrt);
/// Standard normal upper tail and quantile.
double normal_upper(double z);
double normal_quantile(double p);
/// Holm step-down adjusted p-values, in the input order.
std::vector<double> holm(const std::vector<double>& p);
/// -2 log L + 2k + 2k(k+1)/(n-k-1) (small-sample AIC); n <= k + 1 gives +infinity.
double aicc(double minus2_log_l, int k, double n);
/// -2 log L + k ln n.
double bic(double minus2_log_l, int k, double n);

}  // namespace seedsim::diag
