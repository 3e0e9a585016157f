#include "calibration/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace seedsim::calibration {

namespace {

// `f`: "%.Nf" or "%.Ng" with N a single digit; parsed here so the format stays a literal.
std::string num(double v, const char* f = "%.4f") {
  if (std::isnan(v)) return "";
  if (std::isinf(v)) return "inf";
  const int digits = f[2] - '0';
  char buf[512];
  if (f[3] == 'g') {
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  } else {
    std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  }
  return buf;
}

std::string pval(double p) {
  if (std::isnan(p)) return "";
  if (p < 0.0001) return "< 0.0001";
  return num(p, "%.4f");
}

std::string pad(const std::string& s, std::size_t w, bool right = true) {
  if (s.size() >= w) return s;
  return right ? std::string(w - s.size(), ' ') + s : s + std::string(w - s.size(), ' ');
}

nlohmann::json jnum(double v) {
  if (std::isfinite(v)) return v;
  return nullptr;
}

}  // namespace

std::string anova_text(const LinearModelFit& fit) {
  std::size_t w = 18;
  for (const AnovaRow& r : fit.anova()) w = std::max(w, r.source.size() + 2);
  std::ostringstream o;
  o << "Response: " << fit.response_name() << "   runs: " << fit.run_count() << "\n\n";
  o << "ANOVA (Type III sums of squares)\n";
  o << pad("Source", w, false) << pad("SS", 12) << pad("df", 5) << pad("MS", 12) << pad("F", 10)
    << pad("p", 10) << "\n";
  for (const AnovaRow& r : fit.anova()) {
    std::string mark;
    if (!std::isnan(r.p) && r.source != "Lack of fit")
      mark = r.p < 0.01 ? " **" : r.p < 0.05 ? " *" : "";
    o << pad(r.source, w, false) << pad(num(r.ss), 12) << pad(num(r.df, "%.0f"), 5)
      << pad(num(r.ms), 12) << pad(num(r.f, "%.3f"), 10) << pad(pval(r.p), 10) << mark << "\n";
  }
  o << "(** p < 0.01, * p < 0.05)\n\n";
  o << "R^2 = " << num(fit.r_squared()) << "   adjusted R^2 = " << num(fit.adjusted_r_squared())
    << "   predicted R^2 = " << num(fit.predicted_r_squared()) << "   PRESS = " << num(fit.press())
    << "   residual std = " << num(fit.residual_std()) << "\n\n";
  const int ci = static_cast<int>(std::lround(100.0 * fit.confidence()));
  o << "Coefficients in coded units (" << ci << " % confidence intervals)\n";
  o << pad("Term", w, false) << pad("estimate", 11) << pad("std err", 10) << pad("t", 9)
    << pad("p", 10) << pad("CI low", 11) << pad("CI high", 11) << pad("VIF", 7) << "\n";
  for (const Coefficient& c : fit.coefficients()) {
    o << pad(c.term, w, false) << pad(num(c.estimate), 11) << pad(num(c.std_error), 10)
      << pad(num(c.t, "%.3f"), 9) << pad(pval(c.p), 10) << pad(num(c.ci_low), 11)
      << pad(num(c.ci_high), 11) << pad(num(c.vif, "%.2f"), 7) << "\n";
  }
  o << "\nCoefficients in actual units\n";
  for (const ActualCoefficient& c : fit.coefficients_actual()) {
    o << pad(c.term, w, false) << pad(num(c.value, "%.6g"), 14) << "\n";
  }
  return o.str();
}

nlohmann::json fit_json(const LinearModelFit& fit) {
  nlohmann::json j;
  j["response"] = fit.response_name();
  j["runs"] = fit.run_count();
  j["confidence"] = fit.confidence();
  nlohmann::json factors = nlohmann::json::array();
  for (const Factor& f : fit.factors()) {
    factors.push_back(
        {{"name", f.name}, {"unit", f.unit}, {"low", f.low}, {"high", f.high}, {"dummy", f.dummy}});
  }
  j["factors"] = factors;
  j["coded_limit"] = fit.coded_limit();
  for (const AnovaRow& r : fit.anova()) {
    j["anova"].push_back({{"source", r.source},
                          {"ss", jnum(r.ss)},
                          {"df", jnum(r.df)},
                          {"ms", jnum(r.ms)},
                          {"f", jnum(r.f)},
                          {"p", jnum(r.p)}});
  }
  j["r_squared"] = jnum(fit.r_squared());
  j["adjusted_r_squared"] = jnum(fit.adjusted_r_squared());
  j["predicted_r_squared"] = jnum(fit.predicted_r_squared());
  j["press"] = jnum(fit.press());
  j["residual_std"] = jnum(fit.residual_std());
  for (const Coefficient& c : fit.coefficients()) {
    j["coefficients_coded"].push_back({{"term", c.term},
                                       {"estimate", c.estimate},
                                       {"std_error", jnum(c.std_error)},
                                       {"t", jnum(c.t)},
                                       {"p", jnum(c.p)},
                                       {"ci_low", jnum(c.ci_low)},
                                       {"ci_high", jnum(c.ci_high)},
                                       {"vif", jnum(c.vif)}});
  }
  for (const ActualCoefficient& c : fit.coefficients_actual()) {
    j["coefficients_actual"].push_back(
        {{"term", c.term}, {"powers", c.powers}, {"value", c.value}});
  }
  return j;
}

std::string family_text(const LinearModelFit& fit, const TargetFamily& family,
                        const std::optional<Selection>& selection, const std::string& criterion) {
  std::ostringstream o;
  o << "Parameter sets with predicted " << fit.response_name() << " = " << family.target
    << " inside the design region\n";
  if (family.points.empty()) {
    o << "  none: the target is not reached inside the region\n";
    return o.str();
  }
  o << "  " << family.points.size() << " sampled members, solved for "
    << fit.factors()[family.solved_factor].name << " on a grid of the others; spans:\n";
  const auto span = family.actual_span();
  std::size_t w = 22;  // names as long as config keys (seed_soil.surface_energy) still line up
  for (std::size_t f : family.factors) w = std::max(w, fit.factors()[f].name.size() + 2);
  for (std::size_t i = 0; i < family.factors.size(); ++i) {
    const Factor& f = fit.factors()[family.factors[i]];
    o << "    " << pad(f.name, w, false) << num(span[i].first, "%.5g") << " .. "
      << num(span[i].second, "%.5g") << " " << f.unit << "\n";
  }
  if (selection) {
    o << "  chosen by " << criterion << (selection->polished ? " (polished by COBYLA)" : "")
      << ":\n";
    for (std::size_t f : family.factors) {
      o << "    " << pad(fit.factors()[f].name, w, false)
        << num(selection->point.actual(static_cast<Eigen::Index>(f)), "%.5g") << " "
        << fit.factors()[f].unit << "   (coded "
        << num(selection->point.coded(static_cast<Eigen::Index>(f)), "%.4f") << ")\n";
    }
    o << "    predicted " << fit.response_name() << " = " << num(selection->point.predicted, "%.4f")
      << ", score = " << num(selection->score, "%.6g") << "\n";
  }
  return o.str();
}

nlohmann::json family_json(const LinearModelFit& fit, const TargetFamily& family,
                           const std::optional<Selection>& selection,
                           const std::string& criterion) {
  nlohmann::json j;
  j["target"] = family.target;
  j["solved_factor"] = fit.factors()[family.solved_factor].name;
  std::vector<std::string> names;
  for (std::size_t f : family.factors) names.push_back(fit.factors()[f].name);
  j["factors"] = names;
  nlohmann::json pts = nlohmann::json::array();
  for (const FamilyPoint& p : family.points) {
    std::vector<double> a;
    for (std::size_t f : family.factors) a.push_back(p.actual(static_cast<Eigen::Index>(f)));
    pts.push_back(a);
  }
  j["members_actual"] = pts;
  if (selection) {
    nlohmann::json s;
    s["criterion"] = criterion;
    s["polished"] = selection->polished;
    s["score"] = selection->score;
    s["predicted"] = selection->point.predicted;
    for (std::size_t f : family.factors) {
      s["actual"][fit.factors()[f].name] = selection->point.actual(static_cast<Eigen::Index>(f));
      s["coded"][fit.factors()[f].name] = selection->point.coded(static_cast<Eigen::Index>(f));
    }
    j["selected"] = s;
  }
  return j;
}

}  // namespace seedsim::calibration
