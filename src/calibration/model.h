#pragma once
// Linear models in coded units, least squares with Eigen, and their ANOVA.
//
// Why coded units: the designs are orthogonal (or nearly) there, so effects are comparable and
// the tables match what Design-Expert and Minitab print. Coefficients are also given in actual
// units by expanding the polynomial (coefficients_actual()).
//
// ANOVA sums of squares are Type III (partial): for each term, the increase of the residual sum
// of squares when that term alone is dropped from the full model, SS_j = b_j^2 / [(X'X)^-1]_jj
// for one-column terms. Model SS is the regression SS about the mean; lack of fit is split from
// the residual when some runs repeat the same settings (pure error from those replicates, usually
// the centre points). Factors that are not in the model (dummy columns of a screening design)
// are simply not terms, so their degrees of freedom fall into the residual ("pooled").
#include <Eigen/Dense>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "calibration/design.h"

namespace seedsim::calibration {

/// A monomial in the coded factors: powers[j] is the exponent of design factor j.
struct Term {
  std::vector<int> powers;
  bool is_intercept() const;
  int degree() const;
  /// "1", "A", "A*B", "A^2" with the given factor symbols.
  std::string label(const std::vector<std::string>& symbols) const;
};

/// Which terms a model has. The intercept is always term 0.
class ModelSpec {
 public:
  enum class Order { linear, interaction, quadratic };
  /// Terms of the given order in `factors` (indices into the design's factors).
  static ModelSpec make(std::size_t factor_count, const std::vector<std::size_t>& factors,
                        Order order);
  explicit ModelSpec(std::vector<Term> terms);

  const std::vector<Term>& terms() const { return terms_; }
  std::size_t size() const { return terms_.size(); }
  std::size_t factor_count() const;
  /// Model matrix: one row per run of `coded` (runs x factors), one column per term.
  Eigen::MatrixXd model_matrix(const Eigen::MatrixXd& coded) const;
  Eigen::RowVectorXd model_row(const Eigen::VectorXd& coded_point) const;

 private:
  std::vector<Term> terms_;
};

std::optional<ModelSpec::Order> model_order_from_string(const std::string& s);

/// Scaled prediction variance x0' (X'X)^-1 x0 of `spec` on `design` at a coded point: the
/// prediction variance in units of sigma^2 (multiply by N for Box-Hunter's scaled form).
double prediction_variance(const Design& design, const ModelSpec& spec, const Eigen::VectorXd& x0);

struct Coefficient {
  std::string term;       ///< label with factor names
  double estimate = 0.0;  ///< coded units
  double std_error = 0.0;
  double t = 0.0;
  double p = 0.0;       ///< two-sided
  double ci_low = 0.0;  ///< confidence interval (level of the fit)
  double ci_high = 0.0;
  double vif = 1.0;  ///< variance inflation factor (1 for orthogonal designs)
};

/// One ANOVA line; NaN where a column does not apply (e.g. F of the residual).
struct AnovaRow {
  std::string source;
  double ss = 0.0;
  double df = 0.0;
  double ms = 0.0;
  double f = 0.0;
  double p = 0.0;
};

/// A coefficient of the polynomial in actual units.
struct ActualCoefficient {
  std::vector<int> powers;
  std::string term;
  double value = 0.0;
};

class LinearModelFit {
 public:
  /// Fit `response` of `design` (runs with a NaN response are skipped). Throws
  /// std::invalid_argument when there are fewer runs than terms or the design cannot separate
  /// the terms (rank deficient).
  LinearModelFit(const Design& design, const std::string& response, ModelSpec spec,
                 double confidence = 0.95);

  const ModelSpec& spec() const { return spec_; }
  const std::vector<std::string>& factor_names() const { return names_; }
  const std::string& response_name() const { return response_; }
  const Eigen::VectorXd& beta() const { return beta_; }
  const std::vector<Coefficient>& coefficients() const { return coefficients_; }
  std::vector<ActualCoefficient> coefficients_actual() const;

  /// Model, each term, [Lack of fit, Pure error,] Residual, Corrected total.
  const std::vector<AnovaRow>& anova() const { return anova_; }
  const AnovaRow* anova_row(const std::string& source) const;

  double r_squared() const { return r2_; }
  double adjusted_r_squared() const { return adj_r2_; }
  double predicted_r_squared() const { return pred_r2_; }
  double press() const { return press_; }
  double residual_std() const { return std::sqrt(mse_); }
  double residual_df() const { return df_res_; }
  double confidence() const { return confidence_; }
  std::size_t run_count() const { return static_cast<std::size_t>(y_.size()); }

  double predict_coded(const Eigen::VectorXd& coded_point) const;
  Eigen::VectorXd gradient_coded(const Eigen::VectorXd& coded_point) const;
  /// Coded value of factor j for an actual value, and back (uses the design's ranges).
  double to_coded(std::size_t factor, double actual) const;
  double to_actual(std::size_t factor, double coded) const;
  const std::vector<Factor>& factors() const { return factors_; }
  double coded_limit() const { return coded_limit_; }
  /// Factors that appear in some term (the model's inputs).
  const std::vector<std::size_t>& model_factors() const { return model_factors_; }
  /// Coded design points that were used in the fit (runs x factors).
  const Eigen::MatrixXd& coded_points() const { return x_coded_; }
  const Eigen::VectorXd& observed() const { return y_; }

 private:
  ModelSpec spec_;
  std::vector<Factor> factors_;
  std::vector<std::string> names_;
  std::vector<std::size_t> model_factors_;
  std::string response_;
  double coded_limit_ = 1.0;
  double confidence_ = 0.95;
  Eigen::MatrixXd x_coded_;
  Eigen::VectorXd y_;
  Eigen::VectorXd beta_;
  std::vector<Coefficient> coefficients_;
  std::vector<AnovaRow> anova_;
  double r2_ = 0.0, adj_r2_ = 0.0, pred_r2_ = 0.0, press_ = 0.0, mse_ = 0.0, df_res_ = 0.0;
};

}  // namespace seedsim::calibration
