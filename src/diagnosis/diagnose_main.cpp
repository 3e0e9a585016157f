// diagnose: where does the simulation disagree with a recording set, which physics is missing,
// what is it worth once added, and how much better is the fit on held-out recordings.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <iostream>

#include "common/error.h"
#include "diagnosis/diagnose.h"
#include "diagnosis/full_scenario.h"
#include "diagnosis/report.h"

int main(int argc, char** argv) {
  using namespace seedsim;
  CLI::App app{
      "diagnose: locate where the model and a recording set (../shared/recordings/FORMAT.md) "
      "differ, name the missing physics from the catalogue (normal_adhesion, plasticity, "
      "rolling_resistance, tangential_stiffness, rate_dependent_damping, air_drag), refit with "
      "it, and test it (boundary-aware likelihood ratio, AICc/BIC with the effective n, held-out "
      "replicates or conditions). Writes diagnosis.json, diagnosis.md and overlay PNGs; prints the "
      "verdict."};
  std::vector<std::string> recordings;
  std::string model_file, out = "diagnosis_out", holdout = "replicates";
  diag::DiagnoseOptions opt;
  app.add_option("recordings", recordings,
                 "recording set folder (with experiment.toml); several: one set of their "
                 "recordings (the same seed and soil, e.g. a condition recorded later)")
      ->required();
  app.add_option("--model", model_file,
                 "model.toml: [model] start values and `mechanisms = [...]` switched on "
                 "(default: <first recordings>/../model.toml)");
  app.add_option("--out", out, "report folder")->capture_default_str();
  app.add_option("--holdout", holdout, "replicates (last replicate of each condition) or none")
      ->check(CLI::IsMember({"replicates", "none"}))
      ->capture_default_str();
  std::vector<std::string> held_out_conditions;
  app.add_option("--holdout-condition", held_out_conditions,
                 "hold out this condition whole, beside --holdout's replicates (its label as the "
                 "report names it, e.g. \"compression 1.5 mm at 20 mm/s\", \"drop 60 mm\"): no fit "
                 "reads it, so the held-out fit tests the model on a set-up it was not fitted to "
                 "(repeatable)");
  app.add_option("--alpha", opt.alpha, "acceptance level (likelihood ratio, Holm)")
      ->capture_default_str();
  app.add_option("--starts", opt.starts, "optimiser starts per fit")->capture_default_str();
  app.add_option("--seed", opt.seed, "seed of the optimiser starts")->capture_default_str();
  bool quiet = false, full = false;
  app.add_flag("--quiet", quiet, "no progress lines");
  diag::ScenarioRunner runner;
  std::string bin = diag::default_scenario_bin().string(), work, cache;
  app.add_flag("--full", full,
               "confirm with the full scenarios: run compression, drop and slide at the "
               "recordings' conditions with the baseline fit and the final parameters and report "
               "the fit of the same features per kind, and the repose test for repose recordings "
               "(held out: no fit uses them) (needs the scenario executables)");
  app.add_option("--scenarios", bin, "--full: folder of the scenario executables")
      ->capture_default_str();
  app.add_option("--preset", runner.preset, "--full: scenario preset")->capture_default_str();
  app.add_option("--params", runner.params, "--full: scenario parameter set")
      ->capture_default_str();
  app.add_option("--jobs", runner.jobs, "--full: scenario runs at a time")->capture_default_str();
  app.add_option("--work", work, "--full: folder of the scenario runs (default <out>/full)");
  app.add_option("--cache-dir", cache, "--full: soil bed cache (default: the scenarios')");
  app.add_option("--search-bed", runner.bed,
                 "--full: soil bed seed of the search's runs (the test's fresh beds are 1001, "
                 "...); keep it apart from the beds the recordings were made on (a twin's "
                 "replicates: 1, 2, ...); 0: the scenarios' default bed")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  bool correct = true;
  int iterations = 3;
  app.add_flag("--correct,!--no-correct", correct,
               "--full: when the reduced model is not faithful to the full scenarios at the "
               "baseline fit, diagnose again on the reduced model corrected to the full scenarios "
               "to first order (full-scenario finite differences), re-linearised at each answer "
               "while the full-scenario fit improves (default on)");
  app.add_option("--iterations", iterations,
                 "--full: at most this many linearisations of the full scenarios")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  int test_beds = diag::FullStageOptions{}.test_beds;
  app.add_option("--test-beds", test_beds,
                 "--full: the full-scenario test runs its two points again on this many fresh "
                 "soil beds and compares their mean (0: the search's single runs)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  int search_beds = diag::FullStageOptions{}.search_beds;
  app.add_option("--search-beds", search_beds,
                 "--full: each search point runs on this many soil beds (--search-bed on) and "
                 "the search compares their mean")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  bool intervals = diag::FullStageOptions{}.intervals;
  app.add_flag("--intervals,!--no-intervals", intervals,
               "--full: the tested point's intervals from the full scenarios (one step in each "
               "fitted parameter on the test's fresh beds; --test-beds > 1; default on)");
  bool ridge = diag::FullStageOptions{}.ridge;
  app.add_flag("--ridge,!--no-ridge", ridge,
               "--full: with the intervals, the full scenarios' profile along the least "
               "determined combination of the tested point's parameters (four points more on "
               "the test's beds; default on)");
  std::vector<std::string> profile;
  app.add_option("--profile", profile,
                 "--full: with the intervals, the full scenarios' profile of this fitted "
                 "parameter too (e.g. static_friction; repeatable; four points more each)");
  bool refit = false;
  app.add_flag("--profile-refit", refit,
               "--full: with --profile, refit the other parameters where each profile's 95 % "
               "segment ends (Gauss-Newton points from steps on the test's beds; a curved "
               "valley leaves the straight path), and carry the profile further out where the "
               "refit brings its end inside");
  int refit_iterations = 3;
  app.add_option("--refit-iterations", refit_iterations,
                 "--profile-refit: Gauss-Newton points per refitted offset at most (a point "
                 "that fits worse, or gains little while the offset stays outside, is also "
                 "tried halved)")
      ->check(CLI::Range(1, 20));
  int refit_beyond = 2;
  app.add_option("--refit-beyond", refit_beyond,
                 "--profile-refit: offsets added per side beyond an end the refit brought inside")
      ->check(CLI::Range(0, 20));
  int polish = 0;
  app.add_option("--polish", polish,
                 "--full: before the test, each of its two points (the best with the tested "
                 "mechanism and the best without) takes up to this many Gauss-Newton points of "
                 "its fitted parameters on the test's beds with the Jacobian of the start "
                 "(chord steps; a point that fits worse also tried at a half, a quarter and an "
                 "eighth of its step), then as many Levenberg-Marquardt points from there (a "
                 "Jacobian at each; a point that fits worse tried again with up to three larger "
                 "dampings), both alike; 0: the search's points")
      ->check(CLI::Range(0, 20))
      ->capture_default_str();
  std::vector<std::string> evaluate;
  app.add_option("--evaluate", evaluate,
                 "--full: a parameter set (a model.toml: [model] values and mechanisms) to run on "
                 "the test's fresh beds and score beside the tested points, e.g. one calibrated "
                 "elsewhere; no fit reads it (repeatable)")
      ->check(CLI::ExistingFile);
  diag::ReposeOptions ro;
  app.add_option("--repose-runs", ro.runs,
                 "--full: repose runs (fills of the cylinder) per parameter set and repose "
                 "recording")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--repose-max-mix", ro.max_mix_g,
                 "--full: a repose recording with a heavier mix (seed + soil, g) runs at the "
                 "preset's own size and lift speed")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    std::vector<diag::RecordingSet> sets;
    std::filesystem::path rec_dir;
    for (const std::string& rd : recordings) {
      std::filesystem::path dir(rd);
      if (!dir.has_filename()) dir = dir.parent_path();  // "recordings/"
      if (rec_dir.empty()) rec_dir = dir;
      sets.push_back(diag::read_recording_set(dir));
    }
    std::filesystem::path mf = model_file.empty() ? rec_dir.parent_path() / "model.toml"
                                                  : std::filesystem::path(model_file);
    const diag::RecordingSet set = diag::merge_recording_sets(sets);
    if (!std::filesystem::exists(mf)) throw InputError(mf, "model file not found (give --model)");
    const diag::Model model = diag::read_model(mf);
    std::vector<std::pair<std::string, diag::Model>> evaluated;  // read before any run
    for (const std::string& f : evaluate) evaluated.push_back({f, diag::read_model(f)});
    const auto t0 = std::chrono::steady_clock::now();
    if (!quiet)
      opt.progress = [t0](const std::string& s) {
        const double t =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        std::fprintf(stderr, "[%6.1f s] %s\n", t, s.c_str());
      };
    diag::FeatureSet fs = diag::build_features(
        set, holdout == "none" ? diag::Holdout::none : diag::Holdout::replicates,
        held_out_conditions);
    if (!quiet)
      std::fprintf(stderr, "read %zu recordings: %zu conditions, %zu features\n",
                   set.recordings.size(), fs.conditions.size(), fs.features.size());
    diag::Diagnosis d = diag::diagnose(std::move(fs), model, opt);
    if (full) {
      runner.bin_dir = bin;
      runner.cache_dir = cache;
      runner.work =
          work.empty() ? std::filesystem::path(out) / "full" : std::filesystem::path(work);
      runner.progress = opt.progress;
      diag::FullStageOptions so;
      so.max_iterations = iterations;
      so.test_beds = test_beds;
      so.search_beds = search_beds;
      so.intervals = intervals;
      so.ridge = ridge;
      so.profile = profile;
      so.refit = refit;
      so.refit_iterations = refit_iterations;
      so.refit_beyond = refit_beyond;
      so.polish = polish;
      so.evaluate = evaluated;
      d = diag::diagnose_with_full_scenarios(std::move(d), runner, opt, so, correct, ro);
    }
    diag::write_report(d, out);
    if (d.corrected)
      std::cout << "reduced model alone (not faithful to the full scenarios): "
                << d.uncorrected_verdict << "\n  " << d.uncorrected_full.sentence
                << "\non the full scenarios (first-order corrected surrogate): ";
    std::cout << d.verdict << "\n";
    for (const std::string& s : d.concealment) std::cout << "  " << s << "\n";
    for (const std::string& s : d.tradeoffs) std::cout << "  " << s << "\n";
    if (d.full.done) std::cout << "  " << d.full.sentence << "\n";
    if (d.repose.done) std::cout << "  " << d.repose.sentence << "\n";
    std::cout << "report: " << (std::filesystem::path(out) / "diagnosis.md").string() << "\n";
    return 0;
  } catch (const InputError& e) {
    std::cerr << "diagnose: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "diagnose: " << e.what() << "\n";
    return 1;
  }
}
