#include "diagnosis/report.h"

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "common/error.h"
#include "io/plot.h"

namespace seedsim::diag {

namespace {

/// The labels of the conditions held out whole (build_features' held_out_conditions).
std::vector<std::string> held_out_labels(const FeatureSet& fs) {
  std::vector<std::string> out;
  for (const Condition& c : fs.conditions)
    if (c.held_out) out.push_back(c.label);
  return out;
}

/// The figure of a ridge profile: ridge.png, or profile_<parameter>.png.
std::string ridge_png(const FullRidge& r) {
  return r.parameter.empty() ? "ridge.png" : "profile_" + r.parameter + ".png";
}

std::string f3(double v, int digits = 3) {
  if (!std::isfinite(v)) return v > 0 ? "inf" : (v < 0 ? "-inf" : "n/a");
  std::ostringstream s;
  s.precision(digits);
  s << v;
  return s.str();
}

/// A number, or null where it is not finite (JSON has no NaN).
nlohmann::json finite_or_null(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
}

nlohmann::json fit_json(const Fit& f) {
  nlohmann::json j;
  j["mechanisms_on"] = f.model.on;
  j["chi2_fit"] = f.chi2;
  j["n_fit_features"] = f.n_fit;
  j["rms_z_fit"] = f.n_fit ? std::sqrt(f.chi2 / f.n_fit) : 0.0;
  j["chi2_holdout"] = f.chi2_holdout;
  j["n_holdout_features"] = f.n_holdout;
  j["rms_z_holdout"] = f.n_holdout ? std::sqrt(f.chi2_holdout / f.n_holdout) : 0.0;
  j["fisher_condition_number"] = f.condition_number;
  j["simulations"] = f.evaluations;
  nlohmann::json p = nlohmann::json::array();
  for (std::size_t i = 0; i < f.free.size(); ++i)
    p.push_back({{"name", f.free[i]}, {"value", f.value[i]}, {"ci95", {f.ci_lo[i], f.ci_hi[i]}}});
  j["parameters"] = p;
  // the estimates' correlation, rows and columns in the order of "parameters"
  const std::size_t k = f.free.size();
  nlohmann::json corr = nlohmann::json::array();
  if (f.correlation.size() == k * k)
    for (std::size_t r = 0; r < k; ++r)
      corr.push_back(std::vector<double>(f.correlation.begin() + static_cast<long>(r * k),
                                         f.correlation.begin() + static_cast<long>((r + 1) * k)));
  j["parameter_correlation"] = corr;
  return j;
}

nlohmann::json phases_json(const std::vector<PhaseStat>& ps) {
  nlohmann::json a = nlohmann::json::array();
  for (const PhaseStat& p : ps)
    a.push_back({{"condition", p.condition},
                 {"kind", to_string(p.kind)},
                 {"phase", p.phase},
                 {"window", {p.window_lo, p.window_hi}},
                 {"window_unit", p.window_unit},
                 {"n_features", p.n},
                 {"chi2", p.chi2},
                 {"dof", p.dof},
                 {"p", p.p},
                 {"p_holm", p.p_holm},
                 {"mean_z", p.mean_z},
                 {"mean_residual", p.mean_residual},
                 {"residual_unit", p.unit},
                 {"flagged", p.flagged}});
  return a;
}

}  // namespace

nlohmann::json to_json(const Diagnosis& d) {
  nlohmann::json j;
  j["verdict"] = d.verdict;
  j["accepted"] = nlohmann::json::array();
  for (const std::string& name : d.accepted) {
    const Mechanism& m = mechanism(name);
    for (std::size_t k = 0; k < d.final_fit.free.size(); ++k)
      if (d.final_fit.free[k] == m.parameter.name)
        j["accepted"].push_back(
            {{"mechanism", name},
             {"parameter", m.parameter.name},
             {"unit", m.parameter.unit},
             {"value", d.final_fit.value[k]},
             {"ci95", {d.final_fit.ci_lo[k], d.final_fit.ci_hi[k]}},
             {"ci95_method", d.final_fit.profiled[k] ? "profile likelihood" : "Wald"},
             {"description", m.description}});
  }
  j["concealment"] = d.concealment;
  j["tradeoffs"] = d.tradeoffs;
  j["located_mismatches"] = nlohmann::json::array();
  for (const PhaseStat& p : d.rounds.front().phases)
    if (p.flagged) j["located_mismatches"].push_back(phases_json({p})[0]);
  j["held_out_conditions"] = held_out_labels(d.features);
  j["baseline"] = fit_json(d.rounds.front().base);
  j["final"] = fit_json(d.final_fit);
  j["final_phases"] = phases_json(d.final_phases);
  if (d.corrected)
    j["corrected_for_full_scenarios"] = {{"uncorrected_verdict", d.uncorrected_verdict},
                                         {"uncorrected_full_scenario", d.uncorrected_full.sentence},
                                         {"correction", d.correction}};
  if (d.full.done) {
    auto side = [](const FullSide& s) {
      nlohmann::json k = nlohmann::json::array();
      for (const FullKindFit& x : s.kinds)
        k.push_back({{"kind", to_string(x.kind)},
                     {"chi2_fitted", x.chi2_fit},
                     {"n_fitted", x.n_fit},
                     {"chi2_holdout", x.chi2_holdout},
                     {"n_holdout", x.n_holdout},
                     {"chi2_reduced_fitted", x.chi2_reduced_fit},
                     {"chi2_reduced_holdout", x.chi2_reduced_holdout},
                     {"chi2_full_vs_reduced", x.chi2_full_vs_reduced},
                     {"n_missing", x.n_missing}});
      return nlohmann::json{{"overrides", s.overrides}, {"chi2_fitted", s.chi2_fit},
                            {"n_fitted", s.n_fit},      {"chi2_holdout", s.chi2_holdout},
                            {"n_holdout", s.n_holdout}, {"kinds", k},
                            {"features", s.sim}};
    };
    j["full_scenario"] = {{"preset", d.full.preset},
                          {"params", d.full.params},
                          {"baseline", side(d.full.baseline)},
                          {"final", side(d.full.final_side)},
                          {"fit_improved", d.full.fit_improved},
                          {"holdout_improved", d.full.holdout_improved},
                          {"sentence", d.full.sentence},
                          {"notes", d.full.notes},
                          {"runs", d.full.runs},
                          {"seconds", d.full.seconds}};
  }
  if (d.repose.done) {
    auto side = [](const ReposeSide& x) {
      const TwoSampleTest& t = x.test;
      const auto num = finite_or_null;
      return nlohmann::json{{"runs_deg", x.runs_deg}, {"mean_deg", num(t.mean_b)},
                            {"sd_deg", num(t.sd_b)},  {"minus_recorded_deg", num(t.diff)},
                            {"welch_t", num(t.t)},    {"dof", num(t.dof)},
                            {"p", num(t.p)}};
    };
    nlohmann::json conds = nlohmann::json::array();
    for (const ReposeCondition& c : d.repose.conditions) {
      nlohmann::json jc = {{"file", c.file},
                           {"cylinder_diameter_mm", c.cylinder_diameter_mm},
                           {"lift_speed_mm_s", c.lift_speed_mm_s},
                           {"seed_mass_g", c.seed_mass_g},
                           {"soil_mass_g", c.soil_mass_g},
                           {"scaled_to_preset", c.scaled},
                           {"recorded_deg", c.recorded_deg},
                           {"smallest_detectable_deg", finite_or_null(c.smallest_detectable_deg)},
                           {"baseline", side(c.baseline)}};
      if (d.repose.two_points) jc["final"] = side(c.final_side);
      conds.push_back(jc);
    }
    j["repose_check"] = {{"held_out", true},
                         {"runs_per_point", d.repose.runs_per_point},
                         {"two_points", d.repose.two_points},
                         {"conditions", conds},
                         {"sentence", d.repose.sentence},
                         {"notes", d.repose.notes},
                         {"runs", d.repose.runs},
                         {"seconds", d.repose.seconds}};
  }
  if (d.stage.done) {
    const FullStage& st = d.stage;
    auto shared = [](const ModelParams& p) {
      return nlohmann::json{{"restitution", p.restitution},
                            {"static_friction", p.static_friction},
                            {"plasticity_ratio", p.plasticity_ratio},
                            {"surface_energy", p.surface_energy},
                            {"rolling_friction", p.rolling_friction},
                            {"tangential_multiplier", p.tangential_multiplier}};
    };
    auto factors = [](const std::vector<FullIteration::SlopeShrink>& v) {
      nlohmann::json a = nlohmann::json::array();
      for (const FullIteration::SlopeShrink& x : v)
        a.push_back({{"direction", x.direction},
                     {"kind", to_string(x.kind)},
                     {"factor", finite_or_null(x.factor)}});
      return a;
    };
    nlohmann::json its = nlohmann::json::array();
    for (const FullIteration& x : st.iterations)
      its.push_back({{"centre", shared(x.centre)},
                     {"directions", x.directions},
                     {"event_slope_factor", factors(x.event_slope_factor)},
                     {"cross_terms_with", x.cross_terms_with},
                     {"chi2_full_centre", x.chi2_centre},
                     {"verdict", x.verdict},
                     {"accepted", x.accepted},
                     {"answer", shared(x.answer)},
                     {"chi2_full_answer", x.chi2_answer},
                     {"chi2_full_answer_holdout", x.chi2_answer_holdout},
                     {"chi2_surrogate_answer", x.chi2_surrogate},
                     {"refit_mechanism", x.refit_mechanism},
                     {"refit", shared(x.refit)},
                     {"chi2_full_refit", x.chi2_refit},
                     {"halfway", x.has_half ? shared(x.half) : nlohmann::json()},
                     {"chi2_full_halfway", x.chi2_half},
                     {"runs", x.runs}});
    // every scanned mechanism's curve (catalogue names); axis_scan* is the one holding the
    // first centre (the reduced baseline fit alone, at index 0, when none does)
    const FullAxisScan* chosen =
        st.scan_chosen >= 0 ? &st.scans[static_cast<std::size_t>(st.scan_chosen)] : nullptr;
    nlohmann::json scan = nlohmann::json::array();
    if (chosen)
      for (const FullScanPoint& x : chosen->points)
        scan.push_back({{"params", shared(x.params)}, {"chi2_full", x.chi2}});
    else if (!st.scans.empty())
      scan.push_back({{"params", shared(st.scans.front().points.front().params)},
                      {"chi2_full", st.scans.front().points.front().chi2}});
    nlohmann::json scans = nlohmann::json::array();
    for (const FullAxisScan& a : st.scans) {
      nlohmann::json pts = nlohmann::json::array(), curve = nlohmann::json::array();
      for (const FullScanPoint& x : a.points) {
        pts.push_back({{"params", shared(x.params)},
                       {"chi2_full", x.chi2},
                       {"profiled", x.profiled},
                       {"start", shared(x.start)},
                       {"chi2_full_start", x.chi2_start}});
        curve.push_back(x.chi2);
      }
      scans.push_back({{"mechanism", a.mechanism},
                       {"parameter", a.parameter},
                       {"profiled_parameters", a.profiled_parameters},
                       {"chi2_full", curve},
                       {"points", pts},
                       {"lowest", a.best},
                       {"stopped", a.stopped}});
    }
    nlohmann::json scatter = nullptr;
    if (st.scatter.done) {
      nlohmann::json rows = nlohmann::json::array();
      for (const ScatterCheck::Row& r : st.scatter.rows) {
        const Feature& f = d.features.features[r.feature];
        rows.push_back({{"condition", f.condition},
                        {"feature", f.name},
                        {"sd_recorded", r.sd_recorded},
                        {"dof_recorded", r.dof_recorded},
                        {"sd_runs", r.sd_runs},
                        {"p", r.p},
                        {"p_holm", r.p_holm},
                        {"factor", r.factor},
                        {"unit", f.unit}});
      }
      scatter = {{"method",
                  "one replicate's scatter (without its t factor) against the test's runs' about "
                  "their point's mean; where the runs scatter more, both variances pooled "
                  "(degree-of-freedom weights) and the feature's sigmas from the test on "
                  "multiplied by the factor; F test of the runs scattering more, Holm-corrected"},
                 {"test_points", st.scatter.points},
                 {"runs_per_point", st.scatter.beds},
                 {"dof_runs", st.scatter.dof_runs},
                 {"widened", st.scatter.widened()},
                 {"features", rows}};
    }
    nlohmann::json bed = nullptr;
    if (st.bed.done) {
      nlohmann::json ps = nlohmann::json::array();
      for (std::size_t i = 0; i < st.bed.free.size(); ++i)
        ps.push_back({{"parameter", st.bed.free[i]},
                      {"value", st.bed.value[i]},
                      {"ci95_surrogate", {st.bed.lo[i], st.bed.hi[i]}},
                      {"sandwich_scale", st.bed.scale[i]},
                      {"ci95_with_bed_effect", {st.bed.lo_bed[i], st.bed.hi_bed[i]}}});
      bed = {{"method",
              "sandwich covariance A^-1 J'SJ A^-1 of the surrogate fit: S the recordings' noise "
              "with its replicate correlation plus the covariance of the test's runs about "
              "their point's mean (the search bed's error), inflated by (t/z)^2 for its degrees "
              "of freedom; intervals widened, never narrowed"},
             {"test_points", st.bed.points},
             {"runs_per_point", st.bed.beds},
             {"dof", st.bed.dof},
             {"inflation", st.bed.inflation},
             {"features_left_out", st.bed.features_left_out},
             {"parameters", ps}};
    }
    nlohmann::json interval = nullptr;
    if (st.interval.done) {
      nlohmann::json ps = nlohmann::json::array();
      const std::size_t k = st.interval.free.size();
      for (std::size_t i = 0; i < k; ++i)
        ps.push_back({{"parameter", st.interval.free[i]},
                      {"value", st.interval.value[i]},
                      {"ci95", {st.interval.lo[i], st.interval.hi[i]}},
                      {"sandwich_scale", st.interval.scale[i]},
                      {"event_slope_factor", st.interval.slope_factor[i]},
                      {"correlation",
                       std::vector<double>(
                           st.interval.correlation.begin() + static_cast<long>(i * k),
                           st.interval.correlation.begin() + static_cast<long>((i + 1) * k))}});
      interval = {{"method",
                   "Wald intervals of the full-scenario least squares at the tested point: "
                   "Jacobian from one finite-difference step per parameter on the test's fresh "
                   "beds (event slopes shrunk towards the reduced model's by their measured "
                   "noise), sandwich covariance with the search's noise (bed_effect)"},
                  {"beds", st.interval.beds},
                  {"runs", st.interval.runs},
                  {"parameters", ps}};
    }
    nlohmann::json ridges = nlohmann::json::array();
    for (const FullRidge& rg : st.ridges) {
      nlohmann::json ps = nlohmann::json::array();
      for (std::size_t i = 0; i < rg.free.size(); ++i)
        ps.push_back({{"parameter", rg.free[i]},
                      {"direction", rg.direction[i]},
                      {"wald_ci95", {rg.wald_lo[i], rg.wald_hi[i]}},
                      {"ci95", {rg.lo[i], rg.hi[i]}}});
      ridges.push_back(
          {{"along", rg.parameter.empty() ? "least determined combination" : rg.parameter},
           {"method",
            "the full scenarios' chi2 (mean over the test's beds, the search's single-run "
            "sigmas widened by the scatter check) along "
            "the eigenvector of the naive covariance with the largest eigenvalue (a "
            "parameter's profile: its column of it), at the "
            "sandwich Wald bound and twice as far each side; 95 % segment where Delta chi2 "
            "from its lowest point <= z^2 scale^2; each parameter's interval the hull of its "
            "Wald interval and its range over the segment"},
           {"beds", rg.beds},
           {"runs", rg.runs},
           {"naive_variance", rg.naive_variance},
           {"sandwich_sd", rg.sd},
           {"sandwich_scale", rg.scale},
           {"threshold", rg.threshold},
           {"t", rg.t},
           {"chi2", rg.chi2},
           {"chi2_wald", rg.chi2_wald},
           {"segment", {rg.t_lo, rg.t_hi}},
           {"open", {rg.open_lo, rg.open_hi}},
           {"parameters", ps}});
      if (!rg.chi2_path.empty()) {
        nlohmann::json refits = nlohmann::json::array();
        for (std::size_t i = 0; i < rg.refit.size(); ++i) {
          if (rg.refit[i].empty()) continue;
          nlohmann::json values;
          for (std::size_t c = 0; c < rg.free.size(); ++c) values[rg.free[c]] = rg.refit[i][c];
          refits.push_back(
              {{"t", rg.t[i]},
               {"chi2", rg.chi2[i]},
               {"values", values},
               {"gauss_newton_points", i < rg.refit_steps.size() ? rg.refit_steps[i] : 0}});
        }
        ridges.back()["chi2_straight_path"] = rg.chi2_path;
        ridges.back()["refits"] = refits;
        ridges.back()["added_offsets"] = rg.added_offsets;
        ridges.back()["refit_runs"] = rg.refit_runs;
      }
    }
    nlohmann::json evaluated = nlohmann::json::array();
    for (const FullEvaluation& ev : st.evaluations)
      evaluated.push_back(
          {{"name", ev.name},
           {"parameters", shared(ev.params)},
           {"runs", ev.runs},
           {"chi2_full", ev.chi2},
           {"chi2_full_holdout", ev.chi2_holdout},
           {"chi2_search_sigmas", ev.chi2_search_sigmas},
           {"chi2_tested_point_search_sigmas", ev.chi2_point_search_sigmas},
           {"lr_against_tested_point", ev.lr},
           {"dof", ev.dof},
           {"p_joint", ev.p_joint},
           {"own_scatter", ev.own_scatter
                               ? nlohmann::json{{"deviance", ev.deviance_own},
                                                {"deviance_tested_point", ev.deviance_point_own},
                                                {"lr_against_tested_point", ev.lr_own},
                                                {"p_joint", ev.p_joint_own}}
                               : nlohmann::json()}});
    auto path = [](bool damped_only) {
      return damped_only ? "levenberg_marquardt" : "chord_then_levenberg_marquardt";
    };
    const FullStage::Polish& pl = st.polish;
    const nlohmann::json polish =
        pl.done ? nlohmann::json{{"baseline_start", shared(pl.base.start)},
                                 {"final_start", shared(pl.with.start)},
                                 {"chi2_baseline", {pl.base.from, pl.base.to}},
                                 {"chi2_final", {pl.with.from, pl.with.to}},
                                 {"gauss_newton_points_baseline", pl.base.taken},
                                 {"gauss_newton_points_final", pl.with.taken},
                                 {"path_baseline", path(pl.base.damped_only)},
                                 {"path_final", path(pl.with.damped_only)},
                                 {"levenberg_marquardt_points_baseline", pl.base.taken_lm},
                                 {"levenberg_marquardt_points_final", pl.with.taken_lm},
                                 {"runs", pl.runs}}
                : nlohmann::json();
    j["full_scenario_stage"] = {{"axis_scans", scans},
                                {"axis_scan_mechanism", chosen ? chosen->mechanism : ""},
                                {"axis_scan", scan},
                                {"axis_scan_centre", chosen             ? chosen->best
                                                     : st.scans.empty() ? -1
                                                                        : 0},
                                {"method",
                                 "reduced model + full-minus-reduced discrepancy, linear in the "
                                 "parameters (full-scenario finite differences), re-linearised at "
                                 "each answer while the full-scenario chi2 improves"},
                                {"iterations", its},
                                {"best_iteration", st.best + 1},
                                {"tested", st.tested},
                                {"tested_from_full_runs", st.tested_from_full_runs},
                                {"baseline", shared(st.baseline)},
                                {"final_point", shared(st.final_point)},
                                {"final_point_is_surrogate_answer", st.final_is_answer},
                                {"test_beds", st.test_beds},
                                {"chi2_full_baseline_search", st.chi2_base_search},
                                {"chi2_full_final_search", st.chi2_final_search},
                                {"polish", polish},
                                {"chi2_full_baseline", st.chi2_base},
                                {"chi2_full_baseline_holdout", st.chi2_base_holdout},
                                {"chi2_full_final", st.chi2_final},
                                {"chi2_full_final_holdout", st.chi2_final_holdout},
                                {"n_fitted", st.n_fit},
                                {"n_holdout", st.n_holdout},
                                {"lrt", st.lrt},
                                {"p", st.p},
                                {"d_aicc", st.d_aicc},
                                {"d_bic", st.d_bic},
                                {"holdout_gain", st.holdout_gain},
                                {"holdout_gain_sd", st.holdout_sd},
                                {"holdout_gain_ci95", {st.holdout_lo, st.holdout_hi}},
                                {"confirmed", st.accepted},
                                {"reasons", st.reasons},
                                {"scatter_check", scatter},
                                {"bed_effect", bed},
                                {"full_scenario_intervals", interval},
                                {"full_scenario_profiles", ridges},
                                {"evaluated", evaluated},
                                {"points", st.points},
                                {"runs", st.runs},
                                {"seconds", st.seconds}};
  }
  nlohmann::json rounds = nlohmann::json::array();
  for (const Round& r : d.rounds) {
    nlohmann::json rj;
    rj["model"] = fit_json(r.base);
    rj["phases"] = phases_json(r.phases);
    nlohmann::json cs = nlohmann::json::array();
    for (const Candidate& c : r.candidates) {
      nlohmann::json cj = {{"mechanism", c.name},
                           {"parameter", c.parameter},
                           {"unit", c.unit},
                           {"skipped", c.skipped},
                           {"z", c.z},
                           {"p", c.p},
                           {"p_holm", c.p_holm},
                           {"kappa", c.kappa},
                           {"estimate", c.estimate},
                           {"min_detectable", c.mde},
                           {"evidence_phase", c.evidence_phase},
                           {"reveal_phase", c.reveal_phase},
                           {"refitted", c.screened}};
      for (const Compensation& cp : c.compensation)
        cj["compensation"].push_back(
            {{"parameter", cp.parameter}, {"unit", cp.unit}, {"shift", cp.shift}});
      for (const KindConcealment& kc : c.by_kind)
        cj["kappa_by_experiment"].push_back({{"experiment", to_string(kc.kind)},
                                             {"kappa", finite_or_null(kc.kappa)},
                                             {"absorbed_by", kc.absorbed_by}});
      for (const auto& [phase, z] : c.phase_z) cj["z_by_phase"][phase] = z;
      cs.push_back(cj);
    }
    rj["candidates"] = cs;
    nlohmann::json rf = nlohmann::json::array();
    for (const Refit& x : r.refits)
      rf.push_back({{"mechanism", x.name},
                    {"value", x.phi},
                    {"ci95", {x.phi_lo, x.phi_hi}},
                    {"ci95_method", x.profiled ? "profile likelihood" : "Wald"},
                    {"wald_ci95", {x.wald_lo, x.wald_hi}},
                    {"lrt", x.lrt},
                    {"p_chibar2", x.p},
                    {"p_holm", x.p_holm},
                    {"d_aicc", x.d_aicc},
                    {"d_bic", x.d_bic},
                    {"holdout_gain", x.holdout_gain},
                    {"holdout_gain_sd", x.holdout_sd},
                    {"holdout_gain_ci95", {x.holdout_lo, x.holdout_hi}},
                    {"accepted", x.accepted},
                    {"reasons", x.reasons},
                    {"fit", fit_json(x.fit)}});
    rj["refits"] = rf;
    rj["accepted"] = r.accepted;
    rounds.push_back(rj);
  }
  j["rounds"] = rounds;
  nlohmann::json feats = nlohmann::json::array();
  for (std::size_t f = 0; f < d.features.features.size(); ++f) {
    const Feature& ft = d.features.features[f];
    feats.push_back({{"condition", ft.condition},
                     {"phase", ft.phase},
                     {"name", ft.name},
                     {"unit", ft.unit},
                     {"observed", ft.observed},
                     {"sigma", ft.sigma},
                     {"n_fit", ft.n_fit},
                     {"observed_holdout", ft.observed_holdout},
                     {"n_holdout", ft.n_holdout},
                     {"baseline", d.rounds.front().base.sim[f]},
                     {"final", d.final_fit.sim[f]}});
  }
  j["features"] = feats;
  j["provenance"] = {{"model", "reduced single-contact model (src/diagnosis/reduced_model.h)"},
                     {"simulations", d.features.evaluations},
                     {"seconds", d.seconds},
                     {"alpha", d.options.alpha},
                     {"alpha_screen", d.options.alpha_screen},
                     {"power", d.options.power},
                     {"starts", d.options.starts},
                     {"seed", d.options.seed},
                     {"effective_n", "number of fitted features (replicate means per phase)"},
                     {"notes", d.features.notes},
                     {"version", SEEDSIM_VERSION}};
  return j;
}

void write_report(const Diagnosis& d, const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  {
    std::ofstream out(dir / "diagnosis.json");
    out << to_json(d).dump(2) << "\n";
    if (!out) throw InputError(dir / "diagnosis.json", "cannot write");
  }
  // overlays
  std::vector<std::string> figures;
  const Round& r0 = d.rounds.front();
  for (std::size_t ci = 0; ci < d.features.conditions.size(); ++ci) {
    const Condition& c = d.features.conditions[ci];
    io::PlotSpec spec;
    spec.title = c.held_out ? c.label + " (held out)" : c.label;
    const Recording& rec = c.template_recording();
    std::vector<io::Band> bands;
    for (const PhaseStat& p : r0.phases) {
      if (p.condition != c.label) continue;
      io::Band b;
      b.lo = p.window_lo;
      b.hi = p.window_hi;
      b.label = p.phase;
      b.highlight = p.flagged;
      if (p.flagged) b.label += " (mismatch, mean " + f3(p.mean_z, 2) + " sigma)";
      bands.push_back(b);
    }
    if (c.kind == Kind::compression) {
      spec.x_label = "probe travel past first touch (mm)";
      spec.y_label = "force on the probe (N)";
      io::Series obs{"recording (trial " + std::to_string(rec.trial) + ", offset removed)",
                     {},
                     {},
                     io::Series::Style::Points};
      const std::vector<double> fo = observed_trace(c, rec);
      for (std::size_t i = 0; i < fo.size(); ++i) {
        obs.x.push_back(rec.displacement[i] * 1e3);
        obs.y.push_back(fo[i]);
      }
      spec.series.push_back(obs);
      for (int which = 0; which < 2; ++which) {
        const Fit& f = which == 0 ? r0.base : d.final_fit;
        io::Series s{
            which == 0 ? "baseline model" : "final model", {}, {}, io::Series::Style::Line};
        const std::vector<double> fs = simulate_trace(d.features, c, f.model.params);
        for (std::size_t i = 0; i < fs.size(); ++i) {
          s.x.push_back(rec.displacement[i] * 1e3);
          s.y.push_back(fs[i]);
        }
        spec.series.push_back(s);
      }
      // bands in displacement; loading and unloading overlap in x, so shade the unloading-side
      // phases (pull-off, detached) and any flagged window only
      for (const io::Band& b : bands)
        if (b.highlight || b.label.rfind("pull-off", 0) == 0 || b.label.rfind("detached", 0) == 0)
          spec.bands.push_back(b);
    } else if (c.kind == Kind::drop) {
      spec.x_label = "time after release (s)";
      spec.y_label = "height of the seed's lowest point (mm)";
      io::Series obs{
          "recording (trial " + std::to_string(rec.trial) + ")", {}, {}, io::Series::Style::Points};
      const std::vector<double> zo = observed_trace(c, rec);
      for (std::size_t i = 0; i < zo.size(); ++i) {
        obs.x.push_back(rec.time[i]);
        obs.y.push_back(zo[i] * 1e3);
      }
      spec.series.push_back(obs);
      for (int which = 0; which < 2; ++which) {
        const Fit& f = which == 0 ? r0.base : d.final_fit;
        io::Series s{
            which == 0 ? "baseline model" : "final model", {}, {}, io::Series::Style::Line};
        const std::vector<double> zs = simulate_trace(d.features, c, f.model.params);
        for (std::size_t i = 0; i < zs.size(); ++i) {
          s.x.push_back(rec.time[i]);
          s.y.push_back((zs[i] - d.features.seed.radius) * 1e3);
        }
        spec.series.push_back(s);
      }
      spec.bands = bands;
    } else {
      spec.x_label = "trial";
      spec.y_label = "slip angle (deg)";
      io::Series obs{"recording", {}, {}, io::Series::Style::Points};
      for (std::size_t i = 0; i < rec.trials.size(); ++i) {
        obs.x.push_back(rec.trials[i]);
        obs.y.push_back(rec.angle_deg[i]);
      }
      spec.series.push_back(obs);
      for (int which = 0; which < 2; ++which) {
        const Fit& f = which == 0 ? r0.base : d.final_fit;
        const double a = f.sim[c.first_feature];
        spec.series.push_back({which == 0 ? "baseline model" : "final model",
                               {0.5, rec.trials.size() + 0.5},
                               {a, a},
                               io::Series::Style::Line});
      }
    }
    const std::string name = "overlay_" + std::to_string(ci + 1) + ".png";
    std::vector<io::PlotSpec> panels = {spec};
    if (c.kind != Kind::slide) {
      // a second panel zoomed on what the full view hides: the pull-off forces, the low bounces
      io::PlotSpec zoom = spec;
      zoom.title = c.label + (c.kind == Kind::compression ? ": zoom on the pull-off"
                                                          : ": zoom on the low bounces");
      if (c.kind == Kind::compression) {
        zoom.y_range = std::make_pair(-0.03, 0.05);
      } else {
        zoom.y_range = std::make_pair(-0.5, 5.0);
      }
      panels.push_back(zoom);
    }
    io::write_plots_png(dir / name, panels, 1);
    figures.push_back(name);
  }
  for (const FullRidge& rg : d.stage.ridges) {
    // the ridge profile: the full scenarios' Delta chi^2 against the Wald quadratic
    io::PlotSpec spec;
    spec.title = rg.parameter.empty() ? "full scenarios along the least determined combination"
                                      : "full scenarios along the profile of " + rg.parameter;
    spec.x_label = "offset along it (normalised units):";
    for (std::size_t i = 0; i < rg.free.size(); ++i)
      if (std::abs(rg.direction[i]) >= 0.1)
        spec.x_label +=
            " " + rg.free[i] + (rg.direction[i] > 0 ? " +" : " ") + f3(rg.direction[i], 2);
    spec.y_label = "Delta chi2 (from the lowest point)";
    const double lowest = rg.chi2[rg.lowest];
    io::Series runs{
        "full scenarios (mean of the test beds)", {}, {}, io::Series::Style::LinePoints};
    io::Series wald{"the Wald interval's quadratic", {}, {}, io::Series::Style::Line};
    const double t0 = rg.t.front(), t1 = rg.t.back();
    for (std::size_t i = 0; i < rg.t.size(); ++i) {
      runs.x.push_back(rg.t[i]);
      runs.y.push_back(rg.chi2[i] - lowest);
    }
    const double at0 = rg.chi2[rg.tested] - lowest;
    for (int i = 0; i <= 40; ++i) {
      const double t = t0 + (t1 - t0) * i / 40.0;
      wald.x.push_back(t);
      wald.y.push_back(at0 + t * t / rg.naive_variance);
    }
    spec.series = {
        runs, wald,
        io::Series{
            "95 % threshold", {t0, t1}, {rg.threshold, rg.threshold}, io::Series::Style::Line}};
    if (!rg.chi2_path.empty()) {
      // with --profile-refit: the straight path's own points, where the refits replaced them
      io::Series path{"the straight path, before its refits", {}, {}, io::Series::Style::Points};
      for (std::size_t i = 0; i < rg.t.size() && i < rg.chi2_path.size(); ++i)
        if (!rg.refit[i].empty() && std::isfinite(rg.chi2_path[i])) {
          path.x.push_back(rg.t[i]);
          path.y.push_back(rg.chi2_path[i] - lowest);
        }
      if (!path.x.empty()) spec.series.push_back(path);
    }
    io::write_plot_png(dir / ridge_png(rg), spec);
    figures.push_back(ridge_png(rg));
  }
  if (d.repose.done) {
    // the repose recordings: each trial's angle, and each point's runs beside them
    std::vector<io::PlotSpec> panels;
    for (const ReposeCondition& c : d.repose.conditions) {
      io::PlotSpec spec;
      spec.title = "repose " + c.file + " (held out)";
      spec.x_label = "recorded trials | baseline runs | final runs";
      spec.y_label = "angle of repose (deg)";
      io::Series means{"mean of each", {}, {}, io::Series::Style::Line};
      // one group's angles, spread across [x0 - 0.25, x0 + 0.25], and its mean (the test's)
      auto strip = [&](const std::string& name, const std::vector<double>& v, double mean,
                       double x0) {
        io::Series s{name, {}, {}, io::Series::Style::Points};
        for (std::size_t i = 0; i < v.size(); ++i)
          if (std::isfinite(v[i])) {
            s.x.push_back(
                x0 + 0.5 * (static_cast<double>(i) + 0.5) / static_cast<double>(v.size()) - 0.25);
            s.y.push_back(v[i]);
          }
        if (s.x.empty()) return;
        spec.series.push_back(s);
        const double nan = std::numeric_limits<double>::quiet_NaN();
        means.x.insert(means.x.end(), {x0 - 0.3, x0 + 0.3, nan});
        means.y.insert(means.y.end(), {mean, mean, nan});
      };
      strip("recording", c.recorded_deg, c.baseline.test.mean_a, 1.0);
      strip("baseline model", c.baseline.runs_deg, c.baseline.test.mean_b, 2.0);
      if (d.repose.two_points)
        strip("final model", c.final_side.runs_deg, c.final_side.test.mean_b, 3.0);
      if (!means.x.empty()) spec.series.push_back(means);
      spec.x_range = std::make_pair(0.5, d.repose.two_points ? 3.5 : 2.5);
      panels.push_back(spec);
    }
    if (!panels.empty() && !panels.front().series.empty()) {
      io::write_plots_png(dir / "repose.png", panels, 1);
      figures.push_back("repose.png");
    }
  }
  // markdown
  std::ostringstream m;
  m << "# Diagnosis\n\n**Verdict:** " << d.verdict << "\n\n";
  if (!d.concealment.empty()) {
    m << "## Concealment\n\n";
    for (const std::string& s : d.concealment) m << "- " << s << "\n";
    m << "\n";
  }
  if (!d.tradeoffs.empty()) {
    m << "## Trade-offs between fitted parameters\n\n";
    for (const std::string& s : d.tradeoffs) m << "- " << s << "\n";
    m << "\n";
  }
  m << "## Located mismatches (baseline model)\n\n"
       "| condition | phase | window | n | chi2 / dof | p (Holm) | mean residual | |\n"
       "|---|---|---|---|---|---|---|---|\n";
  for (const PhaseStat& p : r0.phases)
    m << "| " << p.condition << " | " << p.phase << " | " << f3(p.window_lo) << " - "
      << f3(p.window_hi) << " " << p.window_unit << " | " << p.n << " | " << f3(p.chi2) << " / "
      << f3(p.dof) << " | " << f3(p.p_holm) << " | " << f3(p.mean_residual) << " " << p.unit << " ("
      << f3(p.mean_z, 2) << " sigma) | " << (p.flagged ? "**mismatch**" : "") << " |\n";
  for (std::size_t ri = 0; ri < d.rounds.size(); ++ri) {
    const Round& r = d.rounds[ri];
    m << "\n## Round " << ri + 1 << ": candidates (model with "
      << (r.base.model.on.empty() ? std::string("no mechanism") : "");
    for (std::size_t i = 0; i < r.base.model.on.size(); ++i)
      m << (i ? ", " : "") << r.base.model.on[i];
    m << " on)\n\n| mechanism | parameter | z | p (Holm) | kappa | estimate | min. detectable | "
         "evidence | compensation | concealed in |\n|---|---|---|---|---|---|---|---|---|---|\n";
    for (const Candidate& c : r.candidates) {
      if (!c.skipped.empty()) {
        m << "| " << c.name << " | " << c.parameter << " | - | - | - | - | - | " << c.skipped
          << " | | |\n";
        continue;
      }
      std::string comp, hidden;
      for (const Compensation& cp : c.compensation)
        if (std::abs(cp.shift) > 0)
          comp += cp.parameter + " " + (cp.shift > 0 ? "+" : "") + f3(cp.shift, 2) + "; ";
      for (const KindConcealment& kc : c.by_kind)
        if (kc.kappa < 0.2)
          hidden += std::string(to_string(kc.kind)) + " (kappa " + f3(kc.kappa, 2) + ", by " +
                    kc.absorbed_by + "); ";
      m << "| " << c.name << " | " << c.parameter << " | " << f3(c.z) << " | " << f3(c.p_holm)
        << " | " << f3(c.kappa, 2) << " | " << f3(c.estimate) << " " << c.unit << " | "
        << f3(c.mde, 2) << " " << c.unit << " | " << c.evidence_phase << " | " << comp << " | "
        << hidden << " |\n";
    }
    if (!r.refits.empty()) {
      m << "\n| refit | value [95 %] | 2 dlogL | p (chi-bar-square, Holm) | dAICc | dBIC | "
           "held-out gain [95 %] | accepted |\n|---|---|---|---|---|---|---|---|\n";
      for (const Refit& x : r.refits) {
        m << "| " << x.name << " | " << f3(x.phi) << " [" << f3(x.phi_lo) << ", " << f3(x.phi_hi)
          << "] | " << f3(x.lrt) << " | " << f3(x.p_holm) << " | " << f3(x.d_aicc) << " | "
          << f3(x.d_bic) << " | ";
        if (x.holdout_available)
          m << f3(x.holdout_gain) << " [" << f3(x.holdout_lo) << ", " << f3(x.holdout_hi) << "]";
        else
          m << "no held-out data";
        m << " | " << (x.accepted ? "**yes**" : "no");
        for (const std::string& why : x.reasons) m << "; " << why;
        m << " |\n";
      }
    }
  }
  const Fit& b = r0.base;
  const Fit& f = d.final_fit;
  m << "\n## Parameters before and after\n\n| parameter | baseline [95 %] | final [95 %] | shift "
       "|\n|---|---|---|---|\n";
  for (std::size_t k = 0; k < f.free.size(); ++k) {
    std::string before = "(off)";
    double bv = std::nan("");
    for (std::size_t i = 0; i < b.free.size(); ++i)
      if (b.free[i] == f.free[k]) {
        bv = b.value[i];
        before = f3(b.value[i]) + " [" + f3(b.ci_lo[i]) + ", " + f3(b.ci_hi[i]) + "]";
      }
    m << "| " << f.free[k] << " | " << before << " | " << f3(f.value[k]) << " [" << f3(f.ci_lo[k])
      << ", " << f3(f.ci_hi[k]) << "] | "
      << (std::isfinite(bv) ? f3(f.value[k] - bv) : std::string("added")) << " |\n";
  }
  m << "\nIntervals of the accepted mechanisms' parameters are profile-likelihood intervals "
       "(chi2 within 3.84 of its minimum with the other parameters refitted; they may be "
       "asymmetric and end at a range limit); the others are Wald intervals from the "
       "Gauss-Newton Fisher information in the normalised parameters (condition number "
    << f3(b.condition_number) << " before, " << f3(f.condition_number) << " after).\n";
  m << "\n## Fit before and after\n\n| | baseline | final |\n|---|---|---|\n"
    << "| fitted features: chi2 (n) | " << f3(b.chi2) << " (" << b.n_fit << ") | " << f3(f.chi2)
    << " (" << f.n_fit << ") |\n| fitted: rms residual (sigma) | "
    << f3(b.n_fit ? std::sqrt(b.chi2 / b.n_fit) : 0) << " | "
    << f3(f.n_fit ? std::sqrt(f.chi2 / f.n_fit) : 0) << " |\n"
    << "| held-out features: chi2 (n) | " << f3(b.chi2_holdout) << " (" << b.n_holdout << ") | "
    << f3(f.chi2_holdout) << " (" << f.n_holdout << ") |\n| held-out: rms residual (sigma) | "
    << f3(b.n_holdout ? std::sqrt(b.chi2_holdout / b.n_holdout) : 0) << " | "
    << f3(f.n_holdout ? std::sqrt(f.chi2_holdout / f.n_holdout) : 0) << " |\n";
  if (const std::vector<std::string> whole = held_out_labels(d.features); !whole.empty()) {
    m << "\nHeld out whole (every replicate; no fit reads them): ";
    for (std::size_t i = 0; i < whole.size(); ++i) m << (i ? ", " : "") << whole[i];
    m << "; the held-out features are theirs and those of any held-out replicates of the other "
         "conditions.\n";
  }
  if (d.full.done) {
    const FullCheck& c = d.full;
    m << "\n## Fit with the full scenarios\n\n"
      << c.sentence << "\n\n"
      << "The baseline fit and the final parameters run through the full scenarios (preset "
      << c.preset << ", parameter set " << c.params
      << ") at the recordings' conditions; the same features, the same sigmas. "
         "\"reduced\" is the reduced model's chi2 at the same parameters; \"full vs reduced\" "
         "the chi2 between the two simulations (how unfaithful the reduced model is).\n\n"
         "| kind | side | chi2 fitted (n) | chi2 held-out (n) | reduced: fitted / held-out | "
         "full vs reduced |\n|---|---|---|---|---|---|\n";
    for (int w = 0; w < 2; ++w) {
      const FullSide& s = w == 0 ? c.baseline : c.final_side;
      for (const FullKindFit& k : s.kinds)
        m << "| " << to_string(k.kind) << " | " << (w == 0 ? "baseline" : "final") << " | "
          << f3(k.chi2_fit) << " (" << k.n_fit << ") | " << f3(k.chi2_holdout) << " ("
          << k.n_holdout << ") | " << f3(k.chi2_reduced_fit) << " / " << f3(k.chi2_reduced_holdout)
          << " | " << f3(k.chi2_full_vs_reduced) << " |\n";
    }
    m << "\n";
    for (const std::string& n : c.notes) m << "- " << n << "\n";
  }
  if (d.stage.done) {
    const FullStage& st = d.stage;
    m << "\n## Full-scenario stage\n\n"
      << "The diagnosis above ran on the reduced model corrected to the full scenarios to first "
         "order (full-scenario finite differences at a centre, re-linearised at each answer); "
         "the reduced model alone said: "
      << d.uncorrected_verdict
      << "\n\n| iteration | directions | full chi2 at the centre | verdict "
      << "| full chi2 at the answer (held-out) | surrogate chi2 there | runs |\n"
      << "|---|---|---|---|---|---|---|\n";
    for (std::size_t s = 0; s < st.scans.size(); ++s) {
      const FullAxisScan& a = st.scans[s];
      const bool chosen = static_cast<int>(s) == st.scan_chosen;
      std::string prof;
      for (const std::string& n : a.profiled_parameters) prof += (prof.empty() ? "" : ", ") + n;
      m << "| axis scan (" << a.mechanism
        << (prof.empty() ? std::string(", compensation undone") : ", " + prof + " profiled")
        << (a.stopped.empty() ? std::string() : "; stopped: " + a.stopped) << ") | | | | | | |\n";
      for (std::size_t i = 0; i < a.points.size(); ++i) {
        const FullScanPoint& x = a.points[i];
        m << "| scan " << i << (chosen && static_cast<int>(i) == a.best ? " (first centre)" : "")
          << " | surface energy " << f3(x.params.surface_energy) << ", rolling friction "
          << f3(x.params.rolling_friction) << ", tangential multiplier "
          << f3(x.params.tangential_multiplier) << ", plasticity " << f3(x.params.plasticity_ratio)
          << ", friction " << f3(x.params.static_friction) << ", restitution "
          << f3(x.params.restitution)
          << (x.profiled ? " (profiled; the start fitted at " + f3(x.chi2_start) + ")"
                         : std::string())
          << " | " << f3(x.chi2) << " | | | | |\n";
      }
    }
    if (!st.scans.empty() && st.scan_chosen < 0)
      m << "| first centre: the reduced baseline fit (no scan point was lower by more than 1) "
           "| | | | | | |\n";
    for (std::size_t i = 0; i < st.iterations.size(); ++i) {
      const FullIteration& x = st.iterations[i];
      std::string dirs;
      for (const std::string& s : x.directions) dirs += (dirs.empty() ? "" : ", ") + s;
      m << "| " << i + 1 << " | " << dirs << " | " << f3(x.chi2_centre) << " | " << x.verdict
        << " | " << f3(x.chi2_answer) << " (" << f3(x.chi2_answer_holdout) << ") | "
        << f3(x.chi2_surrogate) << " | " << x.runs << " |\n";
    }
    std::string shrunk;
    for (std::size_t i = 0; i < st.iterations.size(); ++i) {
      const FullIteration& x = st.iterations[i];
      shrunk += (i ? "; " : "") + std::string("iteration ") + std::to_string(i + 1) + ":";
      for (std::size_t k = 0; k < x.event_slope_factor.size(); ++k) {
        const FullIteration::SlopeShrink& e = x.event_slope_factor[k];
        shrunk += std::string(k ? "," : "") + " " + e.direction + " (" +
                  std::string(to_string(e.kind)) + ") " +
                  (std::isfinite(e.factor) ? f3(e.factor) : std::string("each by its own"));
      }
    }
    if (!st.iterations.empty())
      m << "\nThe drops' and slides' full-minus-reduced slopes are shrunk towards the reduced "
           "model's (two full runs a step apart differ in such an event as two replicates do: "
           "noise sd sqrt(2) x one replicate's scatter / step) by one James-Stein factor per "
           "direction and experiment, 0 meaning the reduced model's slopes ("
        << shrunk << ").\n";
    std::string anchored;
    for (std::size_t i = 0; i < st.iterations.size(); ++i)
      if (!st.iterations[i].cross_terms_with.empty())
        anchored += (anchored.empty() ? "" : ", ") + std::to_string(i + 1) + " (without " +
                    st.iterations[i].cross_terms_with + ")";
    if (!anchored.empty())
      m << "\nIterations anchored at the reduced baseline fit as well, the full runs there "
           "without the mechanism on (value and slopes interpolated in its parameter between "
           "that point and the centre): "
        << anchored << ".\n";
    auto with_values = [&](const ModelParams& p) {
      return "surface energy " + f3(p.surface_energy) + ", friction " + f3(p.static_friction) +
             ", restitution " + f3(p.restitution) + ", plasticity " + f3(p.plasticity_ratio);
    };
    if (!st.tested.empty())
      m << "\nFull-scenario test of "
        << (st.tested_from_full_runs
                ? "the mechanism the full runs show (the corrected surrogate accepted none)"
                : "the accepted mechanism(s)")
        << ": the best full-scenario point with them (" << with_values(st.final_point) << "; "
        << (st.final_is_answer ? "the surrogate's answer" : "not the surrogate's answer")
        << ") against the best without them"
        << (st.test_beds > 0
                ? " (chosen on the search's single runs, chi2 " + f3(st.chi2_base_search) + " -> " +
                      f3(st.chi2_final_search) + "; tested on the mean of " +
                      std::to_string(st.test_beds) + " runs on fresh soil beds)"
                : std::string())
        << ": chi2 " << f3(st.chi2_base) << " -> " << f3(st.chi2_final) << " on " << st.n_fit
        << " features, likelihood ratio " << f3(st.lrt) << " (p " << st.p << "), dAICc "
        << f3(st.d_aicc) << ", dBIC " << f3(st.d_bic) << "; held-out " << f3(st.chi2_base_holdout)
        << " -> " << f3(st.chi2_final_holdout) << ", gain " << f3(st.holdout_gain) << " [95 % "
        << f3(st.holdout_lo) << ", " << f3(st.holdout_hi)
        << "]: " << (st.accepted ? "confirmed" : "not confirmed") << "\n";
    if (st.polish.done) {
      const FullStage::Polish& pl = st.polish;
      auto points = [](const FullStage::Polish::Point& o) {
        return std::to_string(o.taken) + " points, " + std::to_string(o.taken_lm) +
               " of them damped" + (o.damped_only ? ", damped alone" : "");
      };
      m << "\nBoth points were polished on the test's beds first (--polish: the better of two "
           "paths, chord points with one Jacobian then Levenberg-Marquardt points with a "
           "Jacobian at each, or Levenberg-Marquardt alone; chi2 with the search's sigmas on the "
           "mean of the beds): without "
        << f3(pl.base.from) << " -> " << f3(pl.base.to) << " (" << points(pl.base)
        << "; from restitution " << f3(pl.base.start.restitution) << ", friction "
        << f3(pl.base.start.static_friction) << ", plasticity "
        << f3(pl.base.start.plasticity_ratio) << "), with " << f3(pl.with.from) << " -> "
        << f3(pl.with.to) << " (" << points(pl.with) << "; from " << with_values(pl.with.start)
        << "); " << pl.runs << " runs.\n";
    }
    for (const std::string& r : st.reasons) m << "- " << r << "\n";
    if (st.scatter.done) {
      m << "\nThe recordings' replicate scatter against the test's " << st.scatter.points << " x "
        << st.scatter.beds << " runs on fresh beds (" << st.scatter.dof_runs
        << " degrees of freedom about each point's mean), " << st.scatter.rows.size()
        << " features: a replicate is such a run plus what the lab adds, so where the runs "
           "scatter more, both variances are pooled and the feature's sigmas from the test on "
           "are widened by the factor ("
        << st.scatter.widened() << " widened, " << st.scatter.flagged(0.05)
        << " with the runs' scatter above the recordings' at Holm 5 %)";
      bool any = false;
      for (const ScatterCheck::Row& r : st.scatter.rows) {
        if (!(r.factor > 1.0) && !(r.p_holm < 0.05)) continue;
        if (!any)
          m << ":\n\n| condition | feature | one replicate's SD (dof) | runs' SD | p | Holm p | "
               "factor |\n|---|---|---|---|---|---|---|\n";
        any = true;
        const Feature& ft = d.features.features[r.feature];
        m << "| " << ft.condition << " | " << ft.name << " | " << f3(r.sd_recorded) << " "
          << ft.unit << " (" << f3(r.dof_recorded) << ") | " << f3(r.sd_runs) << " " << ft.unit
          << " | " << f3(r.p) << " | " << f3(r.p_holm) << " | " << f3(r.factor) << " |\n";
      }
      if (!any) m << ".\n";
    }
    if (st.bed.done) {
      m << "\nThe search bed's effect on the surrogate's intervals: every search run shares its "
           "soil bed, an error common to all their features that each sigma's run part treats as "
           "independent. Measured from the test's "
        << st.bed.points << " x " << st.bed.beds
        << " runs on fresh beds (their deviations from each point's mean, " << st.bed.dof
        << " degrees of freedom, variance inflated by " << f3(st.bed.inflation)
        << "), with the recordings' replicate correlation, as a sandwich covariance"
        << (st.bed.features_left_out > 0
                ? " (" + std::to_string(st.bed.features_left_out) +
                      " fitted feature(s) some test run did not produce left out)"
                : std::string())
        << ":\n\n| parameter | surrogate's value | its 95 % interval | scale | with the bed's "
           "effect |\n|---|---|---|---|---|\n";
      for (std::size_t i = 0; i < st.bed.free.size(); ++i)
        m << "| " << st.bed.free[i] << " | " << f3(st.bed.value[i]) << " | [" << f3(st.bed.lo[i])
          << ", " << f3(st.bed.hi[i]) << "] | " << f3(st.bed.scale[i]) << " | ["
          << f3(st.bed.lo_bed[i]) << ", " << f3(st.bed.hi_bed[i]) << "] |\n";
    }
    if (st.interval.done) {
      m << "\nThe tested point's own intervals, from the full scenarios: one step in each "
           "fitted parameter on the same "
        << st.interval.beds
        << " fresh beds as the test (their mean slope; event slopes shrunk towards the reduced "
           "model's by their measured noise), the Wald intervals of the full-scenario least "
           "squares there with the sandwich covariance above ("
        << st.interval.runs
        << " scenario runs made for them here):\n\n| parameter | value | 95 % interval | scale | "
           "event slope factor "
           "|\n|---|---|---|---|---|\n";
      for (std::size_t i = 0; i < st.interval.free.size(); ++i)
        m << "| " << st.interval.free[i] << " | " << f3(st.interval.value[i]) << " | ["
          << f3(st.interval.lo[i]) << ", " << f3(st.interval.hi[i]) << "] | "
          << f3(st.interval.scale[i]) << " | " << f3(st.interval.slope_factor[i]) << " |\n";
    }
    for (const FullRidge& rg : st.ridges) {
      m << (rg.parameter.empty()
                ? "\nTheir profile along the least determined combination of the parameters "
                  "(the naive covariance's first eigenvector, in normalised units):"
                : "\nThe profile of " + rg.parameter +
                      " (the others at their linearised optimum for each value of it: its "
                      "column of the naive covariance, in normalised units):");
      for (std::size_t i = 0; i < rg.free.size(); ++i)
        m << (i ? ", " : " ") << rg.free[i] << " " << f3(rg.direction[i]);
      m << ". The full scenarios ran at the sandwich Wald bound and twice as far each side, on "
           "the same "
        << rg.beds << " beds (" << rg.runs
        << " runs made here); a Wald interval assumes the quadratic of the last column. 95 % "
           "threshold: Delta chi2 <= "
        << f3(rg.threshold) << " (sandwich scale " << f3(rg.scale) << "), see " << ridge_png(rg)
        << ".\n\n| offset | chi2 | Delta chi2 | Wald's quadratic |\n"
           "|---|---|---|---|\n";
      const double lowest = rg.chi2[rg.lowest];
      for (std::size_t i = 0; i < rg.t.size(); ++i)
        m << "| " << f3(rg.t[i]) << " | " << f3(rg.chi2[i]) << " | " << f3(rg.chi2[i] - lowest)
          << " | " << f3(rg.chi2_wald[i] - lowest) << " |\n";
      if (!rg.chi2_path.empty()) {
        m << "\nRefitted where the segment ended (the others by Gauss-Newton points from one "
             "step each there, a point that fit worse, or gained little while outside, also "
             "tried halved; "
          << rg.refit_runs << " runs made here";
        if (rg.added_offsets > 0)
          m << "; " << rg.added_offsets
            << " offset(s) added beyond an end the refit brought inside, each started from the "
               "better of the path's point and the last refit moved along the path";
        m << "); the table's chi2 is the better of the straight path and the refit:\n\n";
        bool any = false;
        for (std::size_t i = 0; i < rg.t.size(); ++i) {
          if (rg.refit[i].empty()) continue;
          any = true;
          const int gn = i < rg.refit_steps.size() ? rg.refit_steps[i] : 0;
          m << "- offset " << f3(rg.t[i]) << ": straight path " << f3(rg.chi2_path[i]) << ", refit "
            << f3(rg.chi2[i]) << " (" << gn << " Gauss-Newton point" << (gn == 1 ? "" : "s")
            << ") at";
          for (std::size_t c = 0; c < rg.free.size(); ++c)
            m << (c ? ", " : " ") << rg.free[c] << " " << f3(rg.refit[i][c]);
          m << "\n";
        }
        if (!any) m << "- no refit fitted better than the straight path\n";
      }
      m << "\nThe 95 % segment: [" << (rg.open_lo ? "<= " : "") << f3(rg.t_lo) << ", "
        << (rg.open_hi ? ">= " : "") << f3(rg.t_hi)
        << "]; each parameter's interval is the hull of its Wald interval and its range over "
           "the segment:\n\n| parameter | Wald 95 % | along the profile |\n|---|---|---|\n";
      for (std::size_t i = 0; i < rg.free.size(); ++i)
        m << "| " << rg.free[i] << " | [" << f3(rg.wald_lo[i]) << ", " << f3(rg.wald_hi[i])
          << "] | [" << f3(rg.lo[i]) << ", " << f3(rg.hi[i]) << "] |\n";
    }
    if (!st.evaluations.empty()) {
      m << "\nParameter sets given with --evaluate, on the same beds (no fit reads them):\n\n"
           "| parameter set | chi2 fitted | held-out | likelihood ratio against the tested point "
           "(p, dof) | with each point's own scatter: deviance (the tested point's), likelihood "
           "ratio (p) | chi2 with the search's sigmas (the tested point's) |\n"
           "|---|---|---|---|---|---|\n";
      for (const FullEvaluation& ev : st.evaluations)
        m << "| " << ev.name << " | " << f3(ev.chi2) << " | " << f3(ev.chi2_holdout) << " | "
          << f3(ev.lr) << " (" << f3(ev.p_joint) << ", " << ev.dof << ") | "
          << (ev.own_scatter ? f3(ev.deviance_own) + " (" + f3(ev.deviance_point_own) + "), " +
                                   f3(ev.lr_own) + " (" + f3(ev.p_joint_own) + ")"
                             : std::string("n/a"))
          << " | " << f3(ev.chi2_search_sigmas) << " (" << f3(ev.chi2_point_search_sigmas)
          << ") |\n";
      m << "| the tested point | " << f3(st.chi2_final) << " | " << f3(st.chi2_final_holdout)
        << " | | | |\n| the best point without | " << f3(st.chi2_base) << " | "
        << f3(st.chi2_base_holdout) << " | | | |\n";
      m << "\nThe deviance is -2 log L: chi2 with each point's sigmas widened by its own runs' "
           "scatter where it exceeds the recordings' (the scatter of a feature can depend on "
           "the parameters), plus log factor^2 for each widened sigma.\n";
    }
    m << "\n" << st.runs << " full-scenario runs, " << f3(st.seconds) << " s.\n";
  }
  if (d.repose.done) {
    const ReposeCheck& c = d.repose;
    m << "\n## Repose (held out)\n\n"
      << c.sentence << "\n\n"
      << "No fit uses the repose recordings (the reduced model has no pile): the repose scenario "
         "runs at each recording's conditions, "
      << c.runs_per_point
      << " fills of the cylinder per point, and Welch's t-test compares the runs' angles with "
         "the recorded trials.\n\n| recording | recorded (deg) | point | runs (deg) | minus "
         "recorded (deg) | t | p |\n|---|---|---|---|---|---|---|\n";
    for (const ReposeCondition& rc : c.conditions) {
      for (int w = 0; w < (c.two_points ? 2 : 1); ++w) {
        const ReposeSide& x = w == 0 ? rc.baseline : rc.final_side;
        std::string runs;
        for (const double a : x.runs_deg) runs += (runs.empty() ? "" : ", ") + f3(a, 3);
        m << "| " << rc.file << (rc.scaled ? " (scaled)" : "") << " | " << f3(x.test.mean_a, 3)
          << " +- " << f3(x.test.sd_a, 2) << " (" << x.test.n_a << ") | "
          << (w == 0 ? "baseline" : "final") << " | " << runs << " | " << f3(x.test.diff, 2)
          << " | " << f3(x.test.t, 2) << " | " << f3(x.test.p, 3) << " |\n";
      }
    }
    m << "\n";
    for (const std::string& n : c.notes) m << "- " << n << "\n";
  }
  m << "\n## Figures\n\n";
  for (const std::string& fig : figures) m << "![" << fig << "](" << fig << ")\n\n";
  m << "## Provenance\n\n- model: the reduced single-contact model ("
    << (d.full.done ? "checked with " + std::to_string(d.full.runs) + " full-scenario runs, " +
                          f3(d.full.seconds) + " s"
                    : std::string("not checked with the full scenarios: diagnose --full"))
    << ")\n- simulations: " << d.features.evaluations << ", " << f3(d.seconds)
    << " s\n- thresholds: alpha " << d.options.alpha << " (likelihood-ratio, Holm), screening "
    << d.options.alpha_screen << ", power " << d.options.power
    << ", AICc -4 or BIC -6, held-out gain > 0 at 95 %\n- effective n: the "
       "number of fitted features (replicate means per phase)\n- optimiser: NLopt BOBYQA, "
    << d.options.starts << " starts, seed " << d.options.seed << "\n";
  for (const std::string& n : d.features.notes) m << "- " << n << "\n";
  std::ofstream out(dir / "diagnosis.md");
  out << m.str();
  if (!out) throw InputError(dir / "diagnosis.md", "cannot write");
}

}  // namespace seedsim::diag
