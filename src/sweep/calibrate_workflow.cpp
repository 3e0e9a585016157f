#include "sweep/calibrate_workflow.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "calibration/design_csv.h"
#include "calibration/model.h"
#include "calibration/optimise.h"
#include "calibration/plots.h"
#include "calibration/report.h"
#include "sweep/runner.h"
#include "sweep/scenarios.h"

namespace seedsim::sweep {

using calibration::Design;
using calibration::Factor;
using calibration::LinearModelFit;
using calibration::ModelSpec;

std::vector<Factor> paper_factors() {
  return {{"seed_soil.restitution", "-", 0.2, 0.7},
          {"seed_soil.static_friction", "-", 0.05, 0.2},
          {"seed_soil.rolling_friction", "-", 0.01, 0.1},
          {"seed_soil.surface_energy", "J/m^2", 1.0, 5.0},
          {"seed_soil.plasticity_ratio", "-", 0.4, 0.7},
          {"seed_soil.tensile_exponent", "-", 1.0, 4.0},
          {"seed_soil.tangential_multiplier", "-", 0.5, 0.9}};
}

std::optional<double> paper_target(int moisture_percent) {
  // Table 2 means, recomputed from its six trials (see src/calibration/README.md).
  if (moisture_percent == 15) return 33.70;
  if (moisture_percent == 20) return 36.05;
  if (moisture_percent == 25) return 34.04;
  return std::nullopt;
}

namespace {

std::string fmt(double v, int digits = 4) {
  if (std::isnan(v)) return "n/a";
  char b[64];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}

struct Stage {
  SweepFile file;
  std::size_t failed = 0;
};

class Workflow {
 public:
  Workflow(const CalibrateOptions& o, MpiSession& mpi) : o_(o), mpi_(mpi) {
    const std::size_t local =
        o.jobs > 0 ? o.jobs
                   : (mpi.active() ? 1 : std::max(1u, std::thread::hardware_concurrency()));
    exec_ = mpi.executor(local);
  }

  ScenarioSpec scenario(const std::string& name, const std::string& preset,
                        const std::vector<std::string>& sets, const std::string& seed_key) const {
    ScenarioSpec s;
    s.name = name;
    s.exe = scenario_executable(name);
    s.preset = preset;
    s.params = o_.params;
    s.contacts = o_.contacts;
    s.sets = sets;
    s.cache_dir = o_.cache_dir;
    s.seed_key = seed_key == "auto" ? default_seed_key(name) : seed_key == "none" ? "" : seed_key;
    return s;
  }

  // Runs (or resumes) one stage's sweep.
  SweepFile run(const std::string& tag, SweepSpec spec) {
    SweepFile f = SweepFile::open(o_.out / (tag + ".h5"), spec);
    RunOptions ro;
    ro.work_dir = o_.out / (tag + ".runs");
    ro.keep_run_dirs = o_.keep_runs;
    ro.progress = !o_.quiet;
    ro.threads_per_run = o_.threads;
    ro.label = "calibrate " + tag;
    run_sweep(f, *exec_, ro);
    return f;
  }

  // A sweep over a design's real factors.
  SweepSpec design_spec(const Design& d, const std::vector<std::string>& fixed) const {
    SweepSpec s;
    s.scenario = scenario(o_.scenario, o_.preset, fixed, o_.seed_key);
    s.replicates = o_.replicates;
    s.base_seed = o_.seed;
    s.label = d.kind();
    const auto real = d.real_factors();
    const Eigen::MatrixXd a = d.actual();
    s.points.resize(a.rows(), static_cast<Eigen::Index>(real.size()));
    for (std::size_t j = 0; j < real.size(); ++j) {
      s.factor_keys.push_back(d.factors()[real[j]].name);
      s.points.col(static_cast<Eigen::Index>(j)) = a.col(static_cast<Eigen::Index>(real[j]));
    }
    return s;
  }

  // The design with the sweep's per-point means as its response column.
  void fill(Design& d, const SweepFile& f, const std::string& response) const {
    const auto m = f.point_means(response);
    calibration::Response r{response, "deg", Eigen::VectorXd(static_cast<Eigen::Index>(m.size()))};
    for (std::size_t i = 0; i < m.size(); ++i) r.values(static_cast<Eigen::Index>(i)) = m[i];
    d.set_response(r);
  }

  void say(const std::string& s) const {
    if (!o_.quiet) std::fprintf(stderr, "calibrate: %s\n", s.c_str());
  }

  std::string failures(const SweepFile& f) const {
    std::string t;
    for (std::size_t i = 0; i < f.results().size(); ++i)
      if (f.results()[i].status == Status::failed)
        t += "- run " + std::to_string(i) + ": `" + f.results()[i].error.substr(0, 300) + "`\n";
    return t;
  }

  int go();

 private:
  const CalibrateOptions& o_;
  MpiSession& mpi_;
  std::unique_ptr<Executor> exec_;
};

// A number, or null when it is not finite (JSON has no NaN).
nlohmann::ordered_json jnum(double v) {
  return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json();
}

std::string md_escape_block(const std::string& s) {
  return "```\n" + s + "```\n";
}

int Workflow::go() {
  std::filesystem::create_directories(o_.out);
  std::ostringstream md;
  nlohmann::ordered_json js;
  md << "# Calibration report: " << o_.scenario << " (" << o_.preset << ")\n\n";
  md << "Target: `" << o_.response << "` = " << o_.target << " deg"
     << " (" << o_.target_note << "). Scenario `" << o_.scenario << "`, preset `" << o_.preset
     << "`" << (o_.params.empty() ? "" : ", parameter set `" + o_.params + "`")
     << (o_.contacts.empty() ? "" : ", contacts `" + o_.contacts + "`") << "; " << o_.replicates
     << " run(s) per design point (seeds from " << o_.seed << ").\n\n";
  if (!o_.sets.empty()) {
    md << "Fixed overrides:";
    for (const auto& s : o_.sets) md << " `" << s << "`";
    md << "\n\n";
  }
  js["scenario"] = o_.scenario;
  js["preset"] = o_.preset;
  js["response"] = o_.response;
  js["target"] = o_.target;

  // ---- 1. screening ------------------------------------------------------------------------
  std::vector<Factor> kept;
  std::string screening_note;
  md << "## 1. Screening\n\n";
  if (o_.screening == "none") {
    kept = o_.factors;
    md << "No screening (`--screening none`): the composite design uses the " << kept.size()
       << " factors given.\n\n";
  } else {
    const std::size_t n = o_.screening == "pb20" ? 20 : o_.screening == "pb24" ? 24 : 12;
    Design pb = calibration::plackett_burman(n, o_.factors, o_.screening_centre);
    say("stage 1/4: screening, Plackett-Burman " + std::to_string(n) + " runs + " +
        std::to_string(o_.screening_centre) + " centre, " + std::to_string(o_.factors.size()) +
        " factors");
    const SweepFile f = run("screening", design_spec(pb, o_.sets));
    fill(pb, f, o_.response);
    calibration::write_design_csv(pb, o_.out / "screening.csv");
    const auto real = pb.real_factors();
    const LinearModelFit fit(pb, o_.response,
                             ModelSpec::make(pb.factor_count(), real, ModelSpec::Order::linear));
    calibration::plot_pareto(fit, o_.out / "screening_pareto.png", o_.alpha,
                             "Plackett-Burman screening: " + o_.response);
    // Rank the real factors by |t| of their main effect.
    struct Rank {
      std::size_t factor;
      double t, p;
    };
    std::vector<Rank> ranks;
    for (std::size_t i = 0; i < fit.spec().size(); ++i) {
      const auto& term = fit.spec().terms()[i];
      if (term.is_intercept()) continue;
      for (std::size_t j = 0; j < term.powers.size(); ++j)
        if (term.powers[j] == 1)
          ranks.push_back({j, std::abs(fit.coefficients()[i].t), fit.coefficients()[i].p});
    }
    std::sort(ranks.begin(), ranks.end(), [](const Rank& a, const Rank& b) { return a.t > b.t; });
    std::size_t significant = 0;
    for (const Rank& r : ranks) significant += r.p < o_.alpha ? 1 : 0;
    std::size_t take = std::clamp(significant, o_.min_factors, o_.max_factors);
    take = std::min(take, ranks.size());
    for (std::size_t i = 0; i < take; ++i) kept.push_back(pb.factors()[ranks[i].factor]);
    if (take > significant)
      screening_note =
          std::to_string(significant) + " factor(s) significant at alpha = " + fmt(o_.alpha) +
          "; the next largest |t| taken to reach " + std::to_string(take) + " (--min-factors).";
    else if (take < significant)
      screening_note = std::to_string(significant) + " factors significant; the " +
                       std::to_string(take) + " with the largest |t| kept (--max-factors).";
    else
      screening_note = std::to_string(significant) +
                       " factor(s) significant at alpha = " + fmt(o_.alpha) + ", all kept.";
    md << "Plackett–Burman design, " << n << " runs + " << o_.screening_centre
       << " centre point(s), " << o_.factors.size() << " factors and " << n - 1 - o_.factors.size()
       << " dummy columns (`screening.csv`, `screening.h5`). " << f.count(Status::failed)
       << " run(s) failed.\n\n";
    md << "| factor | low | high | t | p | kept |\n|---|---|---|---|---|---|\n";
    for (const Rank& r : ranks) {
      const Factor& fa = pb.factors()[r.factor];
      const bool k =
          std::any_of(kept.begin(), kept.end(), [&](const Factor& x) { return x.name == fa.name; });
      md << "| `" << fa.name << "` | " << fa.low << " | " << fa.high << " | " << fmt(r.t) << " | "
         << fmt(r.p, 3) << " | " << (k ? "**yes**" : "no") << " |\n";
    }
    md << "\n" << screening_note << "\n\n![Pareto chart, screening](screening_pareto.png)\n\n";
    md << md_escape_block(calibration::anova_text(fit)) << "\n";
    if (f.count(Status::failed) > 0) md << "Failed runs:\n\n" << failures(f) << "\n";
    js["screening"] = {{"runs", f.results().size()},
                       {"failed", f.count(Status::failed)},
                       {"note", screening_note},
                       {"fit", calibration::fit_json(fit)}};
  }
  nlohmann::ordered_json kept_j = nlohmann::ordered_json::array();
  for (const auto& k : kept) kept_j.push_back(k.name);
  js["composite_factors"] = kept_j;

  // ---- 2. composite design -------------------------------------------------------------------
  std::vector<std::string> fixed = o_.sets;
  std::vector<std::string> held;
  for (const Factor& f : o_.factors) {
    const bool k =
        std::any_of(kept.begin(), kept.end(), [&](const Factor& x) { return x.name == f.name; });
    // The midpoint to 12 digits: 0.45, not 0.44999999999999996 (the same value to a user).
    if (!k) held.push_back(f.name + "=" + format_value(std::stod(fmt(0.5 * (f.low + f.high), 12))));
  }
  fixed.insert(fixed.end(), held.begin(), held.end());
  // One factor has no composite design: five equally spaced levels over its range (coded
  // -1 .. 1) and the centre points, enough for the quadratic and its lack of fit.
  Design ccd = [&] {
    if (kept.size() > 1) return calibration::central_composite(kept, o_.ccd_type, o_.ccd_centre);
    const std::size_t extra = o_.ccd_centre > 0 ? o_.ccd_centre - 1 : 0;
    Eigen::MatrixXd c(static_cast<Eigen::Index>(5 + extra), 1);
    std::vector<calibration::PointType> types;
    for (int i = 0; i < 5; ++i) {
      c(i, 0) = -1.0 + 0.5 * i;
      types.push_back(i == 2 ? calibration::PointType::centre : calibration::PointType::edge);
    }
    for (std::size_t i = 0; i < extra; ++i) {
      c(static_cast<Eigen::Index>(5 + i), 0) = 0.0;
      types.push_back(calibration::PointType::centre);
    }
    return Design("levels_5", kept, c, types);
  }();
  say("stage 2/4: central composite (" + std::string(calibration::to_string(o_.ccd_type)) + "), " +
      std::to_string(ccd.run_count()) + " runs on " + std::to_string(kept.size()) + " factors");
  const SweepFile cf = run("ccd", design_spec(ccd, fixed));
  fill(ccd, cf, o_.response);
  calibration::write_design_csv(ccd, o_.out / "ccd.csv");
  md << "## 2. Central composite design\n\n"
     << (kept.size() > 1 ? std::string(calibration::to_string(o_.ccd_type)) + " composite design"
                         : std::string("one factor: five levels over its range"))
     << ", " << ccd.run_count() << " runs (" << o_.ccd_centre << " centre points) on";
  for (const auto& k : kept) md << " `" << k.name << "` [" << k.low << ", " << k.high << "]";
  md << " (`ccd.csv`, `ccd.h5`). " << cf.count(Status::failed) << " run(s) failed.";
  if (!held.empty()) {
    md << " The other factors are held at the centre of their screening range:";
    for (const auto& h : held) md << " `" << h << "`";
    md << ".";
  }
  md << "\n\n";
  if (cf.count(Status::failed) > 0) md << "Failed runs:\n\n" << failures(cf) << "\n";

  std::vector<std::size_t> all(kept.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
  std::optional<LinearModelFit> fit;
  try {
    fit.emplace(ccd, o_.response, ModelSpec::make(kept.size(), all, ModelSpec::Order::quadratic));
  } catch (const std::exception& e) {
    md << "The quadratic model cannot be fitted: " << e.what() << "\n";
    calibration::write_design_csv(ccd, o_.out / "ccd.csv");
    std::ofstream(o_.out / "report.md") << md.str();
    say(std::string("the composite design could not be fitted: ") + e.what());
    return 3;
  }
  calibration::plot_pareto(*fit, o_.out / "ccd_pareto.png", o_.alpha,
                           "Central composite: " + o_.response);
  md << "## 3. Response surface\n\n"
     << md_escape_block(calibration::anova_text(*fit))
     << "\n![Pareto chart, composite design](ccd_pareto.png)\n\n";
  js["composite"] = {{"runs", cf.results().size()},
                     {"failed", cf.count(Status::failed)},
                     {"fit", calibration::fit_json(*fit)}};

  // ---- 4. optimisation -----------------------------------------------------------------------
  say("stage 3/4: response surface and the parameter sets that give " + fmt(o_.target) + " deg");
  const calibration::Region region = calibration::design_region(*fit);
  const calibration::TargetFamily fam = calibration::target_family(*fit, o_.target, region);
  md << "## 4. Optimisation to the target\n\n";
  if (fam.points.empty()) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (Eigen::Index i = 0; i < fit->observed().size(); ++i) {
      lo = std::min(lo, fit->observed()(i));
      hi = std::max(hi, fit->observed()(i));
    }
    md << "The fitted surface does not reach " << o_.target
       << " deg inside the design region (simulated responses " << fmt(lo) << " .. " << fmt(hi)
       << " deg, residual sd " << fmt(fit->residual_std()) << " deg, R^2 "
       << fmt(fit->r_squared(), 3) << "): ";
    if (o_.target >= lo && o_.target <= hi)
      md << "the runs scatter around the target without a trend the surface can follow; more "
            "replicates (-r), a larger preset or other factors are needed.\n";
    else
      md << "widen the factor ranges or check the target.\n";
    std::ofstream(o_.out / "report.md") << md.str();
    js["reached"] = false;
    std::ofstream(o_.out / "calibration.json") << js.dump(2) << "\n";
    say("the target is not reached inside the design region; see " +
        (o_.out / "report.md").string());
    return 2;
  }
  const calibration::Selection sel =
      calibration::select_on_family(*fit, fam, region, calibration::centre_distance_score(*fit));
  {
    std::ofstream fc(o_.out / "family.csv");
    for (std::size_t j = 0; j < kept.size(); ++j) fc << (j ? "," : "") << kept[j].name;
    fc << ",predicted\n";
    for (const auto& p : fam.points) {
      for (std::size_t j = 0; j < kept.size(); ++j)
        fc << (j ? "," : "") << format_value(p.actual(static_cast<Eigen::Index>(j)));
      fc << "," << format_value(p.predicted) << "\n";
    }
  }
  md << md_escape_block(calibration::family_text(*fit, fam, sel, "distance to the design centre"))
     << "\n";
  if (kept.size() > 1)
    md << "One angle does not identify " << kept.size()
       << " parameters: the whole family above (`family.csv`) reproduces the target on the "
          "fitted surface; the member closest to the design centre (coded distance) is chosen "
          "and validated below.\n\n";
  std::vector<std::string> figs;
  for (std::size_t a = 0; a < kept.size(); ++a)
    for (std::size_t b = a + 1; b < kept.size(); ++b) {
      calibration::ContourOptions co;
      co.x_factor = a;
      co.y_factor = b;
      co.hold = sel.point.coded;
      co.target = o_.target;
      co.selected = sel.point.coded;
      co.title = o_.response + " (other factors at the chosen set)";
      const std::string png = "contour_" + std::to_string(a) + "_" + std::to_string(b) + ".png";
      calibration::plot_contour(*fit, o_.out / png, co);
      figs.push_back(png);
      md << "![contour " << kept[a].name << " / " << kept[b].name << "](" << png << ")\n";
    }
  md << "\n";
  nlohmann::ordered_json chosen;
  std::vector<std::string> chosen_sets = held;
  for (std::size_t j = 0; j < kept.size(); ++j) {
    const double v = sel.point.actual(static_cast<Eigen::Index>(j));
    chosen[kept[j].name] = v;
    chosen_sets.push_back(kept[j].name + "=" + format_value(v));
  }
  js["reached"] = true;
  js["chosen"] = chosen;
  js["chosen_predicted"] = sel.point.predicted;
  js["family_size"] = fam.points.size();

  // ---- 5. validation -----------------------------------------------------------------------
  say("stage 4/4: validation at the chosen set");
  md << "## 5. Validation at the chosen set\n\nOverrides:";
  for (const auto& s : chosen_sets) md << " `" << s << "`";
  md << "\n\n| experiment | simulated | target / measured | error |\n|---|---|---|---|\n";
  {
    SweepSpec v;
    std::vector<std::string> sets = o_.sets;
    sets.insert(sets.end(), chosen_sets.begin(), chosen_sets.end());
    v.scenario = scenario(o_.scenario, o_.preset, sets, o_.seed_key);
    v.replicates = v.scenario.seed_key.empty() ? 1 : o_.validation_replicates;
    v.base_seed = o_.seed + 100000;  // draws not used by the designs
    v.label = "validation";
    v.points.resize(1, 0);
    const SweepFile f = run("validation", v);
    const auto vals = f.response(o_.response);
    double m = 0, ss = 0;
    int n = 0;
    for (double x : vals)
      if (!std::isnan(x)) {
        m += x;
        ++n;
      }
    m = n > 0 ? m / n : std::numeric_limits<double>::quiet_NaN();
    for (double x : vals)
      if (!std::isnan(x)) ss += (x - m) * (x - m);
    const double sd = n > 1 ? std::sqrt(ss / (n - 1)) : 0.0;
    md << "| " << o_.scenario << " `" << o_.response << "` (" << n << " run(s), sd " << fmt(sd)
       << ") | " << fmt(m) << " deg | " << fmt(o_.target) << " deg | " << fmt(m - o_.target)
       << " deg (" << fmt(100.0 * (m - o_.target) / o_.target, 3) << " %) |\n";
    js["validation"] = {{"runs", n}, {"mean", jnum(m)}, {"sd", sd}, {"error", jnum(m - o_.target)}};
    if (f.count(Status::failed) > 0) md << "\nFailed validation runs:\n\n" << failures(f) << "\n";
  }
  if (o_.slide) {
    SweepSpec v;
    std::vector<std::string> sets = o_.slide_sets;
    sets.insert(sets.end(), chosen_sets.begin(), chosen_sets.end());
    v.scenario = scenario(o_.slide_scenario, o_.slide_preset, sets, "auto");
    v.replicates = 1;
    v.base_seed = o_.seed + 200000;
    v.label = "slide validation";
    v.points.resize(1, 0);
    const SweepFile f = run("slide", v);
    const double s = f.response(o_.slide_response)[0];
    std::string err = "n/a (no measured slip angle given: --slide-measured)";
    nlohmann::ordered_json sj = {{"simulated", jnum(s)}};
    if (o_.slide_measured) {
      const double rel = 100.0 * std::abs(s - *o_.slide_measured) / *o_.slide_measured;
      err = fmt(rel, 3) + " % relative";
      sj["measured"] = *o_.slide_measured;
      sj["relative_error_percent"] = jnum(rel);
    }
    md << "| " << o_.slide_scenario << " `" << o_.slide_response << "` | " << fmt(s) << " deg | "
       << (o_.slide_measured ? fmt(*o_.slide_measured) + " deg" : "–") << " | " << err << " |\n";
    js["slide"] = sj;
    if (f.count(Status::failed) > 0) md << "\nFailed slide run:\n\n" << failures(f) << "\n";
  }
  md << "\nThe paper's slide validation (section 3.3) reports relative errors of 4.3 %, 0.8 % "
        "and 5.4 % at 15, 20 and 25 % moisture; its measured slip angles are only drawn "
        "(Figure 13), so give yours with `--slide-measured`.\n\n";
  md << "## Files\n\n`screening.h5`, `ccd.h5`, `validation.h5`, `slide.h5`: the sweeps (`sweep "
        "--show FILE`); `screening.csv`, `ccd.csv`: the designs with their responses (`analyze "
        "FILE`); `family.csv`: the parameter sets on the target; `calibration.json`: the "
        "numbers of this report.\n";
  std::ofstream(o_.out / "report.md") << md.str();
  std::ofstream(o_.out / "calibration.json") << js.dump(2) << "\n";
  say("report: " + (o_.out / "report.md").string());
  return 0;
}

}  // namespace

int run_calibration(const CalibrateOptions& o, MpiSession& mpi) {
  if (o.factors.empty()) throw std::invalid_argument("calibrate: no factors");
  if (o.screening != "none" && o.screening != "pb12" && o.screening != "pb20" &&
      o.screening != "pb24")
    throw std::invalid_argument("--screening '" + o.screening + "': pb12, pb20, pb24 or none");
  if (o.min_factors < 1 || o.min_factors > o.max_factors)
    throw std::invalid_argument("--min-factors must be >= 1 and <= --max-factors");
  Workflow w(o, mpi);
  return w.go();
}

}  // namespace seedsim::sweep
