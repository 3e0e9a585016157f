#include "calibration/model.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>

#include "calibration/stats.h"

namespace seedsim::calibration {

namespace {
constexpr double nan_v = std::numeric_limits<double>::quiet_NaN();
}

bool Term::is_intercept() const {
  return degree() == 0;
}

int Term::degree() const {
  int d = 0;
  for (int p : powers) d += p;
  return d;
}

std::string Term::label(const std::vector<std::string>& symbols) const {
  if (is_intercept()) return "Intercept";
  std::string s;
  for (std::size_t j = 0; j < powers.size(); ++j) {
    if (powers[j] == 0) continue;
    if (!s.empty()) s += "*";
    s += j < symbols.size() ? symbols[j] : "x" + std::to_string(j + 1);
    if (powers[j] > 1) s += "^" + std::to_string(powers[j]);
  }
  return s;
}

ModelSpec::ModelSpec(std::vector<Term> terms) : terms_(std::move(terms)) {
  if (terms_.empty() || !terms_.front().is_intercept()) {
    throw std::invalid_argument("model: the first term must be the intercept");
  }
  for (const Term& t : terms_) {
    if (t.powers.size() != terms_.front().powers.size()) {
      throw std::invalid_argument("model: terms disagree on the number of factors");
    }
    for (int p : t.powers) {
      if (p < 0) throw std::invalid_argument("model: negative power");
    }
  }
}

ModelSpec ModelSpec::make(std::size_t factor_count, const std::vector<std::size_t>& factors,
                          Order order) {
  std::vector<Term> terms;
  terms.push_back(Term{std::vector<int>(factor_count, 0)});
  for (std::size_t f : factors) {
    if (f >= factor_count) throw std::invalid_argument("model: factor index out of range");
    Term t{std::vector<int>(factor_count, 0)};
    t.powers[f] = 1;
    terms.push_back(t);
  }
  if (order != Order::linear) {
    for (std::size_t a = 0; a < factors.size(); ++a) {
      for (std::size_t b = a + 1; b < factors.size(); ++b) {
        Term t{std::vector<int>(factor_count, 0)};
        t.powers[factors[a]] = 1;
        t.powers[factors[b]] = 1;
        terms.push_back(t);
      }
    }
  }
  if (order == Order::quadratic) {
    for (std::size_t f : factors) {
      Term t{std::vector<int>(factor_count, 0)};
      t.powers[f] = 2;
      terms.push_back(t);
    }
  }
  return ModelSpec(std::move(terms));
}

std::optional<ModelSpec::Order> model_order_from_string(const std::string& s) {
  if (s == "linear" || s == "main") return ModelSpec::Order::linear;
  if (s == "interaction" || s == "2fi") return ModelSpec::Order::interaction;
  if (s == "quadratic") return ModelSpec::Order::quadratic;
  return std::nullopt;
}

std::size_t ModelSpec::factor_count() const {
  return terms_.front().powers.size();
}

Eigen::RowVectorXd ModelSpec::model_row(const Eigen::VectorXd& x) const {
  Eigen::RowVectorXd r(static_cast<Eigen::Index>(terms_.size()));
  for (std::size_t t = 0; t < terms_.size(); ++t) {
    double v = 1.0;
    for (std::size_t j = 0; j < terms_[t].powers.size(); ++j) {
      for (int p = 0; p < terms_[t].powers[j]; ++p) v *= x(static_cast<Eigen::Index>(j));
    }
    r(static_cast<Eigen::Index>(t)) = v;
  }
  return r;
}

Eigen::MatrixXd ModelSpec::model_matrix(const Eigen::MatrixXd& coded) const {
  if (static_cast<std::size_t>(coded.cols()) != factor_count()) {
    throw std::invalid_argument("model: design has a different number of factors");
  }
  Eigen::MatrixXd m(coded.rows(), static_cast<Eigen::Index>(terms_.size()));
  for (Eigen::Index i = 0; i < coded.rows(); ++i) m.row(i) = model_row(coded.row(i).transpose());
  return m;
}

namespace {

Eigen::MatrixXd inverse_normal_matrix(const Eigen::MatrixXd& x) {
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(x);
  if (qr.rank() < x.cols()) {
    throw std::invalid_argument("model: the design cannot estimate every term (rank " +
                                std::to_string(qr.rank()) + " < " + std::to_string(x.cols()) +
                                " terms); drop terms or add runs");
  }
  const Eigen::MatrixXd xtx = x.transpose() * x;
  return xtx.ldlt().solve(Eigen::MatrixXd::Identity(x.cols(), x.cols()));
}

}  // namespace

double prediction_variance(const Design& design, const ModelSpec& spec, const Eigen::VectorXd& x0) {
  const Eigen::MatrixXd c = inverse_normal_matrix(spec.model_matrix(design.coded()));
  const Eigen::RowVectorXd r = spec.model_row(x0);
  return r * c * r.transpose();
}

LinearModelFit::LinearModelFit(const Design& design, const std::string& response, ModelSpec spec,
                               double confidence)
    : spec_(std::move(spec)),
      factors_(design.factors()),
      response_(response),
      coded_limit_(design.coded_limit()),
      confidence_(confidence) {
  if (!(confidence > 0.0 && confidence < 1.0)) {
    throw std::invalid_argument("model: confidence must lie in (0, 1)");
  }
  const Response* r = design.response(response);
  if (r == nullptr)
    throw std::invalid_argument("model: the design has no response '" + response + "'");
  for (const Factor& f : factors_) names_.push_back(f.name);
  for (std::size_t j = 0; j < factors_.size(); ++j) {
    for (const Term& t : spec_.terms()) {
      if (t.powers[j] > 0) {
        model_factors_.push_back(j);
        break;
      }
    }
  }

  std::vector<Eigen::Index> rows;
  for (Eigen::Index i = 0; i < r->values.size(); ++i) {
    if (std::isfinite(r->values(i))) rows.push_back(i);
  }
  const auto n = static_cast<Eigen::Index>(rows.size());
  const auto p = static_cast<Eigen::Index>(spec_.size());
  if (n <= p) {
    throw std::invalid_argument("model: " + std::to_string(n) +
                                " runs with a response cannot fit " + std::to_string(p) +
                                " terms and leave a residual");
  }
  x_coded_.resize(n, design.coded().cols());
  y_.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    x_coded_.row(i) = design.coded().row(rows[static_cast<std::size_t>(i)]);
    y_(i) = r->values(rows[static_cast<std::size_t>(i)]);
  }

  const Eigen::MatrixXd x = spec_.model_matrix(x_coded_);
  const Eigen::MatrixXd c = inverse_normal_matrix(x);
  beta_ = x.colPivHouseholderQr().solve(y_);
  const Eigen::VectorXd e = y_ - x * beta_;
  const double sse = e.squaredNorm();
  const double sst = (y_.array() - y_.mean()).square().sum();
  df_res_ = static_cast<double>(n - p);
  mse_ = sse / df_res_;
  const double ssm = sst - sse;
  const double df_model = static_cast<double>(p - 1);
  // A perfect fit leaves mse = 0 (to rounding): report F = inf rather than 0/0.
  const bool exact = mse_ <= 1e-28 * std::max(1.0, sst);
  auto f_of = [&](double ms, double ms_err) {
    return exact ? std::numeric_limits<double>::infinity() : ms / ms_err;
  };

  r2_ = sst > 0.0 ? ssm / sst : nan_v;
  adj_r2_ = sst > 0.0 ? 1.0 - mse_ / (sst / static_cast<double>(n - 1)) : nan_v;
  press_ = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double h = x.row(i) * c * x.row(i).transpose();
    press_ +=
        h < 1.0 - 1e-12 ? std::pow(e(i) / (1.0 - h), 2) : std::numeric_limits<double>::infinity();
  }
  pred_r2_ = sst > 0.0 ? 1.0 - press_ / sst : nan_v;

  const double tq = t_quantile(0.5 * (1.0 + confidence_), df_res_);
  for (Eigen::Index j = 0; j < p; ++j) {
    Coefficient co;
    co.term = spec_.terms()[static_cast<std::size_t>(j)].label(names_);
    co.estimate = beta_(j);
    co.std_error = std::sqrt(mse_ * c(j, j));
    co.t = exact ? std::numeric_limits<double>::infinity() : co.estimate / co.std_error;
    co.p = t_two_sided(co.t, df_res_);
    co.ci_low = co.estimate - tq * co.std_error;
    co.ci_high = co.estimate + tq * co.std_error;
    const double centred_ss = (x.col(j).array() - x.col(j).mean()).square().sum();
    co.vif = j == 0 ? nan_v : c(j, j) * centred_ss;
    coefficients_.push_back(co);
  }

  anova_.push_back(
      AnovaRow{"Model", ssm, df_model, ssm / df_model, f_of(ssm / df_model, mse_), 0.0});
  anova_.back().p = f_upper_tail(anova_.back().f, df_model, df_res_);
  for (Eigen::Index j = 1; j < p; ++j) {
    const double ss = beta_(j) * beta_(j) / c(j, j);
    AnovaRow row{coefficients_[static_cast<std::size_t>(j)].term, ss, 1.0, ss, f_of(ss, mse_), 0.0};
    row.p = f_upper_tail(row.f, 1.0, df_res_);
    anova_.push_back(row);
  }
  anova_.push_back(AnovaRow{"Residual", sse, df_res_, mse_, nan_v, nan_v});

  // Pure error: runs that repeat the same settings of the model's factors.
  std::vector<bool> used(static_cast<std::size_t>(n), false);
  double ss_pe = 0.0;
  double df_pe = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (used[static_cast<std::size_t>(i)]) continue;
    std::vector<Eigen::Index> group{i};
    for (Eigen::Index k = i + 1; k < n; ++k) {
      bool same = true;
      for (std::size_t f : model_factors_) {
        const auto ff = static_cast<Eigen::Index>(f);
        if (std::abs(x_coded_(i, ff) - x_coded_(k, ff)) > 1e-9) same = false;
      }
      if (same) group.push_back(k);
    }
    for (Eigen::Index g : group) used[static_cast<std::size_t>(g)] = true;
    if (group.size() < 2) continue;
    double mean = 0.0;
    for (Eigen::Index g : group) mean += y_(g);
    mean /= static_cast<double>(group.size());
    for (Eigen::Index g : group) ss_pe += (y_(g) - mean) * (y_(g) - mean);
    df_pe += static_cast<double>(group.size() - 1);
  }
  const double df_lof = df_res_ - df_pe;
  if (df_pe > 0.0 && df_lof > 0.0) {
    const double ss_lof = std::max(0.0, sse - ss_pe);
    const double ms_pe = ss_pe / df_pe;
    AnovaRow lof{"Lack of fit", ss_lof, df_lof, ss_lof / df_lof, nan_v, nan_v};
    lof.f = ms_pe > 0.0 ? lof.ms / ms_pe : std::numeric_limits<double>::infinity();
    lof.p = f_upper_tail(lof.f, df_lof, df_pe);
    anova_.push_back(lof);
    anova_.push_back(AnovaRow{"Pure error", ss_pe, df_pe, ms_pe, nan_v, nan_v});
  }
  anova_.push_back(
      AnovaRow{"Corrected total", sst, static_cast<double>(n - 1), nan_v, nan_v, nan_v});
}

const AnovaRow* LinearModelFit::anova_row(const std::string& source) const {
  for (const AnovaRow& r : anova_) {
    if (r.source == source) return &r;
  }
  return nullptr;
}

double LinearModelFit::predict_coded(const Eigen::VectorXd& x) const {
  return spec_.model_row(x).dot(beta_);
}

Eigen::VectorXd LinearModelFit::gradient_coded(const Eigen::VectorXd& x) const {
  Eigen::VectorXd g = Eigen::VectorXd::Zero(x.size());
  for (std::size_t t = 0; t < spec_.size(); ++t) {
    const Term& term = spec_.terms()[t];
    for (std::size_t j = 0; j < term.powers.size(); ++j) {
      if (term.powers[j] == 0) continue;
      double v = beta_(static_cast<Eigen::Index>(t)) * term.powers[j];
      for (std::size_t k = 0; k < term.powers.size(); ++k) {
        const int pw = k == j ? term.powers[k] - 1 : term.powers[k];
        for (int q = 0; q < pw; ++q) v *= x(static_cast<Eigen::Index>(k));
      }
      g(static_cast<Eigen::Index>(j)) += v;
    }
  }
  return g;
}

double LinearModelFit::to_coded(std::size_t factor, double actual) const {
  const Factor& f = factors_.at(factor);
  return (actual - 0.5 * (f.low + f.high)) * 2.0 * coded_limit_ / (f.high - f.low);
}

double LinearModelFit::to_actual(std::size_t factor, double coded) const {
  const Factor& f = factors_.at(factor);
  return 0.5 * (f.low + f.high) + coded * (f.high - f.low) / (2.0 * coded_limit_);
}

std::vector<ActualCoefficient> LinearModelFit::coefficients_actual() const {
  // coded_j = (x_j - m_j) / s_j: expand every coded monomial binomially into actual monomials.
  std::map<std::vector<int>, double> acc;
  const std::size_t k = factors_.size();
  for (std::size_t t = 0; t < spec_.size(); ++t) {
    std::map<std::vector<int>, double> poly{
        {std::vector<int>(k, 0), beta_(static_cast<Eigen::Index>(t))}};
    const Term& term = spec_.terms()[t];
    for (std::size_t j = 0; j < k; ++j) {
      const int e = term.powers[j];
      if (e == 0) continue;
      const double m = 0.5 * (factors_[j].low + factors_[j].high);
      const double s = (factors_[j].high - factors_[j].low) / (2.0 * coded_limit_);
      std::map<std::vector<int>, double> next;
      for (const auto& [pw, val] : poly) {
        double binom = 1.0;
        for (int q = 0; q <= e; ++q) {
          // C(e, q) x^q (-m)^(e-q) / s^e
          std::vector<int> np = pw;
          np[j] += q;
          next[np] += val * binom * std::pow(-m, e - q) / std::pow(s, e);
          binom = binom * (e - q) / (q + 1);
        }
      }
      poly = std::move(next);
    }
    for (const auto& [pw, val] : poly) acc[pw] += val;
  }
  std::vector<ActualCoefficient> out;
  // Keep the model's term order: intercept, then the order the terms appear in the spec.
  for (const Term& term : spec_.terms()) {
    const auto it = acc.find(term.powers);
    if (it == acc.end()) continue;
    out.push_back(ActualCoefficient{term.powers, term.label(names_), it->second});
    acc.erase(it);
  }
  for (const auto& [pw, val] : acc) {  // only for non-hierarchical models
    out.push_back(ActualCoefficient{pw, Term{pw}.label(names_), val});
  }
  return out;
}

}  // namespace seedsim::calibration
