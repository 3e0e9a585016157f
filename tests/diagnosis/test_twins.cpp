// Blind twin experiments (reduced single-contact model): a concealed adhesion, a concealed
// plasticity and the null case. The truth is only used for the assertions.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <thread>

#include "common/error.h"
#include "diagnosis/diagnose.h"
#include "diagnosis/report.h"
#include "diagnosis/synthesize.h"

using namespace seedsim::diag;

namespace {

const std::filesystem::path kExample =
    std::filesystem::path(SEEDSIM_SOURCE_DIR) / "src/diagnosis/examples/adhesion_concealed";

double value(const Fit& f, const std::string& name) {
  for (std::size_t i = 0; i < f.free.size(); ++i)
    if (f.free[i] == name) return f.value[i];
  return std::nan("");
}

RecordingSet only(const RecordingSet& s, Kind k) {
  RecordingSet out = s;
  out.recordings.clear();
  for (const Recording& r : s.recordings)
    if (r.kind == k) out.recordings.push_back(r);
  return out;
}

DiagnoseOptions quick() {
  DiagnoseOptions o;
  o.starts = 3;
  return o;
}

/// The first round's accepted refit (null: none).
const Refit* accepted_refit(const Diagnosis& d) {
  for (const Refit& r : d.rounds.front().refits)
    if (r.accepted) return &r;
  return nullptr;
}

}  // namespace

TEST(DiagnosisTwins, ConcealedAdhesionIsLocatedNamedAndRecovered) {
  const TwinSpec spec = read_twin_spec(kExample / "twin.toml");
  const RecordingSet set = synthesize(spec);
  const Model model = read_model(kExample / "model.toml");
  ASSERT_EQ(model.on, std::vector<std::string>{"plasticity"});

  // Concealment: the baseline without adhesion, calibrated on the slide angle alone, matches the
  // slide recordings within their scatter, with a friction well above the truth standing in.
  const FeatureSet slide = build_features(only(set, Kind::slide), Holdout::none);
  const Fit naive = fit_model(slide, model, quick());
  ASSERT_EQ(slide.features.size(), 1u);
  EXPECT_LT(std::abs(slide.features[0].observed - naive.sim[0]), slide.features[0].sigma_single);
  EXPECT_GT(value(naive, "static_friction"), 1.25 * spec.truth.static_friction);

  // The full set is diagnosed.
  const Diagnosis d = diagnose(build_features(set, Holdout::replicates), model, quick());
  ASSERT_FALSE(d.accepted.empty()) << d.verdict;
  EXPECT_EQ(d.accepted.front(), "normal_adhesion") << d.verdict;
  EXPECT_EQ(d.accepted.size(), 1u) << d.verdict;
  const double gamma = value(d.final_fit, "surface_energy");
  EXPECT_NEAR(gamma, spec.truth.surface_energy, 0.25 * spec.truth.surface_energy);
  const double mu = value(d.final_fit, "static_friction");
  std::printf(
      "adhesion: naive slide-only friction %.3f; diagnosed surface energy %.3f J/m^2 "
      "(truth %.3f), friction %.3f (truth %.3f), held-out chi2 %.1f -> %.1f\n",
      value(naive, "static_friction"), gamma, spec.truth.surface_energy, mu,
      spec.truth.static_friction, d.rounds.front().base.chi2_holdout, d.final_fit.chi2_holdout);
  EXPECT_NEAR(mu, spec.truth.static_friction, 0.25 * spec.truth.static_friction);
  // located: the withdrawal (pull-off) of the compression test is flagged in the baseline
  bool pull_off = false;
  for (const PhaseStat& p : d.rounds.front().phases)
    pull_off = pull_off || (p.kind == Kind::compression && p.phase == "pull-off" && p.flagged);
  EXPECT_TRUE(pull_off);
  // ... and the bounces of the lower drop (lower impact speeds, where adhesion takes more)
  bool bounces = false;
  for (const PhaseStat& p : d.rounds.front().phases)
    bounces = bounces || (p.condition == "drop 50 mm" &&
                          p.phase.find("rebound") != std::string::npos && p.flagged);
  EXPECT_TRUE(bounces);
  // held out: the accepted refit improves the held-out replicates, interval above zero
  const Refit* accepted = accepted_refit(d);
  ASSERT_NE(accepted, nullptr);
  EXPECT_TRUE(accepted->holdout_available);
  EXPECT_GT(accepted->holdout_lo, 0.0);
  EXPECT_LT(d.final_fit.chi2_holdout, 0.5 * d.rounds.front().base.chi2_holdout);
  // the report: JSON with the catalogue's names, Markdown, one overlay per condition
  const auto out = std::filesystem::temp_directory_path() / "seedsim_diag_twin_report";
  std::filesystem::remove_all(out);
  write_report(d, out);
  std::ifstream js(out / "diagnosis.json");
  const nlohmann::json j = nlohmann::json::parse(js);
  EXPECT_EQ(j["accepted"][0]["mechanism"], "normal_adhesion");
  EXPECT_TRUE(std::filesystem::exists(out / "diagnosis.md"));
  for (std::size_t i = 1; i <= d.features.conditions.size(); ++i)
    EXPECT_TRUE(std::filesystem::exists(out / ("overlay_" + std::to_string(i) + ".png")));
  // the report says where it hides: the slide, by friction
  bool said = false;
  for (const std::string& s : d.concealment)
    said = said || (s.find("normal_adhesion is concealed in the slide") != std::string::npos &&
                    s.find("static_friction") != std::string::npos);
  EXPECT_TRUE(said);
  // and that the two still trade off once adhesion is modelled: the slide fixes the friction
  // times the normal load plus the adhesive pull, so more adhesion needs less friction
  bool traded = false;
  for (const std::string& s : d.tradeoffs)
    traded = traded || (s.find("static_friction and surface_energy") != std::string::npos &&
                        s.find("correlation -") != std::string::npos);
  EXPECT_TRUE(traded) << (d.tradeoffs.empty() ? std::string("no trade-off") : d.tradeoffs[0]);
  EXPECT_EQ(j["tradeoffs"].size(), d.tradeoffs.size());
}

TEST(DiagnosisTwins, IdentityTwinIsRecovered) {
  // A twin without scatter, offsets or quantisation and with small white noise: the truth fits
  // (chi2/n ~ 1 at most; no bias between the recording's and the simulation's feature
  // estimators) and a fit from a distant start finds it (STYLE.md: a calibration loop is first
  // tested on an identity model).
  TwinSpec spec = read_twin_spec(kExample / "twin.toml");
  spec.truth.surface_energy = 0.0;
  spec.measurement =
      MeasurementModel{1e-3, 0, 0, 200, 0, 1e-5, 500, 0, 0, 0, 0, 0, 0.02, 0, 0.02, 0};
  const FeatureSet fs = build_features(synthesize(spec), Holdout::none);
  const std::vector<double> at_truth = fs.simulate(spec.truth);
  double chi2 = 0;
  for (std::size_t f = 0; f < fs.features.size(); ++f)
    chi2 += std::pow((fs.features[f].observed - at_truth[f]) / fs.features[f].sigma, 2);
  EXPECT_LT(chi2 / static_cast<double>(fs.features.size()), 2.0);
  const Model model = read_model(kExample / "model.toml");  // a start far from the truth
  const Fit fit = fit_model(fs, model, quick());
  EXPECT_NEAR(value(fit, "effective_modulus"), spec.truth.effective_modulus,
              0.01 * spec.truth.effective_modulus);
  EXPECT_NEAR(value(fit, "restitution"), spec.truth.restitution, 0.005);
  EXPECT_NEAR(value(fit, "static_friction"), spec.truth.static_friction, 0.005);
  EXPECT_NEAR(value(fit, "plasticity_ratio"), spec.truth.plasticity_ratio, 0.005);
}

TEST(DiagnosisTwins, ConcealedPlasticityIsNamed) {
  TwinSpec spec = read_twin_spec(kExample / "twin.toml");
  spec.truth.surface_energy = 0.0;
  spec.truth.plasticity_ratio = 0.5;
  spec.truth.static_friction = 0.3;
  spec.seed = 7;
  const RecordingSet set = synthesize(spec);
  Model model;  // Hertz-Mindlin: no mechanism on
  model.params.effective_modulus = 3e6;
  model.params.restitution = 0.5;
  model.params.static_friction = 0.3;

  // Concealment: the drops alone are matched by a lower restitution.
  const FeatureSet drops = build_features(only(set, Kind::drop), Holdout::none);
  const Fit naive = fit_model(drops, model, quick());
  EXPECT_LT(naive.chi2 / naive.n_fit, 2.0);
  EXPECT_LT(value(naive, "restitution"), spec.truth.restitution - 0.15);

  const Diagnosis d = diagnose(build_features(set, Holdout::replicates), model, quick());
  ASSERT_FALSE(d.accepted.empty()) << d.verdict;
  EXPECT_EQ(d.accepted.front(), "plasticity") << d.verdict;
  std::printf(
      "plasticity: naive drop-only restitution %.3f; diagnosed plasticity ratio %.3f "
      "(truth 0.5), restitution %.3f (truth %.3f)\n",
      value(naive, "restitution"), value(d.final_fit, "plasticity_ratio"),
      value(d.final_fit, "restitution"), spec.truth.restitution);
  EXPECT_NEAR(value(d.final_fit, "plasticity_ratio"), 0.5, 0.125);
  EXPECT_NEAR(value(d.final_fit, "restitution"), spec.truth.restitution,
              0.25 * spec.truth.restitution);
  bool unloading = false;
  for (const PhaseStat& p : d.rounds.front().phases)
    unloading = unloading || (p.kind == Kind::compression && p.phase == "unloading" && p.flagged);
  EXPECT_TRUE(unloading);
}

TEST(DiagnosisTwins, NullCaseNothingMissingIn19Of20Seeds) {
  // Recordings made from the baseline model itself (EEPA with plasticity, no adhesion), with
  // the full measurement model; a smaller set per seed keeps 20 diagnoses cheap.
  TwinSpec base = read_twin_spec(kExample / "twin.toml");
  base.truth.surface_energy = 0.0;
  base.compression = {{1e-3, 1e-3, 3}};
  base.drop = {{0.1, 0.5, 3}};
  base.slide = {{6, 10.0}};
  const Model model = read_model(kExample / "model.toml");
  std::atomic<int> nothing{0}, next{0};
  std::vector<std::string> verdicts(20);
  auto worker = [&]() {
    for (int i = next++; i < 20; i = next++) {
      TwinSpec spec = base;
      spec.seed = 100 + static_cast<unsigned>(i);
      DiagnoseOptions o;
      o.starts = 2;
      const Diagnosis d = diagnose(build_features(synthesize(spec), Holdout::replicates), model, o);
      verdicts[static_cast<std::size_t>(i)] = d.verdict;
      if (d.accepted.empty()) ++nothing;
    }
  };
  std::thread a(worker), b(worker);
  a.join();
  b.join();
  std::string all;
  for (const std::string& v : verdicts) all += v + "\n";
  std::printf("null case: nothing missing in %d of 20 seeds\n", nothing.load());
  for (std::size_t i = 0; i < verdicts.size(); ++i)
    if (verdicts[i].rfind("Nothing missing", 0) != 0)
      std::printf("  seed %zu: %s\n", 100 + i, verdicts[i].c_str());
  EXPECT_GE(nothing.load(), 19) << all;
}

// A condition held out whole (`diagnose --holdout-condition`): the fit never reads it, so the
// held-out fit tests the accepted mechanism on a set-up it was not fitted to. Here a deeper
// compression (1.5 mm; the fitted one is 1 mm) beside the bundled example, every other
// replicate fitted (Holdout::none).
TEST(DiagnosisTwins, AConditionHeldOutWholeTestsTheModelWhereItWasNotFitted) {
  const TwinSpec spec = read_twin_spec(kExample / "twin.toml");
  const RecordingSet set = synthesize(spec);
  TwinSpec deeper = spec;
  deeper.compression = {{1.5e-3, spec.compression.front().speed, 4}};
  deeper.drop.clear();
  deeper.slide.clear();
  deeper.seed = spec.seed + 100;
  const RecordingSet extra = synthesize(deeper);
  RecordingSet both = set;
  for (Recording r : extra.recordings) {
    r.file = "deeper_" + r.file;
    both.recordings.push_back(r);
  }
  const std::string label = "compression 1.5 mm at 1 mm/s";
  const FeatureSet plain = build_features(set, Holdout::none);
  const FeatureSet alone = build_features(extra, Holdout::none);
  const FeatureSet held = build_features(both, Holdout::none, {label});

  // the fitted features are those of the set without the held-out condition, bit for bit
  ASSERT_EQ(held.features.size(), plain.features.size() + alone.features.size());
  for (std::size_t f = 0; f < plain.features.size(); ++f) {
    EXPECT_EQ(held.features[f].observed, plain.features[f].observed) << f;
    EXPECT_EQ(held.features[f].sigma, plain.features[f].sigma) << f;
    EXPECT_EQ(held.features[f].n_fit, plain.features[f].n_fit) << f;
    EXPECT_EQ(held.features[f].n_holdout, 0) << f;
  }
  // the held-out condition: every replicate held out, its scatter its own
  ASSERT_EQ(held.conditions.size(), plain.conditions.size() + 1);
  const Condition& hc = held.conditions.back();
  EXPECT_TRUE(hc.held_out);
  EXPECT_EQ(hc.label, label);
  EXPECT_TRUE(hc.fit.empty());
  EXPECT_EQ(hc.holdout.size(), 4u);
  EXPECT_EQ(hc.template_recording().max_depth_mm, 1.5);
  for (std::size_t k = 0; k < alone.features.size(); ++k) {
    const Feature& h = held.features[plain.features.size() + k];
    const Feature& a = alone.features[k];
    EXPECT_EQ(h.n_fit, 0) << k;
    EXPECT_EQ(h.n_holdout, 4) << k;
    EXPECT_DOUBLE_EQ(h.observed_holdout, a.observed) << k;
    EXPECT_DOUBLE_EQ(h.sigma_holdout, a.sigma) << k;
  }

  // diagnosed: adhesion is accepted on the fitted conditions and predicts the deeper one
  const Model model = read_model(kExample / "model.toml");
  const Diagnosis d = diagnose(held, model, quick());
  ASSERT_FALSE(d.accepted.empty()) << d.verdict;
  EXPECT_EQ(d.accepted.front(), "normal_adhesion") << d.verdict;
  EXPECT_EQ(d.final_fit.n_holdout, static_cast<int>(alone.features.size()));
  const Refit* accepted = accepted_refit(d);
  ASSERT_NE(accepted, nullptr);
  EXPECT_TRUE(accepted->holdout_available);
  EXPECT_GT(accepted->holdout_lo, 0.0);
  // the baseline without adhesion cannot pull on withdrawal at any depth; the answer can
  EXPECT_GT(d.rounds.front().base.chi2_holdout, 10.0 * alone.features.size());
  EXPECT_LT(d.final_fit.chi2_holdout, 3.0 * alone.features.size());
  std::printf(
      "held-out deeper compression: chi2 %.1f -> %.1f on %zu features, gain %.1f [%.1f, %.1f]\n",
      d.rounds.front().base.chi2_holdout, d.final_fit.chi2_holdout, alone.features.size(),
      accepted->holdout_gain, accepted->holdout_lo, accepted->holdout_hi);

  // refused: a label that is no condition (the error lists them), and holding out everything
  try {
    build_features(both, Holdout::none, {"drop 75 mm"});
    ADD_FAILURE() << "an unknown condition was accepted";
  } catch (const seedsim::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'drop 75 mm' is not a condition"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("'drop 50 mm'"), std::string::npos) << e.what();
  }
  std::vector<std::string> every;
  for (const Condition& c : plain.conditions) every.push_back(c.label);
  EXPECT_THROW(build_features(set, Holdout::none, every), seedsim::InputError);
}
