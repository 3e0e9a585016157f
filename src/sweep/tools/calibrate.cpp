// calibrate: the paper's calibration workflow on the simulator (sweep/calibrate_workflow.h):
// Plackett-Burman screening, central composite design on the significant factors, response
// surface, the parameter sets that reproduce a target angle of repose, validation runs and the
// inclined slide, a Markdown report with PNG figures. Resumable; runs under mpirun.
#include <CLI/CLI.hpp>
#include <cstdio>

#include "calibration/design.h"
#include "calibration/tools/tool_common.h"
#include "sweep/calibrate_workflow.h"

using namespace seedsim;

int main(int argc, char** argv) {
  try {
    sweep::MpiSession mpi(argc, argv);
    if (mpi.is_worker()) return mpi.serve();
    CLI::App app{
        "calibrate - screening (Plackett-Burman), central composite design, response surface,\n"
        "optimisation to a target angle of repose, validation (the scenario again and the\n"
        "inclined slide) and a Markdown report, all run on the simulator. Every stage is a\n"
        "resumable sweep in --out; rerun the same command after an interruption.\n"
        "Example: calibrate --moisture 20 --out out/cal20 -j 2"};
    sweep::CalibrateOptions o;
    std::optional<double> target;
    std::optional<int> moisture;
    std::vector<std::string> factor_specs;
    std::string ccd_type = "inscribed";
    app.add_option("--scenario", o.scenario, "scenario measured against the target")
        ->capture_default_str();
    app.add_option("--preset", o.preset, "its --preset")->capture_default_str();
    app.add_option("--params", o.params,
                   "its --params (default: soil_<moisture> with --moisture, else the preset's)");
    app.add_option("--contacts", o.contacts, "its --contacts");
    app.add_option("--set", o.sets, "fixed override of every run of the scenario, key=value");
    app.add_option("--seed-key", o.seed_key,
                   "config key taking each run's seed (auto | none | KEY)")
        ->capture_default_str();
    app.add_option("--cache-dir", o.cache_dir, "the scenarios' --cache-dir");
    app.add_option("--response", o.response, "summary key to calibrate")->capture_default_str();
    app.add_option("--target", target, "target response (deg)");
    app.add_option("--moisture", moisture,
                   "15 | 20 | 25: the paper's measured angle (Table 2: 33.70, 36.05, 34.04 deg) "
                   "and parameter set soil_<moisture>");
    app.add_option("-f,--factor", factor_specs,
                   "candidate factor key:unit:low:high, repeatable (default: the paper's seven "
                   "seed_soil factors of Table 3)");
    app.add_option("--screening", o.screening, "pb12 | pb20 | pb24 | none")->capture_default_str();
    app.add_option("--screening-centre", o.screening_centre, "centre points of the screening")
        ->capture_default_str();
    app.add_option("--alpha", o.alpha, "significance level of the screening")
        ->capture_default_str();
    app.add_option("--min-factors", o.min_factors, "composite design on at least this many")
        ->capture_default_str();
    app.add_option("--max-factors", o.max_factors, "and at most this many factors")
        ->capture_default_str();
    app.add_option("--ccd", ccd_type, "inscribed | circumscribed | face-centred")
        ->capture_default_str();
    app.add_option("--ccd-centre", o.ccd_centre, "centre points of the composite design")
        ->capture_default_str();
    app.add_option("-r,--replicates", o.replicates, "runs per design point (distinct seeds)")
        ->capture_default_str();
    app.add_option("--seed", o.seed, "seed of the first run")->capture_default_str();
    app.add_option("--validation-replicates", o.validation_replicates,
                   "runs of the scenario at the chosen set")
        ->capture_default_str();
    app.add_option("--slide-scenario", o.slide_scenario, "the validation experiment")
        ->capture_default_str();
    app.add_option("--slide-preset", o.slide_preset, "its --preset")->capture_default_str();
    app.add_option("--slide-response", o.slide_response, "its summary key")->capture_default_str();
    app.add_option("--slide-set", o.slide_sets, "fixed override of the slide run, key=value");
    app.add_option("--slide-measured", o.slide_measured,
                   "measured slip angle (deg): the report gives the relative error");
    bool no_slide = false;
    app.add_flag("--no-slide", no_slide, "skip the slide validation");
    app.add_option("-o,--out", o.out, "output directory")->capture_default_str();
    app.add_option("-j,--jobs", o.jobs, "parallel runs here (default: all cores; 1 under mpirun)");
    app.add_option("--threads", o.threads, "OpenMP threads per run")->capture_default_str();
    app.add_flag("--keep-runs", o.keep_runs, "keep every run's directory");
    app.add_flag("-q,--quiet", o.quiet, "no progress");
    CLI11_PARSE(app, argc, argv);

    o.slide = !no_slide;
    if (moisture) {
      const auto t = sweep::paper_target(*moisture);
      if (!t)
        throw std::invalid_argument("--moisture " + std::to_string(*moisture) +
                                    ": the paper measured 15, 20 and 25 %");
      if (!target) {
        target = t;
        o.target_note = "paper Table 2, " + std::to_string(*moisture) + " % moisture";
      }
      if (o.params.empty()) o.params = "soil_" + std::to_string(*moisture);
    }
    if (!target) throw std::invalid_argument("give --target DEG or --moisture 15|20|25");
    o.target = *target;
    if (o.target_note.empty()) o.target_note = "--target";
    const auto t = calibration::composite_type_from_string(ccd_type);
    if (!t)
      throw std::invalid_argument("--ccd '" + ccd_type +
                                  "': inscribed, circumscribed or face-centred");
    o.ccd_type = *t;
    if (factor_specs.empty())
      o.factors = sweep::paper_factors();
    else
      for (const auto& s : factor_specs)
        o.factors.push_back(calibration::tools::parse_factor_spec(s));
    return sweep::run_calibration(o, mpi);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "calibrate: %s\n", e.what());
    return 1;
  }
}
