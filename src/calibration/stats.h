#pragma once
// Tail probabilities and quantiles (Boost.Math), with the degenerate cases a perfect fit
// produces (F = inf, df = 0) answered instead of thrown.
namespace seedsim::calibration {

/// P(F > f) for an F(df1, df2) variable; 0 for f = inf, NaN when df1 or df2 is not positive.
double f_upper_tail(double f, double df1, double df2);
/// Two-sided P(|T| > |t|) for Student's t with `df` degrees of freedom.
double t_two_sided(double t, double df);
/// Quantile of Student's t.
double t_quantile(double probability, double df);

}  // namespace seedsim::calibration
