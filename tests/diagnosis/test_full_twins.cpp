// The full-scenario twins of src/diagnosis/examples, diagnosed end to end as `diagnose --full`
// does, with the scenario executables of this build, every run fresh. Label `long`: 627 s and
// 192 s on the idle 2-core machine before the ridge profile's 90 runs (1550 s beside a CI run
// with them), and 85 s for the repose check's real runs, so they are not in the default test
// command or CI (`ctest --test-dir build -L long`). The truth (truth.json) is
// read for the assertions only.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>

#include "diagnosis/diagnose.h"
#include "diagnosis/full_scenario.h"
#include "diagnosis/synthesize.h"

using namespace seedsim::diag;

namespace {

const std::filesystem::path kExamples =
    std::filesystem::path(SEEDSIM_SOURCE_DIR) / "src/diagnosis/examples";

struct Outcome {
  Diagnosis d;
  nlohmann::json truth;
};

/// diagnose <example>/recordings --model <example>/model.toml --full --jobs 2
Outcome diagnose_full_twin(const std::string& example) {
  const std::filesystem::path dir = kExamples / example;
  const Model model = read_model(dir / "model.toml");
  Diagnosis d =
      diagnose(build_features(read_recording_set(dir / "recordings"), Holdout::replicates), model,
               DiagnoseOptions{});
  ScenarioRunner r;
  r.bin_dir = default_scenario_bin();
  r.work = std::filesystem::temp_directory_path() / ("seedsim_full_twin_" + example);
  std::filesystem::remove_all(r.work);  // every run fresh, and only this build's runs scanned below
  r.jobs = 2;
  d = diagnose_with_full_scenarios(std::move(d), r, DiagnoseOptions{});
  // No run of the diagnosis shares its soil bed with a recording: the twin's replicates are
  // made on beds 1, 2, ... (synthesize), the search runs on kSearchBedSeed, the test on fresh
  // beds from kTestBedSeed. Every compression and drop run names its bed.
  int beds_named = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(r.work)) {
    if (e.path().filename() != "command.txt") continue;
    std::ifstream in(e.path());
    std::string cmd;
    std::getline(in, cmd);
    if (cmd.find("/compression' ") == std::string::npos && cmd.find("/drop' ") == std::string::npos)
      continue;
    const std::size_t at = cmd.find("'bed.seed=");
    EXPECT_NE(at, std::string::npos) << cmd;
    if (at == std::string::npos) continue;
    const int seed = std::stoi(cmd.substr(at + 10));
    EXPECT_TRUE(seed == kSearchBedSeed || seed >= kTestBedSeed) << cmd;
    ++beds_named;
  }
  EXPECT_GT(beds_named, 0);
  std::ifstream js(dir / "truth.json");
  return {d, nlohmann::json::parse(js)["truth"]};
}

}  // namespace

// The 5-replicate full twin: adhesion concealed on the slide (friction stands in for it). The
// reduced model alone names it but, unfaithful to the full scenarios, at a third of the truth
// (0.875 J/m^2); the full stage names it, and on fresh beds the point with it beats the best
// point without it by the likelihood ratio (610.6) and the information criterion, with the
// surface energy within 25 % of the truth (2.19 J/m^2 against 2.7), and improves the held-out
// replicates beyond their noise (gain 243.7 [131.0, 356.4]): confirmed. Until 2026-12-25 the
// load-cell offset of these untared compressions was profiled over the features and took a
// held seed's pull for the zero, which concealed adhesion in the withdrawal too (then: not
// confirmed, gain 34.5 [-3.1, 72.1]); it is now read at first touch. Friction is not
// asserted: the stage ends at 0.221 against 0.10 (its interval [0.147, 0.294] misses it).
TEST(DiagnosisFullTwins, ConcealedAdhesionIsNamedAndRecoveredOnTheFiveReplicateTwin) {
  const Outcome o = diagnose_full_twin("adhesion_concealed_full5");
  const Diagnosis& d = o.d;
  EXPECT_TRUE(d.corrected);
  EXPECT_NE(d.uncorrected_verdict.find("Missing: normal_adhesion"), std::string::npos)
      << d.uncorrected_verdict;
  const FullStage& st = d.stage;
  ASSERT_EQ(st.tested, std::vector<std::string>{"normal_adhesion"}) << d.verdict;
  EXPECT_EQ(st.test_beds, 5);
  const double truth = o.truth["surface_energy"].get<double>();
  EXPECT_NEAR(st.final_point.surface_energy, truth, 0.25 * truth);
  EXPECT_LT(st.p, 0.01);
  EXPECT_LT(st.d_aicc, -4.0);
  EXPECT_LT(st.chi2_final_holdout, st.chi2_base_holdout);
  EXPECT_GT(st.holdout_lo, 0.0);
  EXPECT_TRUE(st.accepted) << d.verdict;
  // the tested point's own interval from the full scenarios (slopes on the 5 test beds) holds
  // the true surface energy (2.189 [1.11, 3.27] at bed 501; restitution's, 0.934 [0.546, 0.99],
  // holds 0.7, friction's 0.221 [0.147, 0.294] misses 0.10 and plasticity's 0.756 [0.643,
  // 0.87] misses 0.41: they are not asserted); the surrogate's own interval is not
  // widened by the search bed (its sandwich scale below 1: the bed's common error is not what
  // moves the answer)
  ASSERT_TRUE(st.interval.done);
  EXPECT_EQ(st.interval.runs, 4 * 5 * 6);
  bool seen = false;
  for (std::size_t i = 0; i < st.interval.free.size(); ++i) {
    if (st.interval.free[i] != "surface_energy") continue;
    seen = true;
    EXPECT_LE(st.interval.lo[i], truth);
    EXPECT_GE(st.interval.hi[i], truth);
    EXPECT_GT(st.interval.hi[i], st.interval.lo[i]);
  }
  EXPECT_TRUE(seen);
  ASSERT_TRUE(st.bed.done);
  EXPECT_EQ(st.bed.dof, 8);
  // the recordings' scatter against the test's runs: where the runs on fresh beds scatter more
  // (the force at 0.7 mm on unloading, 1.6 against 2.5 mN, and four more at bed 501), that
  // feature's sigmas are widened from the test on
  ASSERT_TRUE(st.scatter.done);
  EXPECT_EQ(st.scatter.dof_runs, 8);
  EXPECT_GE(st.scatter.widened(), 1);
  bool unloading_widened = false;
  for (const ScatterCheck::Row& r : st.scatter.rows) {
    EXPECT_GE(r.factor, 1.0);
    if (r.factor > 1.0) {
      EXPECT_GT(r.sd_runs, r.sd_recorded);
    }
    if (d.features.features[r.feature].name == "F at 0.7 mm, unloading")
      unloading_widened = r.factor > 1.0;
  }
  EXPECT_TRUE(unloading_widened);
  // their profile along the least determined combination (mostly restitution at bed 501): the
  // full runs on the same beds rise beyond the threshold below the point (chi2 27.4 at twice
  // the Wald bound below, 14.7 at the point, threshold 3.5), so the data fix that combination
  // from below; each parameter's interval holds its Wald interval, and restitution's along the
  // profile, [0.546, 0.99], holds the truth's 0.7
  ASSERT_EQ(st.ridges.size(), 1u);
  const FullRidge& ridge = st.ridges.front();
  ASSERT_TRUE(ridge.done);
  ASSERT_GE(ridge.t.size(), 3u);
  EXPECT_EQ(ridge.runs, 5 * 6 * static_cast<int>(ridge.t.size() - 1));
  EXPECT_LT(ridge.t.front(), 0.0);
  EXPECT_FALSE(ridge.open_lo);
  EXPECT_GT(ridge.t_lo, ridge.t.front());
  const double e = o.truth["restitution"].get<double>();
  for (std::size_t i = 0; i < ridge.free.size(); ++i) {
    EXPECT_LE(ridge.lo[i], st.interval.lo[i]);
    EXPECT_GE(ridge.hi[i], st.interval.hi[i]);
    if (ridge.free[i] == "restitution") {
      EXPECT_LE(ridge.lo[i], e);
      EXPECT_GE(ridge.hi[i], e);
    }
  }
  // the concealment, as the user reads it: on the slide, friction stands in for adhesion (the
  // baseline without adhesion holds the seed by a friction well above the truth's, lowered once
  // adhesion is modelled); plasticity, which holds nothing on the slide without adhesion, is not
  // named
  std::string slide_sentence;
  for (const std::string& c : d.concealment)
    if (c.find("concealed in the slide recordings") != std::string::npos) slide_sentence = c;
  EXPECT_NE(slide_sentence.find("static_friction imitates it"), std::string::npos)
      << slide_sentence;
  const double mu = o.truth["static_friction"].get<double>();
  const Fit& base = d.rounds.front().base;
  for (std::size_t i = 0; i < base.free.size(); ++i) {
    if (base.free[i] != "static_friction") continue;
    EXPECT_GT(base.value[i], 2.0 * mu);
  }
  // its repose recording (held out; three fills per point): the pile at the ci size does not
  // tell the two test points apart, and the point with adhesion agrees with it
  ASSERT_TRUE(d.repose.done);
  EXPECT_TRUE(d.repose.two_points);
  EXPECT_EQ(d.repose.runs, 6);
  EXPECT_GT(d.repose.conditions.front().final_side.test.p, 0.01) << d.repose.sentence;
}

// The null full twin (recordings from the baseline model itself): nothing missing.
TEST(DiagnosisFullTwins, NullTwinHasNothingMissing) {
  const Outcome o = diagnose_full_twin("null_full");
  EXPECT_TRUE(o.d.accepted.empty()) << o.d.verdict;
  EXPECT_NE(o.d.verdict.find("Nothing missing"), std::string::npos) << o.d.verdict;
}

// The repose check on real repose runs: a full twin's repose recording (five trials, each its
// own fill, at the truth of the full twins, the repose ci preset's size and lift) against repose
// runs at the truth on fresh fills (1001, ...). The two samples of the same pile agree (Welch
// p > 0.01); the runs ran at the recording's conditions (the twin's lift at 80 mm/s, not the
// preset's 100 mm/s).
TEST(DiagnosisFullTwins, ReposeRunsAtTheTruthAgreeWithTheTruthsRecordings) {
  TwinSpec spec;
  spec.model.full = true;
  spec.model.params = "soil_25";
  spec.truth.restitution = 0.7;
  spec.truth.static_friction = 0.10;
  spec.truth.plasticity_ratio = 0.41;
  spec.truth.surface_energy = 2.7;
  spec.measurement.angle_noise = 0.2;
  spec.measurement.angle_quantum = 0.1;
  ReposePlan rp;
  rp.trials = 5;
  rp.lift_speed = 0.08;
  spec.repose = {rp};
  ScenarioRunner r;
  r.bin_dir = default_scenario_bin();
  r.work = std::filesystem::temp_directory_path() / "seedsim_repose_twin";
  r.jobs = 2;
  ScenarioRunner twin = r;
  twin.work = r.work / "twin";
  auto set = std::make_shared<RecordingSet>(synthesize_full(spec, twin));
  ASSERT_EQ(set->recordings.size(), 1u);
  const Recording& rec = set->recordings.front();
  EXPECT_EQ(rec.kind, Kind::repose);
  EXPECT_EQ(rec.angle_deg.size(), 5u);
  EXPECT_DOUBLE_EQ(rec.lift_speed_mm_min, 4800.0);
  Diagnosis d;
  d.features.source = set;
  d.rounds.push_back(Round{});
  d.rounds.front().base.model.params = spec.truth;
  d.final_fit.model.params = spec.truth;
  ScenarioRunner check = r;
  check.work = r.work / "check";
  ReposeOptions ro;
  ro.runs = 5;
  check_repose(d, check, ro);
  ASSERT_TRUE(d.repose.done);
  EXPECT_FALSE(d.repose.two_points);
  const ReposeCondition& c = d.repose.conditions.front();
  EXPECT_FALSE(c.scaled);
  ASSERT_EQ(c.baseline.runs_deg.size(), 5u);
  for (const double a : c.baseline.runs_deg) EXPECT_TRUE(std::isfinite(a));
  // fresh fills: not the twin's own piles
  EXPECT_NE(c.baseline.runs_deg, rec.angle_deg);
  EXPECT_GT(c.baseline.test.p, 0.01) << d.repose.sentence;
  EXPECT_NE(d.repose.sentence.find("the model agrees"), std::string::npos) << d.repose.sentence;
  std::ifstream args(check.work / "baseline_1_fill1001" / "command.txt");
  std::string cmd;
  std::getline(args, cmd);
  EXPECT_NE(cmd.find("repose.lift_speed_mm_s=80"), std::string::npos) << cmd;
}
