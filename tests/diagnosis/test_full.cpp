// The full-scenario plumbing of the diagnosis without running a scenario: the twin spec's full
// kind (keys, refusals naming the line), the features computed from simulated recordings by
// the same extractors as the observed ones, and the per-kind chi-square of a full-scenario side.
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <memory>
#include <random>

#include "common/error.h"
#include "diagnosis/full_scenario.h"
#include "diagnosis/synthesize.h"
#include "io/csv.h"

using namespace seedsim::diag;

namespace {

std::filesystem::path write_spec(const std::string& name, const std::string& text) {
  const std::filesystem::path p = std::filesystem::temp_directory_path() / name;
  std::ofstream(p) << text;
  return p;
}

/// The error reading a twin spec of `text` gives ("no error" when none).
std::string spec_error(const std::string& name, const std::string& text) {
  try {
    read_twin_spec(write_spec(name, text));
  } catch (const seedsim::InputError& e) {
    return std::string(e.what());
  }
  return std::string("no error");
}

/// A stand-in for a scenario executable: <tmp>/<dir>/<exe>/<exe> holding `script` (sh),
/// executable; returns <tmp>/<dir>, the runner's bin_dir.
std::filesystem::path fake_scenario(const std::string& dir, const std::string& exe,
                                    const std::string& script) {
  const std::filesystem::path root = std::filesystem::temp_directory_path() / dir;
  std::filesystem::remove_all(root);
  std::filesystem::create_directories(root / exe);
  std::ofstream(root / exe / exe) << script;
  std::filesystem::permissions(root / exe / exe, std::filesystem::perms::owner_all);
  return root;
}

/// A fake slide executable: it runs `first` (shell), then writes a one-recording set whose
/// slide.csv is `csv` (a printf format without arguments).
std::filesystem::path fake_slide_bin(const std::string& dir, const std::string& csv,
                                     const std::string& first = "") {
  return fake_scenario(
      dir, "slide",
      "#!/bin/sh\nwhile [ $# -gt 0 ]; do [ \"$1\" = --out ] && out=$2; shift; done\n" + first +
          "mkdir -p \"$out/recording\"\n"
          "printf '[experiment]\\nname = \"fake\"\\nseed = \"fake\"\\n\\n[[recording]]\\n"
          "kind = \"slide\"\\nfile = \"slide.csv\"\\ntilt_rate_deg_s = 10.0\\n' > "
          "\"$out/recording/experiment.toml\"\n"
          "printf '" +
          csv + "' > \"$out/recording/slide.csv\"\n");
}

/// A reduced-model twin without noise, offset, scatter or missing frames, one replicate each.
TwinSpec clean_spec() {
  TwinSpec s;
  s.truth.plasticity_ratio = 0.4;
  s.truth.surface_energy = 1.0;
  MeasurementModel& m = s.measurement;
  m = MeasurementModel{};
  m.force_noise = m.force_offset = m.force_quantum = 0;
  m.pixel = m.pixel_noise = m.missing_fraction = 0;
  m.mass_scatter = m.radius_scatter = m.modulus_scatter = m.release_jitter = 0;
  m.release_vx_scatter = m.angle_noise = m.angle_quantum = 0;
  s.compression = {CompressionPlan{1e-3, 1e-3, 1}};
  s.drop = {DropPlan{0.05, 0.5, 1}};
  s.slide = {SlidePlan{3, 10.0}};
  return s;
}

}  // namespace

TEST(DiagnosisFull, TwinSpecFullKind) {
  const TwinSpec s = read_twin_spec(write_spec("h3_full_ok.toml", R"(
[model]
kind = "full"
preset = "ci"
params = "soil_20"
drop_tilt_deg = 5
[truth]
surface_energy = 1.5
static_friction = 0.2
[measurement]
orientation_scatter_deg = 3
[[drop]]
height_mm = 20
)"));
  EXPECT_TRUE(s.model.full);
  EXPECT_EQ(s.model.params, "soil_20");
  EXPECT_DOUBLE_EQ(s.model.drop_tilt_deg, 5.0);
  EXPECT_DOUBLE_EQ(s.measurement.orientation_scatter, 3.0);
  // scatter the full scenarios cannot represent is off, not silently kept
  EXPECT_EQ(s.measurement.modulus_scatter, 0.0);
  EXPECT_EQ(s.measurement.release_vx, 0.0);
  const std::vector<std::string> o = scenario_overrides(s.truth);
  EXPECT_NE(std::find(o.begin(), o.end(), "seed_soil.surface_energy=1.5"), o.end());
  EXPECT_NE(std::find(o.begin(), o.end(), "seed_soil.static_friction=0.2"), o.end());
}

TEST(DiagnosisFull, TwinSpecRefusesWhatTheScenariosCannotRepresent) {
  const std::string e1 =
      spec_error("h3_full_e1.toml", "[model]\nkind = \"full\"\n[truth]\neffective_modulus = 3e6\n");
  EXPECT_NE(e1.find(":4"), std::string::npos) << e1;
  EXPECT_NE(e1.find("truth.effective_modulus"), std::string::npos) << e1;
  const std::string e2 = spec_error(
      "h3_full_e2.toml", "[measurement]\nmodulus_scatter = 0.1\n[model]\nkind = \"full\"\n");
  EXPECT_NE(e2.find(":2"), std::string::npos) << e2;
  EXPECT_NE(e2.find("modulus_scatter"), std::string::npos) << e2;
  const std::string e3 = spec_error("h3_full_e3.toml", "[model]\nkind = \"fully\"\n");
  EXPECT_NE(e3.find(":2"), std::string::npos) << e3;
  const std::string e4 = spec_error("h3_full_e4.toml", "[model]\nmesh = \"x\"\n");
  EXPECT_NE(e4.find("unknown key 'model.mesh'"), std::string::npos) << e4;
}

TEST(DiagnosisFull, TwinSpecReposePlans) {
  const TwinSpec s = read_twin_spec(write_spec("h3_full_repose.toml", R"(
[model]
kind = "full"
[[repose]]
trials = 4
cylinder_diameter_mm = 40
lift_speed_mm_s = 50
seed_mass_g = 3.1
soil_mass_g = 4.2
)"));
  ASSERT_EQ(s.repose.size(), 1u);
  EXPECT_EQ(s.repose[0].trials, 4);
  EXPECT_DOUBLE_EQ(s.repose[0].cylinder_diameter, 0.04);
  EXPECT_DOUBLE_EQ(s.repose[0].lift_speed, 0.05);
  EXPECT_DOUBLE_EQ(s.repose[0].seed_mass, 3.1e-3);
  EXPECT_DOUBLE_EQ(s.repose[0].soil_mass, 4.2e-3);
  // the reduced model has no pile: refused, naming the line of the [[repose]] table
  const std::string e1 =
      spec_error("h3_repose_e1.toml", "[experiment]\nname = \"x\"\n[[repose]]\n");
  EXPECT_NE(e1.find(":3"), std::string::npos) << e1;
  EXPECT_NE(e1.find("model.kind = \"full\""), std::string::npos) << e1;
  const std::string e2 =
      spec_error("h3_repose_e2.toml", "[model]\nkind = \"full\"\n[[repose]]\nheight_mm = 3\n");
  EXPECT_NE(e2.find("unknown key 'repose.height_mm'"), std::string::npos) << e2;
  EXPECT_NE(e2.find(":4"), std::string::npos) << e2;
  const std::string e3 =
      spec_error("h3_repose_e3.toml", "[model]\nkind = \"full\"\n[[repose]]\nsoil_mass_g = -1\n");
  EXPECT_NE(e3.find("repose.soil_mass_g must be positive"), std::string::npos) << e3;
  // a key where a table belongs: an error naming it and the line, not a crash
  const std::string e4 =
      spec_error("h3_repose_e4.toml", "\nrepose = [1]\n[model]\nkind = \"full\"\n");
  EXPECT_NE(e4.find("[[repose]]: expected a table"), std::string::npos) << e4;
  EXPECT_NE(e4.find(":2"), std::string::npos) << e4;
  const std::string e5 = spec_error("h3_repose_e5.toml", "experiment = 3\n");
  EXPECT_NE(e5.find("[experiment]: expected a table"), std::string::npos) << e5;
}

TEST(DiagnosisFull, FeaturesFromRecordingsMatchTheObservedOnes) {
  // A recording treated as a simulation of its own condition gives back its observed features:
  // the two paths use the same extractors (no offset: the clean twin has none).
  const RecordingSet set = synthesize(clean_spec());
  const FeatureSet fs = build_features(set, Holdout::none);
  std::vector<const Recording*> per;
  for (const Condition& c : fs.conditions) per.push_back(c.fit.front());
  const std::vector<double> f = features_from_recordings(fs, per);
  ASSERT_EQ(f.size(), fs.features.size());
  for (std::size_t i = 0; i < f.size(); ++i)
    EXPECT_NEAR(f[i], fs.features[i].observed, 1e-12 + 1e-9 * std::abs(fs.features[i].observed))
        << fs.features[i].condition << " / " << fs.features[i].name;
  // and the reduced model's own features agree with them to the extractor's resolution
  const std::vector<double> sim = fs.simulate(clean_spec().truth);
  const FullSide s = full_side(fs, f, sim);
  for (const FullKindFit& k : s.kinds) {
    EXPECT_NEAR(k.chi2_fit, 0.0, 1e-12) << to_string(k.kind);
    EXPECT_LT(k.chi2_full_vs_reduced / std::max(k.n_fit, 1), 0.05) << to_string(k.kind);
  }
}

TEST(DiagnosisFull, SideChiSquarePerKind) {
  const RecordingSet set = synthesize(clean_spec());
  const FeatureSet fs = build_features(set, Holdout::none);
  std::vector<double> sim(fs.features.size()), red(fs.features.size());
  std::size_t first_drop = fs.features.size();
  for (std::size_t i = 0; i < sim.size(); ++i) {
    sim[i] = red[i] = fs.features[i].observed;
    if (fs.features[i].kind == Kind::drop && first_drop == fs.features.size()) first_drop = i;
  }
  ASSERT_LT(first_drop, sim.size());
  sim[first_drop] += 2.0 * fs.features[first_drop].sigma;  // two sigma off: chi2 4
  sim[0] = std::nan("");                                   // a compression feature missing
  const FullSide s = full_side(fs, sim, red);
  double total = 0;
  for (const FullKindFit& k : s.kinds) {
    total += k.chi2_fit;
    if (k.kind == Kind::drop) {
      EXPECT_NEAR(k.chi2_fit, 4.0, 1e-9);
      EXPECT_NEAR(k.chi2_full_vs_reduced, 4.0, 1e-9);
      EXPECT_NEAR(k.chi2_reduced_fit, 0.0, 1e-12);
    } else {
      EXPECT_NEAR(k.chi2_fit, 0.0, 1e-12);
    }
    if (k.kind == Kind::compression) {
      EXPECT_EQ(k.n_missing, 1);
    }
  }
  EXPECT_NEAR(s.chi2_fit, total, 1e-12);
  EXPECT_EQ(s.n_fit, static_cast<int>(fs.features.size()) - 1);
}

TEST(DiagnosisFull, DiscrepancySurrogateMatchesValueAndSlopeAtTheCentre) {
  // A "full" model made by hand (the reduced one scaled and shifted, with another friction
  // slope): the surrogate reduced + delta0 + slope (p - centre) built from it must give the full
  // value at the centre and the full finite-difference slope there, and carry the reduced
  // model's curvature (its own change) away from it.
  const FeatureSet plain = build_features(synthesize(clean_spec()), Holdout::none);
  ModelParams c = clean_spec().truth;
  ModelParams q = c;
  q.static_friction += 0.05;
  const std::vector<double> rc = plain.simulate(c), rq = plain.simulate(q);
  std::vector<double> fc(rc.size()), fq(rc.size());
  for (std::size_t i = 0; i < rc.size(); ++i) {
    fc[i] = 1.3 * rc[i] + 0.01;
    fq[i] = 1.3 * rq[i] + 0.01 + 0.2 * 0.05;  // an extra slope 0.2 per unit friction
  }
  auto dc = std::make_shared<Discrepancy>();
  dc->fields = {&ModelParams::static_friction};
  dc->centre = {c.static_friction};
  dc->delta0.resize(rc.size());
  dc->slope.assign(1, std::vector<double>(rc.size()));
  for (std::size_t i = 0; i < rc.size(); ++i) {
    dc->delta0[i] = fc[i] - rc[i];
    dc->slope[0][i] = ((fq[i] - fc[i]) - (rq[i] - rc[i])) / 0.05;
  }
  FeatureSet sur = plain;
  sur.discrepancy = dc;
  const std::vector<double> sc = sur.simulate(c), sq = sur.simulate(q);
  for (std::size_t i = 0; i < rc.size(); ++i) {
    EXPECT_NEAR(sc[i], fc[i], 1e-12 * (1 + std::abs(fc[i]))) << sur.features[i].name;
    EXPECT_NEAR(sq[i], fq[i], 1e-12 * (1 + std::abs(fq[i]))) << sur.features[i].name;
  }
  // away from the centre in a direction without a full slope, the reduced model's change
  ModelParams e = c;
  e.restitution += 0.1;
  const std::vector<double> re = plain.simulate(e), se = sur.simulate(e);
  for (std::size_t i = 0; i < rc.size(); ++i)
    EXPECT_NEAR(se[i] - sc[i], re[i] - rc[i], 1e-12 * (1 + std::abs(re[i])));
}

namespace {

/// A texture-analyser curve to 1 mm at 20 mm/s that starts at its trigger (no approach
/// samples; the force there `trigger`) and ends its withdrawal with the seed still holding
/// soil (-6 mN), read through a load cell `offset` off.
Recording held_seed_compression(double trigger, double offset) {
  Recording r;
  r.kind = Kind::compression;
  r.file = "c.csv";
  r.trial = 1;
  r.probe_speed_mm_s = 20;
  r.max_depth_mm = 1.0;
  const double v = 0.02, depth = 1e-3;
  for (int i = 0; i <= 400; ++i) {
    const double t = i * 5e-4;
    const double d = t * v <= depth ? t * v : 2 * depth - t * v;
    double f = d > 0 ? trigger + 0.3 * std::pow(d / depth, 1.5) : 0.0;
    if (t * v <= depth && d == 0) f = trigger;
    if (t * v > depth && d < 0.5 * depth) f = -0.006;  // held on the way up and after
    r.time.push_back(t);
    r.displacement.push_back(d);
    r.force.push_back(f + offset);
  }
  return r;
}

}  // namespace

TEST(DiagnosisFull, CompressionWithoutApproachKeepsAHeldSeedsPull) {
  // The tail is not taken as the zero, so the force after detachment stays -6 mN instead of
  // being removed as an offset.
  const Recording r = held_seed_compression(0.0, 0.0);
  RecordingSet set;
  set.name = "held";
  set.recordings = {r, r};
  set.recordings[1].trial = 2;
  const FeatureSet fs = build_features(set, Holdout::none);
  const Feature& detached = fs.features.back();
  ASSERT_EQ(detached.phase, "detached");
  EXPECT_NEAR(detached.observed, -0.006, 1e-12);
}

TEST(DiagnosisFull, SlideRunsOneSeedEachArePooledPerCondition) {
  // A slide condition runs as one single-seed run per yaw (a run ends when its seed slips, so a
  // seed that slipped first cannot tumble on until the run stops as unstable); their slip
  // angles are pooled into the condition's mean, and a failed run leaves only its trial out.
  const RecordingSet set = synthesize(clean_spec());
  const FeatureSet fs = build_features(set, Holdout::none);
  const std::vector<ScenarioRun> runs = condition_runs(fs, clean_spec().truth, "t");
  std::size_t slide_ci = fs.conditions.size(), n_slide = 0;
  for (std::size_t i = 0; i < fs.conditions.size(); ++i)
    if (fs.conditions[i].kind == Kind::slide) slide_ci = i;
  ASSERT_LT(slide_ci, fs.conditions.size());
  std::vector<RecordingSet> sims(runs.size());
  const double angles[] = {40.0, 46.0, 55.0};
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const std::size_t ci = static_cast<std::size_t>(runs[i].condition);
    ASSERT_LT(ci, fs.conditions.size()) << runs[i].tag;
    EXPECT_EQ(runs[i].kind, fs.conditions[ci].kind) << runs[i].tag;
    Recording r = *fs.conditions[ci].fit.front();
    if (runs[i].kind == Kind::slide) {
      ASSERT_LT(n_slide, std::size(kSlideYawsDeg));
      const std::string yaw =
          "slide.spots_yaw_deg=[" + seedsim::io::format_double(kSlideYawsDeg[n_slide]) + "]";
      EXPECT_NE(std::find(runs[i].sets.begin(), runs[i].sets.end(), yaw), runs[i].sets.end());
      EXPECT_NE(std::find(runs[i].sets.begin(), runs[i].sets.end(), "slide.spots_x_mm=[0]"),
                runs[i].sets.end());
      r.angle_deg = {angles[n_slide++]};
    }
    sims[i].recordings.push_back(r);
  }
  EXPECT_EQ(n_slide, std::size(kSlideYawsDeg));
  const std::size_t f = fs.conditions[slide_ci].first_feature;
  EXPECT_NEAR(features_of_runs(fs, runs, sims)[f], (40.0 + 46.0 + 55.0) / 3.0, 1e-12);
  // the second seed's run failed: the other two remain
  for (std::size_t i = 0, k = 0; i < runs.size(); ++i)
    if (runs[i].kind == Kind::slide && k++ == 1) sims[i].recordings.clear();
  EXPECT_NEAR(features_of_runs(fs, runs, sims)[f], (40.0 + 55.0) / 2.0, 1e-12);
  // a held seed (censor_slide: the tilt it held to, 60 deg) has no row in a recording, so beside
  // seeds that slipped it is left out; when every seed held, the condition is their lower bound
  std::vector<RecordingSet> held = sims;
  std::vector<std::size_t> slide_runs;
  for (std::size_t i = 0; i < runs.size(); ++i)
    if (runs[i].kind == Kind::slide) slide_runs.push_back(i);
  ASSERT_EQ(slide_runs.size(), 3u);
  held[slide_runs[1]] = sims[slide_runs[0]];
  held[slide_runs[1]].recordings.front().angle_deg = {60.0};
  held[slide_runs[1]].recordings.front().censored = true;
  EXPECT_NEAR(features_of_runs(fs, runs, held)[f], (40.0 + 55.0) / 2.0, 1e-12);
  held[slide_runs[0]] = held[slide_runs[1]];  // the first seed held too (and comes first)
  EXPECT_NEAR(features_of_runs(fs, runs, held)[f], 55.0, 1e-12);
  held[slide_runs[2]] = held[slide_runs[1]];
  held[slide_runs[2]].recordings.front().angle_deg = {58.0};  // a shorter tilt held
  EXPECT_NEAR(features_of_runs(fs, runs, held)[f], (60.0 + 60.0 + 58.0) / 3.0, 1e-12);
  // the other conditions' features are those of their recordings
  std::vector<const Recording*> per;
  for (const Condition& c : fs.conditions) per.push_back(c.fit.front());
  const std::vector<double> ref = features_from_recordings(fs, per),
                            got = features_of_runs(fs, runs, sims);
  for (std::size_t i = 0; i < ref.size(); ++i)
    if (fs.features[i].kind != Kind::slide) {
      EXPECT_DOUBLE_EQ(got[i], ref[i]) << i;
    }
}

// Replicate scatter pooled over the conditions of a kind (features.cpp assign_scatter), by
// hand: a landing time whose two replicates happen to agree (s = 0.21 ms, one degree of
// freedom) is shrunk towards the landing time's scatter pooled over both drop heights, not left
// ten times below it; a feature with two degrees of freedom keeps its phase's target.
TEST(DiagnosisFull, ScatterIsPooledOverConditionsOfTheSameFeatureType) {
  EXPECT_FALSE(scatter_is_relative(Kind::drop, "landing time"));
  EXPECT_TRUE(scatter_is_relative(Kind::drop, "apex of bounce 1"));
  EXPECT_TRUE(scatter_is_relative(Kind::compression, "loading 0.4"));
  EXPECT_FALSE(scatter_is_relative(Kind::compression, "detached"));
  EXPECT_FALSE(scatter_is_relative(Kind::slide, "slip angle"));
  auto feature = [](const std::string& cond, Kind k, const std::string& phase,
                    const std::string& type, double floor, const std::vector<double>& v,
                    int n_holdout) {
    Feature f;
    f.condition = cond;
    f.kind = k;
    f.phase = phase;
    f.type = type;
    f.floor = floor;
    f.n_fit = static_cast<int>(v.size());
    double m = 0;
    for (double x : v) m += x / static_cast<double>(v.size());
    f.observed = m;
    f.n_holdout = n_holdout;
    return f;
  };
  const std::vector<std::vector<double>> reps = {
      {0.064, 0.066},    // drop 20 mm landing time: s^2 = 2e-6 s^2, 1 dof
      {0.0900, 0.0903},  // drop 40 mm landing time: s^2 = 4.5e-8 s^2, 1 dof
      {1.0, 1.2},        // compression A, loading 0.4: s^2 = 0.02 N^2 (rel. 0.016529), 1 dof
      {2.0, 2.1, 2.2},   // compression B, loading 0.4: s^2 = 0.01 N^2 (rel. 0.0022676), 2 dof
      {1e-4, -1e-4}};    // compression A, detached, mean 0: no type pool (one condition)
  std::vector<Feature> fs = {
      feature("drop 20 mm", Kind::drop, "flight", "landing time", 1e-5, reps[0], 1),
      feature("drop 40 mm", Kind::drop, "flight", "landing time", 1e-5, reps[1], 1),
      feature("compression A", Kind::compression, "loading", "loading 0.4", 1e-4, reps[2], 0),
      feature("compression B", Kind::compression, "loading", "loading 0.4", 1e-4, reps[3], 0),
      feature("compression A", Kind::compression, "detached", "detached", 1e-4, reps[4], 0)};
  std::vector<std::string> notes;
  assign_scatter(fs, reps, notes);
  // landing time, absolute: pooled excess ((2e-6 - 1e-10) + (4.5e-8 - 1e-10)) / 2 =
  // 1.02245e-6, target tau^2 = 1e-10 + 1.02245e-6; with 1 own dof and 4 prior dof,
  // var = (s^2 + 4 tau^2) / 5, times nu / (nu - 2) = 5 / 3
  EXPECT_NEAR(fs[0].sigma_single, 1.4247807e-3, 1e-9);
  EXPECT_NEAR(fs[1].sigma_single, 1.1740244e-3, 1e-9);
  EXPECT_NEAR(fs[1].sigma, 1.1740244e-3 / std::sqrt(2.0), 1e-9);
  EXPECT_NEAR(fs[1].sigma_holdout, 1.1740244e-3, 1e-9);
  // without the pool (its own phase alone) it was sqrt(4.5e-8 * 5 / 3) = 0.274 ms
  EXPECT_GT(fs[1].sigma_single, 4.0 * 2.7386e-4);
  // loading 0.4, relative, dof-weighted: (1 x 0.0165289 + 2 x 0.0022676) / 3 = 0.00702135
  // (floor^2 taken off each), tau^2 = 1e-8 + 0.00702135 m^2 for A (one dof)
  EXPECT_NEAR(fs[2].sigma_single, 0.13414344, 1e-7);  // (0.02 + 4 tau^2) / 5 x 5 / 3
  // B has two dof: its own phase's relative scatter stays the target, tau^2 = 1e-8 +
  // 0.0022676 x 2.1^2 = 0.01: (2 x 0.01 + 4 x 0.01) / 6 x 6 / 4 = 0.015
  EXPECT_NEAR(fs[3].sigma_single, 0.12247449, 1e-7);
  // detached: one condition, so its phase's relative scatter as before (mean within 3 floors
  // of 0: none), tau^2 = floor^2: (2e-8 + 4e-8) / 5 x 5 / 3 = 2e-8
  EXPECT_NEAR(fs[4].sigma_single, 1.4142136e-4, 1e-10);
  // the degrees of freedom of each variance: its own and the prior's 4
  EXPECT_EQ(fs[0].scatter_dof, 5.0);
  EXPECT_EQ(fs[3].scatter_dof, 6.0);
  const bool noted = std::any_of(notes.begin(), notes.end(), [](const std::string& n) {
    return n.find("landing time: replicate scatter pooled over 2 conditions") != std::string::npos;
  });
  EXPECT_TRUE(noted);
}

// On the full-scenario twin the two drop heights share their feature types, and the 40 mm
// landing time (two fitted replicates 0.2 ms apart) is no longer given a sigma a fifth of the
// 20 mm one's.
TEST(DiagnosisFull, FullTwinLandingTimesShareTheirScatter) {
  const FeatureSet fs = build_features(
      read_recording_set(std::filesystem::path(SEEDSIM_SOURCE_DIR) /
                         "src/diagnosis/examples/adhesion_concealed_full/recordings"),
      Holdout::replicates);
  std::vector<const Feature*> t;
  for (const Feature& f : fs.features)
    if (f.kind == Kind::drop && f.type == "landing time") t.push_back(&f);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_GT(t[1]->sigma_single, 0.5 * t[0]->sigma_single);
  EXPECT_GT(t[0]->sigma_single, 0.5 * t[1]->sigma_single);
}

// A compression without approach samples: the load cell's offset is the recorded minus the
// simulated force at first touch, added to every simulated feature of the condition (and
// nothing is done to a measured offset).
TEST(DiagnosisFull, UnmeasuredLoadCellOffsetIsTakenFromTheTouch) {
  // The held seed's curve (the load cell's zero not measured) read 2 mN off; its simulation is
  // the same curve without the offset. The offset is read at first touch, recorded minus
  // simulated, so the simulation's features come out as the recording's, the held seed's pull
  // included (an offset profiled over the features, as before 2026-12-25, would have taken the
  // pull for the zero).
  const double trigger = 0.001, offset = 0.002;
  const Recording r = held_seed_compression(trigger, 0.0);
  const Recording recorded = held_seed_compression(trigger, offset);
  RecordingSet set;
  set.name = "offset";
  set.recordings = {recorded, recorded};
  set.recordings[1].trial = 2;
  const FeatureSet fs = build_features(set, Holdout::none);
  ASSERT_EQ(fs.conditions.size(), 1u);
  ASSERT_TRUE(fs.conditions[0].unknown_offset);
  // the line through the samples to 0.03 mm, at touch: the trigger, the offset, and the
  // Hertzian rise's small line bias
  EXPECT_NEAR(fs.conditions[0].touch_observed, trigger + offset, 1e-3);
  const std::vector<double> sim = features_from_recordings(fs, {&r});
  ASSERT_EQ(sim.size(), fs.features.size());
  for (std::size_t f = 0; f < sim.size(); ++f)
    EXPECT_NEAR(sim[f], fs.features[f].observed, 1e-12) << fs.features[f].name;
  EXPECT_NEAR(fs.features.back().observed, -0.006 + offset, 1e-12);  // the held pull, kept
  // by hand: the offset is the touch difference, added to every feature of the condition
  FeatureSet one = fs;
  std::vector<double> raw(fs.features.size(), 0.01);
  touch_offsets(one, raw, {0.0005});
  EXPECT_NEAR(raw[0], 0.01 + fs.conditions[0].touch_observed - 0.0005, 1e-15);
  // a measured offset (approach samples) or no simulated touch: nothing added
  std::vector<double> same(fs.features.size(), 0.01);
  touch_offsets(one, same, {std::nan("")});
  EXPECT_EQ(same[0], 0.01);
  one.conditions[0].unknown_offset = false;
  touch_offsets(one, same, {0.0005});
  EXPECT_EQ(same[0], 0.01);
  EXPECT_THROW(touch_offsets(one, same, {}), std::invalid_argument);
}

// A single-seed slide run whose seed held writes no data row, only "# trial 1: no slip up to
// 60 deg": run_scenarios reads it as censored at 60 deg instead of a failed run (a fake slide
// executable stands in for the scenario).
TEST(DiagnosisFull, SlideRunWithoutSlipIsCensoredNotFailed) {
  const std::filesystem::path root = fake_slide_bin(
      "h6_fake_bin", "# trial 1: no slip up to 60.000000 deg\\ntrial,slip_angle_deg\\n");
  ScenarioRunner r;
  r.bin_dir = root;
  r.work = root / "work";
  r.jobs = 1;
  ScenarioRun run;
  run.kind = Kind::slide;
  run.tag = "held";
  std::vector<std::string> failures;
  const std::vector<RecordingSet> out = run_scenarios(r, {run}, &failures);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_TRUE(failures[0].empty()) << failures[0];
  ASSERT_EQ(out[0].recordings.size(), 1u);
  EXPECT_EQ(out[0].recordings[0].angle_deg, std::vector<double>{60.0});
  EXPECT_TRUE(out[0].recordings[0].censored);
}

namespace {

/// A fake repose executable: the angle is 20 deg + 100 x seed_soil.static_friction + 0.5 deg x
/// (repose.fill_seed - 1002), so three fills from 1001 give the mean 20 + 100 mu with an SD of
/// 0.5 deg; every command line goes to <out>/args.txt.
std::filesystem::path fake_repose_bin(const std::string& name) {
  return fake_scenario(
      name, "repose",
      "#!/bin/sh\nall=\"$*\"\nmu=0\nfill=1001\n"
      "while [ $# -gt 0 ]; do\n"
      "  case \"$1\" in\n"
      "    --out) out=$2; shift ;;\n"
      "    --set) case \"$2\" in\n"
      "        seed_soil.static_friction=*) mu=${2#*=} ;;\n"
      "        repose.fill_seed=*) fill=${2#*=} ;;\n"
      "      esac; shift ;;\n"
      "  esac; shift\n"
      "done\n"
      "mkdir -p \"$out/recording\"\necho \"$all\" > \"$out/args.txt\"\n"
      "a=$(awk -v m=\"$mu\" -v f=\"$fill\" 'BEGIN { printf \"%.6f\", 20 + 100 * m + 0.5 * (f - "
      "1002) }')\n"
      "printf '[experiment]\\nname = \"fake\"\\nseed = \"fake\"\\n\\n[[recording]]\\n"
      "kind = \"repose\"\\n"
      "file = \"repose.csv\"\\ncylinder_diameter_mm = 30.0\\nlift_speed_mm_min = 6000.0\\n"
      "seed_mass_kg = 0.00248\\nsoil_mass_kg = 0.00331\\n' > "
      "\"$out/recording/experiment.toml\"\n"
      "printf 'trial,angle_deg\\n1,%s\\n' \"$a\" > \"$out/recording/repose.csv\"\n");
}

Recording repose_recording(const std::string& file, double seed_kg, double soil_kg,
                           const std::vector<double>& angles) {
  Recording r;
  r.kind = Kind::repose;
  r.file = file;
  r.cylinder_diameter_mm = 30.0;
  r.lift_speed_mm_min = 6000.0;
  r.seed_mass_kg = seed_kg;
  r.soil_mass_kg = soil_kg;
  for (std::size_t i = 0; i < angles.size(); ++i) r.trials.push_back(static_cast<int>(i) + 1);
  r.angle_deg = angles;
  return r;
}

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::string all;
  for (std::string l; std::getline(in, l);) all += l + "\n";
  return all;
}

}  // namespace

// A run goes to its folder (ScenarioRun::dir, named by the parameter set in diagnose --full)
// with its tag beside it, and a later call with the same command reuses it whatever its tag.
TEST(DiagnosisFull, ScenarioRunsGoToTheirFolderAndAreReusedWhateverTheirTag) {
  const std::filesystem::path root = fake_slide_bin(
      "h6_fake_dir_bin", "trial,slip_angle_deg\\n1,21.5\\n", "echo ran >> \"$out/../count.txt\"\n");
  ScenarioRunner r;
  r.bin_dir = root;
  r.work = root / "work";
  r.jobs = 1;
  std::filesystem::remove_all(r.work);
  ScenarioRun run;
  run.kind = Kind::slide;
  run.tag = "test_p7_4_slide";
  run.dir = "p0123456789abcdef_4_slide";
  run.sets = {"seed_soil.static_friction=0.3"};
  EXPECT_EQ(run_scenarios(r, {run}).at(0).recordings.at(0).angle_deg, std::vector<double>{21.5});
  EXPECT_FALSE(std::filesystem::exists(r.work / run.tag));
  EXPECT_EQ(slurp(r.work / run.dir / "tag.txt"), "test_p7_4_slide\n");
  run.tag = "test_profile_p31_4_slide";  // another stage asks for the same set
  EXPECT_EQ(run_scenarios(r, {run}).at(0).recordings.at(0).angle_deg, std::vector<double>{21.5});
  EXPECT_EQ(slurp(r.work / "count.txt"), "ran\n");  // run once
  EXPECT_EQ(slurp(r.work / run.dir / "tag.txt"), "test_profile_p31_4_slide\n");
  run.sets = {"seed_soil.static_friction=0.4"};  // another command in that folder: run again
  run_scenarios(r, {run});
  EXPECT_EQ(slurp(r.work / "count.txt"), "ran\nran\n");
  run.dir.clear();  // no folder: the tag is the folder
  run_scenarios(r, {run});
  EXPECT_TRUE(std::filesystem::exists(r.work / run.tag / "recording"));
  EXPECT_FALSE(std::filesystem::exists(r.work / run.tag / "tag.txt"));
}

// The repose recordings are a held-out experiment of diagnose --full: the repose scenario runs
// at each recording's conditions on fresh fills with the baseline fit and the final parameters,
// and Welch's test compares each side with the recorded trials (a fake repose executable).
TEST(DiagnosisFull, ReposeRecordingsAreComparedAsAHeldOutExperiment) {
  const std::filesystem::path root = fake_repose_bin("h6_fake_repose");
  auto set = std::make_shared<RecordingSet>();
  set->recordings.push_back(
      repose_recording("repose.csv", 0.00248, 0.00331, {30.2, 29.6, 30.4, 29.8}));
  // the paper's 0.35 kg mix: run at the preset's own size
  set->recordings.push_back(repose_recording("repose_paper.csv", 0.15, 0.20, {50.1, 49.7, 50.4}));
  Diagnosis d;
  d.features.source = set;
  d.rounds.push_back(Round{});
  d.rounds.front().base.model.params.static_friction = 0.3;  // baseline: 50 deg
  d.final_fit.model.params.static_friction = 0.1;            // final: 30 deg
  d.accepted = {"normal_adhesion"};
  ScenarioRunner r;
  r.bin_dir = root;
  r.work = root / "work";
  r.jobs = 2;
  check_repose(d, r);
  const ReposeCheck& c = d.repose;
  ASSERT_TRUE(c.done);
  EXPECT_TRUE(c.two_points);
  EXPECT_EQ(c.runs_per_point, 3);
  EXPECT_EQ(c.runs, 12);  // 2 recordings x 2 points x 3 fills
  ASSERT_EQ(c.conditions.size(), 2u);
  const ReposeCondition& a = c.conditions[0];
  EXPECT_FALSE(a.scaled);
  EXPECT_DOUBLE_EQ(a.lift_speed_mm_s, 100.0);  // 6000 mm/min
  ASSERT_EQ(a.baseline.runs_deg.size(), 3u);
  EXPECT_NEAR(a.baseline.runs_deg[0], 49.5, 1e-6);
  EXPECT_NEAR(a.baseline.runs_deg[2], 50.5, 1e-6);
  EXPECT_NEAR(a.final_side.runs_deg[1], 30.0, 1e-6);
  // by hand: recorded mean 30.0, sd sqrt(0.4/3); runs' mean 50 (baseline) and 30 (final), sd 0.5
  EXPECT_NEAR(a.baseline.test.mean_a, 30.0, 1e-12);
  EXPECT_NEAR(a.baseline.test.diff, 20.0, 1e-6);
  const double se = std::sqrt(0.4 / 3.0 / 4.0 + 0.25 / 3.0);
  EXPECT_NEAR(a.baseline.test.t, 20.0 / se, 1e-4);
  EXPECT_LT(a.baseline.test.p, 1e-3);
  EXPECT_NEAR(a.final_side.test.t, 0.0, 1e-4);
  // what the test can see: (z_0.995 + z_0.8) x se at alpha 0.01 and power 0.8
  EXPECT_NEAR(a.smallest_detectable_deg, (2.5758293035489 + 0.8416212335729) * se, 1e-4);
  EXPECT_NE(c.sentence.find("smallest detectable difference 1.2 deg"), std::string::npos)
      << c.sentence;
  EXPECT_GT(a.final_side.test.p, 0.9);
  // the runs carry the recording's conditions, each its own fill, one trial
  const std::string args = slurp(root / "work" / "baseline_1_fill1002" / "args.txt");
  for (const char* key : {"repose.cylinder_diameter_mm=30", "repose.lift_speed_mm_s=100",
                          "repose.seed_mass_g=2.48", "repose.soil_mass_g=3.31", "repose.trials=1",
                          "repose.fill_seed=1002", "seed_soil.static_friction=0.3"})
    EXPECT_NE(args.find(key), std::string::npos) << key << " in " << args;
  // the heavy mix: the preset's own conditions, and a note that says so
  const ReposeCondition& b = c.conditions[1];
  EXPECT_TRUE(b.scaled);
  const std::string args2 = slurp(root / "work" / "final_2_fill1001" / "args.txt");
  EXPECT_EQ(args2.find("repose.cylinder_diameter_mm"), std::string::npos) << args2;
  EXPECT_EQ(args2.find("repose.soil_mass_g"), std::string::npos) << args2;
  ASSERT_FALSE(c.notes.empty());
  EXPECT_NE(c.notes.front().find("repose_paper.csv"), std::string::npos) << c.notes.front();
  EXPECT_NE(c.notes.front().find("350"), std::string::npos) << c.notes.front();
  // the paper-size recording agrees with the baseline (50 deg) and not the final: so the
  // verdict is "neither agrees" as a whole, with the shift of the change
  EXPECT_GT(b.baseline.test.p, 0.05);
  EXPECT_LT(b.final_side.test.p, 1e-3);
  EXPECT_NE(c.sentence.find("neither agrees"), std::string::npos) << c.sentence;
  EXPECT_NE(c.sentence.find("by -20.0 deg"), std::string::npos) << c.sentence;

  // one recording alone: the final parameters agree, the baseline does not
  set->recordings.pop_back();
  check_repose(d, r);
  EXPECT_EQ(d.repose.runs, 6);
  EXPECT_NE(d.repose.sentence.find("the final parameters agree with the repose recordings and "
                                   "the baseline does not"),
            std::string::npos)
      << d.repose.sentence;
  // nothing accepted: the baseline alone
  d.accepted.clear();
  d.final_fit.model.params.static_friction = 0.3;
  check_repose(d, r);
  EXPECT_FALSE(d.repose.two_points);
  EXPECT_EQ(d.repose.runs, 3);
  EXPECT_NE(d.repose.sentence.find("the model does NOT agree"), std::string::npos)
      << d.repose.sentence;
  // no repose executable: the diagnosis stands, the check says why
  ScenarioRunner none = r;
  none.bin_dir = root / "nowhere";
  check_repose(d, none);
  EXPECT_TRUE(d.repose.done);
  EXPECT_EQ(d.repose.runs, 0);
  EXPECT_NE(d.repose.sentence.find("not compared"), std::string::npos) << d.repose.sentence;
  // no repose recording: nothing runs
  set->recordings.clear();
  check_repose(d, r);
  EXPECT_FALSE(d.repose.done);
}

namespace {

/// A stand-in for the full scenarios in the axis-scan tests: four features, each reading one
/// parameter (surface energy, 100 x rolling friction, tangential multiplier, static friction),
/// recorded at the truth 2.7 J/m^2, no rolling friction, multiplier 1, friction 0.10. Counts
/// the calls and the points asked for.
struct StubFull {
  int calls = 0;
  std::vector<std::size_t> sizes;
  std::vector<std::vector<double>> operator()(const std::vector<ModelParams>& ps,
                                              const std::string&) {
    ++calls;
    sizes.push_back(ps.size());
    std::vector<std::vector<double>> out;
    for (const ModelParams& p : ps)
      out.push_back({p.surface_energy, 100.0 * p.rolling_friction, p.tangential_multiplier,
                     p.static_friction});
    return out;
  }
};

FeatureSet stub_features(const std::vector<double>& observed) {
  FeatureSet fs;
  const double sigma[] = {0.3, 1.0, 0.1, 0.05};
  for (std::size_t i = 0; i < observed.size(); ++i) {
    Feature f;
    f.observed = observed[i];
    f.sigma = sigma[i];
    f.n_fit = 1;
    fs.features.push_back(f);
  }
  return fs;
}

/// The reduced stage's first round as on the 5-replicate full twin: rolling_resistance and
/// tangential_stiffness screened (rolling refitted), normal_adhesion only weakly indicated,
/// with friction raised by 0.2 per 0.3 J/m^2 standing in for it.
Round stub_round() {
  Round r;
  Candidate ad;
  ad.name = "normal_adhesion";
  ad.parameter = "surface_energy";
  ad.z = -2.6;
  ad.estimate = 0.0;
  ad.mde = 0.3;
  ad.compensation = {{"static_friction", "-", 0.2}};
  Candidate ro;
  ro.name = "rolling_resistance";
  ro.parameter = "rolling_friction";
  ro.null_value = 0.0;
  ro.z = 11;
  ro.estimate = 0.01;
  ro.mde = 0.002;
  ro.screened = true;
  ro.scan_gain = 50;
  Candidate ta;
  ta.name = "tangential_stiffness";
  ta.parameter = "tangential_multiplier";
  ta.null_value = 1.0;
  ta.z = -12;
  ta.estimate = -0.3;
  ta.mde = 0.05;
  ta.screened = true;
  ta.scan_gain = 30;
  Candidate ai;  // no full-scenario counterpart: never scanned
  ai.name = "air_drag";
  ai.parameter = "drag_area";
  ai.estimate = 1e-5;
  ai.mde = 1e-5;
  ai.screened = true;
  ai.scan_gain = 100;
  r.candidates = {ad, ro, ta, ai};
  Refit rf;
  rf.name = "rolling_resistance";
  rf.phi = 0.02;
  r.refits = {rf};
  r.accepted = "rolling_resistance";
  return r;
}

ModelParams stub_centre() {
  ModelParams p;
  p.surface_energy = 0.0;
  p.rolling_friction = 0.0;
  p.tangential_multiplier = 1.0;
  p.static_friction = 0.9;  // standing in for the adhesion
  return p;
}

}  // namespace

// The full stage's axis scans do not trust the reduced stage's choice: every candidate with a
// full-scenario counterpart is scanned, and the first centre is the lowest full-scenario point
// of all, here on the adhesion axis although the reduced stage screened (and accepted) rolling
// friction and tangential stiffness and not adhesion.
TEST(DiagnosisFull, AxisScanStartsFromTheLowestFullCurveNotTheReducedChoice) {
  const FeatureSet fs = stub_features({2.7, 0.0, 1.0, 0.10});
  StubFull stub;
  const AxisScans sc = scan_mechanism_axes(
      fs, stub_round(), stub_centre(),
      [&](const std::vector<ModelParams>& ps, const std::string& t) { return stub(ps, t); });
  ASSERT_EQ(sc.scans.size(), 3u);  // air_drag has no counterpart
  EXPECT_EQ(sc.scans[0].mechanism, "normal_adhesion");
  EXPECT_EQ(sc.scans[1].mechanism, "rolling_resistance");
  EXPECT_EQ(sc.scans[2].mechanism, "tangential_stiffness");
  ASSERT_EQ(sc.chosen, 0);
  // adhesion from its smallest detectable effect 0.3, doubled: 0.6, 1.2, 2.4, 4.8; the lowest
  // at 2.4 with friction lowered to its 5 % margin 0.094 (the compensation undone)
  const FullAxisScan& ad = sc.scans[0];
  ASSERT_EQ(ad.points.size(), 5u);
  EXPECT_EQ(ad.best, 3);
  EXPECT_TRUE(ad.stopped.empty());
  EXPECT_NEAR(ad.points[1].params.surface_energy, 0.6, 1e-12);
  EXPECT_NEAR(ad.points[1].params.static_friction, 0.5, 1e-12);
  EXPECT_NEAR(sc.centre.surface_energy, 2.4, 1e-12);
  EXPECT_NEAR(sc.centre.static_friction, 0.02 + 0.05 * 1.48, 1e-12);
  EXPECT_EQ(sc.centre.rolling_friction, 0.0);
  for (std::size_t k = 1; k < ad.points.size(); ++k)
    EXPECT_LT(ad.points[k].chi2, ad.points[0].chi2);
  // rolling friction from its refit 0.02 (0.04, 0.08): worse than the baseline twice in a
  // row, stopped there
  const FullAxisScan& ro = sc.scans[1];
  ASSERT_EQ(ro.points.size(), 3u);
  EXPECT_NEAR(ro.points[1].params.rolling_friction, 0.04, 1e-12);
  EXPECT_NEAR(ro.points[2].params.rolling_friction, 0.08, 1e-12);
  EXPECT_EQ(ro.stopped, "chi2 rose twice");
  EXPECT_GT(ro.points[1].chi2, ro.points[0].chi2);
  EXPECT_GT(ro.points[2].chi2, ro.points[1].chi2);
  // tangential multiplier down from 1 by its signed estimate (0.4, then 0.2 at its bound)
  const FullAxisScan& ta = sc.scans[2];
  ASSERT_EQ(ta.points.size(), 3u);
  EXPECT_NEAR(ta.points[1].params.tangential_multiplier, 0.4, 1e-12);
  EXPECT_NEAR(ta.points[2].params.tangential_multiplier, 0.2, 1e-12);
  EXPECT_EQ(ta.stopped, "at its bound");
  // every curve starts at the same baseline point, chi2 on the same features
  EXPECT_NEAR(ad.points[0].chi2, 81.0 + 256.0, 1e-9);
  EXPECT_EQ(ro.points[0].chi2, ad.points[0].chi2);
  // the scans run side by side: the baseline with each first value, then each second value,
  // then adhesion alone
  ASSERT_EQ(stub.calls, 4);
  EXPECT_EQ(stub.sizes[0], 4u);
  EXPECT_EQ(stub.sizes[1], 3u);
  EXPECT_EQ(stub.sizes[2], 1u);
}

// Where no scan point fits the full scenarios better than the reduced baseline fit, the
// baseline stays the first centre.
TEST(DiagnosisFull, AxisScanKeepsTheBaselineWhenNoPointIsLower) {
  const FeatureSet fs = stub_features({0.0, 0.0, 1.0, 0.9});  // recorded at the baseline itself
  StubFull stub;
  const AxisScans sc = scan_mechanism_axes(
      fs, stub_round(), stub_centre(),
      [&](const std::vector<ModelParams>& ps, const std::string& t) { return stub(ps, t); });
  ASSERT_EQ(sc.scans.size(), 3u);
  EXPECT_EQ(sc.chosen, -1);
  EXPECT_EQ(sc.centre.surface_energy, 0.0);
  EXPECT_EQ(sc.centre.static_friction, 0.9);
  for (const FullAxisScan& a : sc.scans) {
    EXPECT_EQ(a.points.size(), 3u) << a.mechanism;  // each rose at its first two values
    EXPECT_EQ(a.best, 0) << a.mechanism;
  }
  EXPECT_EQ(stub.calls, 2);
  // nor where the lowest point is lower by less than 1 (noise): rolling friction recorded at
  // 0.021, so its scan's 0.04 gains 0.8 on the baseline (4.41 -> 3.61) and is not taken
  StubFull stub2;
  const FeatureSet near = stub_features({0.0, 2.1, 1.0, 0.9});
  const AxisScans sn = scan_mechanism_axes(
      near, stub_round(), stub_centre(),
      [&](const std::vector<ModelParams>& ps, const std::string& t) { return stub2(ps, t); });
  ASSERT_EQ(sn.scans.size(), 3u);
  EXPECT_EQ(sn.scans[1].best, 1);
  EXPECT_NEAR(sn.scans[1].points[0].chi2 - sn.scans[1].points[1].chi2, 0.8, 1e-9);
  EXPECT_EQ(sn.chosen, -1);
  EXPECT_EQ(sn.centre.rolling_friction, 0.0);
}

// A concealed mechanism's full-scenario curve can rise before it falls: the scan goes on past
// a single rise and finds the lowest point further out (the rule stops a scan only after two
// rises in a row).
TEST(DiagnosisFull, AxisScanGoesOnPastASingleRise) {
  FeatureSet fs = stub_features({2.7, 0.0, 1.0, 0.10});
  Feature bump;  // reads 16 at 0.6 J/m^2 and nothing far from it: a bump on the way out
  bump.observed = 0.0;
  bump.sigma = 1.0;
  bump.n_fit = 1;
  fs.features.push_back(bump);
  StubFull stub;
  const AxisScans sc = scan_mechanism_axes(
      fs, stub_round(), stub_centre(),
      [&](const std::vector<ModelParams>& ps, const std::string& t) {
        std::vector<std::vector<double>> out = stub(ps, t);
        for (std::size_t i = 0; i < ps.size(); ++i)
          out[i].push_back(16.0 * std::exp(-std::pow((ps[i].surface_energy - 0.6) / 0.2, 2)));
        return out;
      });
  const FullAxisScan& ad = sc.scans[0];
  ASSERT_EQ(ad.points.size(), 5u);
  EXPECT_GT(ad.points[1].chi2, ad.points[0].chi2);  // the rise at 0.6
  EXPECT_LT(ad.points[2].chi2, ad.points[1].chi2);
  EXPECT_EQ(sc.chosen, 0);
  EXPECT_NEAR(sc.centre.surface_energy, 2.4, 1e-12);
}

// The profiled scan. The recordings read adhesion directly (a pull-off, 2.7 J/m^2), the slip
// angle as friction + 0.1 x surface energy and the bounce as restitution - 0.05 x surface
// energy (truth: friction 0.10, restitution 0.70). The baseline fit without adhesion stands
// friction in for it (0.37) and restitution (0.565), and the reduced stage's compensation is
// wrong for the full scenarios (restitution up by 0.1 and friction down by only 0.02 per 0.3
// J/m^2): undone along that straight line, restitution reaches its margin and friction stays
// far too high, so every start fits badly. One Gauss-Newton step with the Jacobian taken at
// the baseline brings each value's friction and restitution to their best fit there (exact
// here: the stub is linear), and the lowest point is the truth's trade-off at 2.4 J/m^2.
TEST(DiagnosisFull, AxisScanProfilesTheOtherParametersOnTheFullScenarios) {
  FeatureSet fs;
  const double obs[] = {2.7, 0.10 + 0.27, 0.70 - 0.135}, sig[] = {0.3, 0.01, 0.01};
  for (int i = 0; i < 3; ++i) {
    Feature f;
    f.observed = obs[i];
    f.sigma = sig[i];
    f.n_fit = 1;
    fs.features.push_back(f);
  }
  int calls = 0;
  std::vector<std::size_t> sizes;
  auto stub = [&](const std::vector<ModelParams>& ps, const std::string&) {
    ++calls;
    sizes.push_back(ps.size());
    std::vector<std::vector<double>> out;
    for (const ModelParams& p : ps)
      out.push_back({p.surface_energy, p.static_friction + 0.1 * p.surface_energy,
                     p.restitution - 0.05 * p.surface_energy});
    return out;
  };
  Round r;
  r.base.free = {"effective_modulus", "restitution", "static_friction"};
  Candidate ad;
  ad.name = "normal_adhesion";
  ad.parameter = "surface_energy";
  ad.estimate = 0.0;
  ad.mde = 0.3;
  ad.compensation = {{"static_friction", "-", 0.02}, {"restitution", "-", -0.1}};
  r.candidates = {ad};
  ModelParams c;
  c.surface_energy = 0.0;
  c.static_friction = 0.40;  // not even the best fit without adhesion (0.37): the baseline is
  c.restitution = 0.565;     // profiled too
  const AxisScans sc = scan_mechanism_axes(fs, r, c, stub);
  ASSERT_EQ(sc.scans.size(), 1u);
  const FullAxisScan& s = sc.scans[0];
  EXPECT_EQ(s.profiled_parameters, (std::vector<std::string>{"restitution", "static_friction"}));
  ASSERT_EQ(s.points.size(), 5u);  // the baseline, 0.6, 1.2, 2.4, 4.8
  EXPECT_TRUE(s.points[0].profiled);
  EXPECT_NEAR(s.points[0].params.static_friction, 0.37, 1e-9);
  EXPECT_NEAR(s.points[0].chi2, 81.0, 1e-6);
  EXPECT_NEAR(s.points[0].chi2_start, 81.0 + 9.0, 1e-6);
  // the first start: the compensation undone from the baseline, within the ranges
  EXPECT_NEAR(s.points[1].start.static_friction, 0.40 - 0.04, 1e-12);
  EXPECT_NEAR(s.points[1].start.restitution, 0.565 + 0.2, 1e-12);
  for (std::size_t k = 1; k < 4; ++k) {
    const FullScanPoint& p = s.points[k];
    const double se = p.params.surface_energy;
    EXPECT_TRUE(p.profiled) << k;
    EXPECT_NEAR(p.params.static_friction, 0.37 - 0.1 * se, 1e-9) << k;
    EXPECT_NEAR(p.params.restitution, 0.565 + 0.05 * se, 1e-9) << k;
    EXPECT_NEAR(p.chi2, std::pow((2.7 - se) / 0.3, 2), 1e-6) << k;
    EXPECT_GT(p.chi2_start, p.chi2 + 100.0) << k;
  }
  // at 4.8 J/m^2 friction would have to go below its range's margin (0.37 - 0.48): it stops
  // at the margin 0.094 and the point fits worse than 2.4
  EXPECT_NEAR(s.points[4].params.static_friction, 0.02 + 0.05 * 1.48, 1e-9);
  EXPECT_EQ(s.best, 3);
  EXPECT_EQ(sc.chosen, 0);
  EXPECT_NEAR(sc.centre.surface_energy, 2.4, 1e-12);
  EXPECT_NEAR(sc.centre.static_friction, 0.13, 1e-9);
  EXPECT_NEAR(sc.centre.restitution, 0.685, 1e-9);
  // runs: the baseline, its two finite differences and the first start; the profiled
  // baseline with the first profiled point; then the starts of the next values and their
  // profiled points
  ASSERT_EQ(calls, 8);
  EXPECT_EQ(sizes[0], 4u);
  EXPECT_EQ(sizes[1], 2u);
  for (int i = 2; i < 8; ++i) EXPECT_EQ(sizes[static_cast<std::size_t>(i)], 1u);
}

// The full-scenario test's runs (FullStageOptions::test_beds): the same runs on another soil bed
// (bed.seed, its own tags, nothing else changed), their mean per feature (a feature any run
// lacks is missing), and sigmas whose part for the run's own scatter is divided by the number of
// runs averaged, by hand.
TEST(DiagnosisFull, TestRunsDrawFreshBedsAndAverageTheirScatter) {
  const RecordingSet set = synthesize(clean_spec());
  const FeatureSet fs = build_features(set, Holdout::none);
  const ModelParams p = clean_spec().truth;
  const std::vector<ScenarioRun> nominal = condition_runs(fs, p, "t");
  const std::vector<ScenarioRun> bed = condition_runs(fs, p, "t", kTestBedSeed + 2);
  ASSERT_EQ(bed.size(), nominal.size());
  for (std::size_t i = 0; i < bed.size(); ++i) {
    EXPECT_NE(bed[i].tag.find("_bed1003"), std::string::npos) << bed[i].tag;
    EXPECT_EQ(nominal[i].tag.find("_bed"), std::string::npos) << nominal[i].tag;
    EXPECT_EQ(std::count_if(nominal[i].sets.begin(), nominal[i].sets.end(),
                            [](const std::string& s) { return s.rfind("bed.seed=", 0) == 0; }),
              0);
    std::vector<std::string> rest = bed[i].sets;
    const auto it = std::find(rest.begin(), rest.end(), "bed.seed=1003");
    ASSERT_NE(it, rest.end()) << bed[i].tag;
    rest.erase(it);
    EXPECT_EQ(rest, nominal[i].sets) << bed[i].tag;
    EXPECT_EQ(bed[i].condition, nominal[i].condition);
  }

  const double nan = std::nan("");
  const std::vector<double> m = mean_of_runs({{1.0, 2.0, nan}, {3.0, 4.0, 5.0}});
  ASSERT_EQ(m.size(), 3u);
  EXPECT_DOUBLE_EQ(m[0], 2.0);
  EXPECT_DOUBLE_EQ(m[1], 3.0);
  EXPECT_TRUE(std::isnan(m[2]));
  EXPECT_THROW(mean_of_runs({{1.0}, {1.0, 2.0}}), std::invalid_argument);

  // sigma of the fitted mean 0.3, one replicate's scatter 0.4: a single run is compared with
  // sigma hypot(0.3, 0.4) = 0.5; the mean of 4 runs with sqrt(0.3^2 + 0.4^2 / 4). The held-out
  // replicate (scatter 0.4) against one run: hypot(0.4, 0.4); against 4: sqrt(0.16 + 0.04).
  FeatureSet one = fs;
  Feature& f = one.features.front();
  f.sigma_single = 0.4;
  f.sigma = 0.5;
  f.n_holdout = 1;
  f.sigma_holdout = std::hypot(0.4, 0.4);
  const FeatureSet four = averaged_over_runs(one, 4);
  EXPECT_NEAR(four.features.front().sigma, std::sqrt(0.09 + 0.04), 1e-12);
  EXPECT_NEAR(four.features.front().sigma_holdout, std::sqrt(0.2), 1e-12);
  EXPECT_NEAR(averaged_over_runs(one, 1).features.front().sigma, 0.5, 1e-12);
  EXPECT_THROW(averaged_over_runs(one, 0), std::invalid_argument);
  // a feature every bed gave bit for bit (the ci slide's plane): its runs are one draw, and its
  // sigma stays as the single run's
  std::vector<char> same(one.features.size(), 0);
  same.front() = 1;
  EXPECT_NEAR(averaged_over_runs(one, 4, &same).features.front().sigma, 0.5, 1e-12);
  std::vector<char> wrong(one.features.size() + 1, 0);
  EXPECT_THROW(averaged_over_runs(one, 4, &wrong), std::invalid_argument);
  // a search on 2 beds: sigma sqrt(0.3^2 + 0.4^2 / 2); its test on 4 beds takes the run part
  // to 0.4^2 / 4 whatever the search averaged, and a slide's runs count once in the search
  FeatureSet two = one;
  two.features.front().sigma = std::sqrt(0.09 + 0.08);
  EXPECT_NEAR(averaged_over_runs(two, 4, nullptr, 2).features.front().sigma, std::sqrt(0.09 + 0.04),
              1e-12);
  EXPECT_NEAR(averaged_over_runs(two, 4, &same, 2).features.front().sigma, std::sqrt(0.17), 1e-12);
  EXPECT_EQ(runs_in_mean(Kind::compression, 2), 2);
  EXPECT_EQ(runs_in_mean(Kind::drop, 3), 3);
  EXPECT_EQ(runs_in_mean(Kind::slide, 3), 1);
  EXPECT_EQ(runs_in_mean(Kind::drop, 0), 1);
}

// When the corrected surrogate accepts nothing, the full runs themselves can name a mechanism
// for the full-scenario test: the best point with one mechanism the user's model leaves off
// against the best with none, their chi^2 difference read as a likelihood ratio, by hand.
TEST(DiagnosisFull, FullRunsNameAMechanismTheSurrogateMissed) {
  ModelParams none;  // every mechanism at its null; plasticity is the user's own
  none.plasticity_ratio = 0.5;
  ModelParams ad = none;
  ad.surface_energy = 1.0;
  ModelParams ta = none;
  ta.tangential_multiplier = 0.5;
  ModelParams both = ad;
  both.tangential_multiplier = 0.5;
  ModelParams other = none;  // the user's own mechanism moved: still a point without any
  other.plasticity_ratio = 0.6;
  const std::vector<std::string> user = {"plasticity"};
  // adhesion 40 against 50: LRT 10, chi-bar-square p = P(chi2_1 > 10) / 2 = 7.8e-4 < 0.01; a
  // point with two mechanisms on does not count (10 would win)
  EXPECT_EQ(mechanism_the_full_runs_show(
                {{none, 50.0}, {other, 52.0}, {ad, 40.0}, {ta, 48.0}, {both, 10.0}}, user, 0.01),
            "normal_adhesion");
  EXPECT_NEAR(chibar2_p(10.0), 0.5 * std::erfc(std::sqrt(10.0 / 2.0)), 1e-12);
  // the best without is the lowest of them: 44 against 40 gives LRT 4, p 0.023
  EXPECT_EQ(mechanism_the_full_runs_show({{none, 50.0}, {other, 44.0}, {ad, 40.0}}, user, 0.01),
            "");
  EXPECT_EQ(mechanism_the_full_runs_show({{none, 50.0}, {other, 44.0}, {ad, 40.0}}, user, 0.05),
            "normal_adhesion");
  // two that pass: the lower chi^2 is named; the tangential multiplier moves either way, so
  // chi-square with one degree of freedom
  EXPECT_EQ(mechanism_the_full_runs_show({{none, 50.0}, {ad, 38.0}, {ta, 36.0}}, user, 0.01),
            "tangential_stiffness");
  // nothing to compare with: no point without a mechanism, or none with one
  EXPECT_EQ(mechanism_the_full_runs_show({{ad, 10.0}, {ta, 12.0}}, user, 0.01), "");
  EXPECT_EQ(mechanism_the_full_runs_show({{none, 50.0}, {both, 1.0}}, user, 0.01), "");
  // with plasticity not the user's, moving it counts as a mechanism
  ModelParams bare = none;
  bare.plasticity_ratio = 0.0;
  EXPECT_EQ(mechanism_the_full_runs_show({{bare, 50.0}, {other, 20.0}}, {}, 0.01), "plasticity");
  EXPECT_EQ(mechanism_the_full_runs_show({{none, 50.0}, {other, 20.0}}, {}, 0.01), "");
}

// A search on several beds needs a seeded search bed: bed 0 is the scenarios' default (seed 1),
// which the next bed, seed 1, would repeat. Refused before any run, naming the options.
TEST(DiagnosisFull, SearchOnSeveralBedsNeedsASeededSearchBed) {
  ScenarioRunner r;
  r.bed = 0;
  r.bin_dir = "/nonexistent";
  FullStageOptions so;
  so.search_beds = 2;
  try {
    diagnose_with_full_scenarios(Diagnosis{}, r, DiagnoseOptions{}, so);
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--search-beds 2"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("--search-bed"), std::string::npos) << e.what();
  }
}

TEST(DiagnosisFull, NoisySlopesOfEventsShrinkTowardsTheReducedModel) {
  // which features a run decides by an event
  Feature f;
  f.kind = Kind::compression;
  EXPECT_FALSE(event_driven(f));
  f.kind = Kind::drop;
  EXPECT_TRUE(event_driven(f));
  f.kind = Kind::slide;
  EXPECT_TRUE(event_driven(f));

  // by hand: four slopes with noise 1 (sum z^2 = 14) and one without noise, kept
  std::vector<double> s = {3, -1, 2, 0, 7}, n = {1, 1, 1, 1, 0};
  const double c = shrink_noisy_slopes(s, n);
  EXPECT_NEAR(c, 1.0 - 2.0 / 14.0, 1e-15);
  EXPECT_NEAR(s[0], 3 * c, 1e-15);
  EXPECT_NEAR(s[1], -c, 1e-15);
  EXPECT_NEAR(s[2], 2 * c, 1e-15);
  EXPECT_EQ(s[3], 0.0);
  EXPECT_EQ(s[4], 7.0);
  // within their noise as a pool (sum z^2 = 1.5 <= m - 2 = 2): all the reduced model's
  s = {1, -0.5, 0.5, 0.5};
  n = {1, 1, 1, 1};
  EXPECT_EQ(shrink_noisy_slopes(s, n), 0.0);
  for (double x : s) EXPECT_EQ(x, 0.0);
  // fewer than three: each its own factor (z = 3 and z = 0.5 with noise 2)
  s = {6, 1};
  n = {2, 2};
  EXPECT_TRUE(std::isnan(shrink_noisy_slopes(s, n)));
  EXPECT_NEAR(s[0], 6 * (1 - 1.0 / 9), 1e-14);
  EXPECT_EQ(s[1], 0.0);
  s = {6};
  n = {2};
  EXPECT_NEAR(shrink_noisy_slopes(s, n), 1 - 1.0 / 9, 1e-15);
  // nothing noisy: nothing changes
  s = {1, 2};
  n = {0, 0};
  EXPECT_EQ(shrink_noisy_slopes(s, n), 1.0);
  EXPECT_EQ(s, (std::vector<double>{1, 2}));

  // The pool's total squared error is below the raw slopes' (James-Stein), by far when the
  // slopes are noise (9 slopes, as a drop pair and a slide give per direction on the full
  // twin: 0.14 of it in a simulation by hand) and still when one of them is a real discrepancy
  // of 6 sigma (0.87).
  std::mt19937_64 rng(20261224);
  std::normal_distribution<double> z(0.0, 1.0);
  for (const double real : {0.0, 3.0}) {
    SCOPED_TRACE(real);
    double raw = 0, shrunk = 0;
    for (int t = 0; t < 20000; ++t) {
      std::vector<double> truth(9, 0.0), x(9), sd(9);
      truth[0] = real;
      for (std::size_t i = 0; i < 9; ++i) {
        sd[i] = 0.5 + 0.25 * static_cast<double>(i);  // unequal noise, as the features have
        x[i] = truth[i] + sd[i] * z(rng);
        raw += std::pow((x[i] - truth[i]) / sd[i], 2);
      }
      shrink_noisy_slopes(x, sd);
      for (std::size_t i = 0; i < 9; ++i) shrunk += std::pow((x[i] - truth[i]) / sd[i], 2);
    }
    EXPECT_LT(shrunk, (real == 0.0 ? 0.2 : 0.92) * raw);
  }
}

TEST(DiagnosisFull, DiscrepancyCrossTermsFollowTheMechanism) {
  // The full scenarios measured at two points: at the centre (surface energy 1.0 J/m^2,
  // friction c) the discrepancy is 0.01 with slopes 0.5 per unit friction and 0.2 per J/m^2; at
  // the second point (surface energy 0, friction c - 0.1) it is -0.03 with a friction slope of
  // 0.1. The anchored surrogate has the value and both slopes of the centre there, the value
  // and the friction slope of the second point there, the friction slope 0.3 halfway, and past
  // the centre goes on with the centre's slopes.
  const FeatureSet plain = build_features(synthesize(clean_spec()), Holdout::none);
  const ModelParams c = clean_spec().truth;  // surface energy 1.0
  ModelParams z = c;
  z.surface_energy = 0.0;
  z.static_friction -= 0.1;
  const std::size_t n = plain.features.size();
  auto dc = std::make_shared<Discrepancy>();
  dc->fields = {&ModelParams::static_friction, &ModelParams::surface_energy};
  dc->centre = {c.static_friction, c.surface_energy};
  dc->delta0.assign(n, 0.01);
  dc->slope = {std::vector<double>(n, 0.5), std::vector<double>(n, 0.2)};
  dc->anchor(&ModelParams::surface_energy, 0.0, z, std::vector<double>(n, -0.03),
             {std::vector<double>(n, 0.1), {}});
  EXPECT_EQ(dc->mechanism_centre, c.surface_energy);
  EXPECT_EQ(dc->null_centre, (std::vector<double>{z.static_friction, 0.0}));
  FeatureSet sur = plain;
  sur.discrepancy = dc;
  const double h = 1e-4;
  auto at = [&](ModelParams p) { return std::make_pair(plain.simulate(p), sur.simulate(p)); };
  auto check = [&](const ModelParams& p, double value, double d_friction, double d_energy) {
    ModelParams pf = p, pe = p;
    pf.static_friction += h;
    pe.surface_energy += h;
    const auto [r, s0] = at(p);
    const auto [rf, sf] = at(pf);
    const auto [re, se] = at(pe);
    for (std::size_t i = 0; i < n; ++i) {
      if (plain.features[i].n_fit == 0 || !std::isfinite(r[i]) || !std::isfinite(rf[i]) ||
          !std::isfinite(re[i]))
        continue;
      if (std::isfinite(value)) {
        EXPECT_NEAR(s0[i] - r[i], value, 1e-12) << plain.features[i].name;
      }
      EXPECT_NEAR(((sf[i] - rf[i]) - (s0[i] - r[i])) / h, d_friction, 1e-6);
      if (std::isfinite(d_energy)) {
        EXPECT_NEAR(((se[i] - re[i]) - (s0[i] - r[i])) / h, d_energy, 1e-3);
      }
    }
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  {
    SCOPED_TRACE("centre");
    check(c, 0.01, 0.5, 0.2);
  }
  {
    SCOPED_TRACE("second point");
    check(z, -0.03, 0.1, nan);
  }
  ModelParams half = c;
  half.surface_energy = 0.5;
  {
    SCOPED_TRACE("halfway");
    check(half, nan, 0.3, nan);
  }
  ModelParams past = c;
  past.surface_energy = 1.5;
  {
    SCOPED_TRACE("past the centre");
    check(past, 0.01 + 0.2 * 0.5, 0.5, 0.2);
  }
  // and the centre's slope in surface energy from below too, where the quadratic holds it
  ModelParams below = c;
  below.surface_energy -= h;
  const auto [r, s0] = at(c);
  const auto [rb, sb] = at(below);
  for (std::size_t i = 0; i < n; ++i) {
    if (plain.features[i].n_fit == 0 || !std::isfinite(r[i]) || !std::isfinite(rb[i])) continue;
    EXPECT_NEAR(((s0[i] - r[i]) - (sb[i] - rb[i])) / h, 0.2, 1e-3) << plain.features[i].name;
  }
}

// The recordings' replicate scatter against the test's runs on fresh beds (check_scatter,
// widen_scatter), by hand: two points on three beds (4 degrees of freedom), each recorded
// variance 1 with 7 degrees of freedom (sigma_single^2 = 1 x 7 / 5 with its t factor).
TEST(DiagnosisFull, ScatterCheckWidensWhereTheRunsScatterMoreThanTheRecordings) {
  auto feature = [](int n_fit, int n_holdout) {
    Feature f;
    f.n_fit = n_fit;
    f.n_holdout = n_holdout;
    f.scatter_dof = 7.0;
    f.sigma_single = std::sqrt(1.4);
    f.sigma = f.sigma_single / std::sqrt(std::max(n_fit, 1));
    f.sigma_holdout = n_holdout > 0 ? f.sigma_single : 0.0;
    return f;
  };
  FeatureSet fs;
  fs.features = {feature(4, 1), feature(4, 0), feature(4, 0), feature(0, 0), feature(4, 0)};
  const double x = std::sqrt(2.2), nan = std::numeric_limits<double>::quiet_NaN();
  // per run: features 0..4; point A on beds 1-3, then point B
  const std::vector<std::vector<double>> each = {
      {0, 0, 1, 0, 0},  {2, 1, nan, 9, x}, {4, 2, 1, 5, 2 * x},  // A
      {10, 5, 1, 0, 3}, {10, 5, 1, 7, 3},  {13, 5, 1, 1, 3}};    // B
  const ScatterCheck c = check_scatter(fs, each, 3);
  ASSERT_TRUE(c.done);
  EXPECT_EQ(c.points, 2);
  EXPECT_EQ(c.beds, 3);
  EXPECT_EQ(c.dof_runs, 4);
  // feature 2 lacks a run, feature 3 has no replicate: 0, 1 and 4 are checked
  ASSERT_EQ(c.rows.size(), 3u);
  EXPECT_EQ(c.rows[0].feature, 0u);
  EXPECT_EQ(c.rows[1].feature, 1u);
  EXPECT_EQ(c.rows[2].feature, 4u);
  for (const ScatterCheck::Row& r : c.rows) {
    EXPECT_NEAR(r.sd_recorded, 1.0, 1e-12);
    EXPECT_EQ(r.dof_recorded, 7.0);
  }
  // 0: sums of squares 8 + 6 over 4 dof, 3.5; pooled (7 x 1 + 4 x 3.5) / 11 times 11 / 9 =
  // 7 / 3, against sigma_single^2 1.4: a factor sqrt(5 / 3); F = 3.5 on (4, 7)
  EXPECT_NEAR(c.rows[0].sd_runs, std::sqrt(3.5), 1e-12);
  EXPECT_NEAR(c.rows[0].factor, std::sqrt(5.0 / 3.0), 1e-12);
  EXPECT_NEAR(c.rows[0].p, 0.0712778, 1e-6);
  // 1: the runs scatter less (2 / 4 = 0.5): kept
  EXPECT_NEAR(c.rows[1].sd_runs, std::sqrt(0.5), 1e-12);
  EXPECT_EQ(c.rows[1].factor, 1.0);
  EXPECT_NEAR(c.rows[1].p, 0.7376865, 1e-6);
  // 4: a little more (2 x^2 / 4 = 1.1), but pooled with 11 dof, (7 + 4.4) / 11 x 11 / 9 =
  // 1.2667 is below sigma_single^2 1.4 with its 7-dof t factor: never narrowed
  EXPECT_NEAR(c.rows[2].sd_runs, std::sqrt(1.1), 1e-12);
  EXPECT_EQ(c.rows[2].factor, 1.0);
  EXPECT_NEAR(c.rows[2].p, 0.4264873, 1e-6);
  // Holm: 3 x 0.0712778; 2 x 0.4264873; max(that, 0.7376865)
  EXPECT_NEAR(c.rows[0].p_holm, 3 * 0.0712778, 3e-6);
  EXPECT_NEAR(c.rows[1].p_holm, 2 * 0.4264873, 2e-6);
  EXPECT_NEAR(c.rows[2].p_holm, 2 * 0.4264873, 2e-6);
  EXPECT_EQ(c.widened(), 1);
  EXPECT_EQ(c.flagged(0.05), 0);
  EXPECT_EQ(c.flagged(0.5), 1);

  // widened: every sigma of feature 0, nothing else
  FeatureSet w = fs;
  widen_scatter(w, c);
  const double k = std::sqrt(5.0 / 3.0);
  EXPECT_NEAR(w.features[0].sigma_single, std::sqrt(1.4) * k, 1e-12);
  EXPECT_NEAR(w.features[0].sigma, std::sqrt(1.4) / 2 * k, 1e-12);
  EXPECT_NEAR(w.features[0].sigma_holdout, std::sqrt(1.4) * k, 1e-12);
  for (std::size_t f = 1; f < 5; ++f) {
    EXPECT_EQ(w.features[f].sigma_single, fs.features[f].sigma_single);
    EXPECT_EQ(w.features[f].sigma, fs.features[f].sigma);
  }
  // a feature whose scatter no replicate estimated (scatter_dof 0) is not checked
  FeatureSet unset = fs;
  unset.features[0].scatter_dof = 0;
  EXPECT_EQ(check_scatter(unset, each, 3).rows.front().feature, 1u);
  // refusals: one bed, runs not a multiple of the beds, a check longer than the set
  EXPECT_THROW(check_scatter(fs, each, 1), std::invalid_argument);
  EXPECT_THROW(check_scatter(fs, each, 4), std::invalid_argument);
  FeatureSet shorter = fs;
  shorter.features.resize(2);
  EXPECT_THROW(widen_scatter(shorter, c), std::invalid_argument);

  // one point's own scatter in its deviance (own_scatter_deviance): feature 0's runs 0, 2, 4
  // (variance 4, 2 dof) pooled with the recordings' (7 x 1 + 2 x 4) / 9 x 9 / 7 = 15 / 7,
  // a factor^2 of 15 / 7 / 1.4 = 1.5306 on sigma^2 = 1.4 / 4; feature 1's runs agree (kept)
  FeatureSet two;
  two.features = {feature(4, 0), feature(4, 0)};
  two.features[0].observed = 3.0;  // the runs' mean 2
  two.features[1].observed = 4.0;  // the runs' mean 5
  const std::vector<std::vector<double>> own = {{0, 5}, {2, 5}, {4, 5}};
  const double f2 = 15.0 / 7.0 / 1.4;
  // 1 / (0.35 f2) + log f2 + 1 / 0.35 = 1.8666667 + 0.4256678 + 2.8571429
  EXPECT_NEAR(own_scatter_deviance(two, two, own), 5.1494773, 1e-6);
  EXPECT_NEAR(own_scatter_deviance(two, two, own), 1.0 / (0.35 * f2) + std::log(f2) + 1.0 / 0.35,
              1e-12);
  // a comparison point without feature 1 leaves it out
  const std::vector<double> partial = {1.0, nan};
  EXPECT_NEAR(own_scatter_deviance(two, two, own, {&partial}), 2.2923345, 1e-6);
  EXPECT_THROW(own_scatter_deviance(two, fs, own), std::invalid_argument);
}

TEST(DiagnosisFull, BedEffectWidensTheSurrogatesIntervalsByItsSandwich) {
  const FeatureSet fs = build_features(synthesize(clean_spec()), Holdout::none);
  // the recordings' part: each sigma the surrogate's, no replicate correlation, so that the
  // sandwich of that part alone is the fit's own covariance
  FeatureSet recorded = fs;
  for (Condition& c : recorded.conditions) c.corr.clear();
  Model m;
  m.params = clean_spec().truth;
  m.fixed = {"effective_modulus"};
  DiagnoseOptions o;
  o.starts = 1;
  o.max_evaluations = 60;
  const Fit fit = fit_model(fs, m, o);
  ASSERT_EQ(fit.free.size(), 2u);  // restitution, static_friction
  const std::vector<double> base = fs.simulate(fit.model.params);

  // two points on three beds whose runs agree: no bed effect, every scale 1
  const BedEffect none =
      bed_effect(fs, recorded, fit, std::vector<std::vector<double>>(6, base), 3, 1);
  ASSERT_TRUE(none.done);
  EXPECT_EQ(none.points, 2);
  EXPECT_EQ(none.beds, 3);
  EXPECT_EQ(none.dof, 4);
  EXPECT_NEAR(none.inflation, std::pow(2.776445 / 1.959964, 2), 1e-5);
  for (std::size_t i = 0; i < none.free.size(); ++i) {
    EXPECT_NEAR(none.scale[i], 1.0, 1e-9) << none.free[i];
    EXPECT_DOUBLE_EQ(none.lo_bed[i], fit.ci_lo[i]);
    EXPECT_DOUBLE_EQ(none.hi_bed[i], fit.ci_hi[i]);
  }

  // one bed's packing stiffer: every feature of a bed shifted by d sigma (+d, 0, -d on the three
  // beds of each point), a fully correlated error. The bed part of the variance is d^2-proportional
  // and halves when the search averaged two beds.
  auto shifted = [&](double d) {
    std::vector<std::vector<double>> runs;
    for (int p = 0; p < 2; ++p)
      for (int b = 0; b < 3; ++b) {
        std::vector<double> r = base;
        for (std::size_t f = 0; f < r.size(); ++f) r[f] += (1 - b) * d * fs.features[f].sigma;
        runs.push_back(r);
      }
    return runs;
  };
  const BedEffect e1 = bed_effect(fs, recorded, fit, shifted(1.0), 3, 1);
  const BedEffect e2 = bed_effect(fs, recorded, fit, shifted(2.0), 3, 1);
  const BedEffect e1s2 = bed_effect(fs, recorded, fit, shifted(1.0), 3, 2);
  double widest = 1;
  for (std::size_t i = 0; i < e1.free.size(); ++i) {
    const double v1 = e1.scale[i] * e1.scale[i] - 1.0;
    EXPECT_GE(v1, -1e-9) << e1.free[i];
    EXPECT_NEAR(e2.scale[i] * e2.scale[i] - 1.0, 4.0 * v1, 1e-6 * (1 + v1)) << e1.free[i];
    EXPECT_NEAR(e1s2.scale[i] * e1s2.scale[i] - 1.0, 0.5 * v1, 1e-6 * (1 + v1)) << e1.free[i];
    widest = std::max(widest, e2.scale[i]);
    // widened about the value, in the parameter's own (linear) units, cut at its range
    const ParameterInfo& pi =
        fit.free[i] == "restitution" ? baseline_parameters()[1] : baseline_parameters()[2];
    ASSERT_EQ(pi.name, fit.free[i]);
    EXPECT_NEAR(e2.lo_bed[i],
                std::max(fit.value[i] - e2.scale[i] * (fit.value[i] - fit.ci_lo[i]), pi.lower),
                1e-9);
    EXPECT_NEAR(e2.hi_bed[i],
                std::min(fit.value[i] + e2.scale[i] * (fit.ci_hi[i] - fit.value[i]), pi.upper),
                1e-9);
  }
  EXPECT_GT(widest, 1.5);  // a common shift is felt by the fitted parameters

  // a fitted feature one test run did not produce: left out, and counted
  std::vector<std::vector<double>> gap = shifted(1.0);
  std::size_t first_fitted = 0;
  while (fs.features[first_fitted].n_fit == 0) ++first_fitted;
  gap[4][first_fitted] = std::nan("");
  EXPECT_EQ(bed_effect(fs, recorded, fit, gap, 3, 1).features_left_out, 1);
  EXPECT_THROW(bed_effect(fs, recorded, fit, shifted(1.0), 1, 1), std::invalid_argument);
  EXPECT_THROW(bed_effect(fs, recorded, fit, shifted(1.0), 4, 1), std::invalid_argument);
  EXPECT_THROW(bed_effect(fs, recorded, fit, shifted(1.0), 3, 0), std::invalid_argument);
}

TEST(DiagnosisFull, FullIntervalsFollowTheFullScenariosSlopes) {
  const FeatureSet fs = build_features(synthesize(clean_spec()), Holdout::none);
  const std::size_t nf = fs.features.size();
  std::vector<double> identity(nf * nf, 0.0);
  for (std::size_t f = 0; f < nf; ++f) identity[f * nf + f] = 1.0;
  ModelParams p = clean_spec().truth;
  const std::vector<std::string> free = {"restitution", "static_friction"};
  std::vector<ModelParams> steps(2, p);
  steps[0].restitution += 0.06 * (0.99 - 0.05);
  steps[1].static_friction += 0.06 * (1.5 - 0.02);
  const double h[2] = {0.06, 0.06};  // the steps in normalised units
  const std::size_t beds = 3;
  // "full" runs: the reduced model plus a packing offset per bed (common to a bed's point and
  // its steps, so it cancels in their differences), plus `extra` per unit friction on the slide
  auto runs_at = [&](const ModelParams& q, double extra, double jitter) {
    std::vector<std::vector<double>> out;
    const std::vector<double> r = fs.simulate(q);
    for (std::size_t b = 0; b < beds; ++b) {
      std::vector<double> x = r;
      for (std::size_t f = 0; f < nf; ++f) {
        x[f] += (static_cast<double>(b) - 1.0) * 0.7 * fs.features[f].sigma;
        if (fs.features[f].kind == Kind::slide)
          x[f] += extra * (q.static_friction - p.static_friction);
        if (fs.features[f].kind == Kind::drop)
          x[f] += jitter * (b == 1 ? 1.0 : -0.5) * fs.features[f].sigma;
      }
      out.push_back(x);
    }
    return out;
  };
  auto interval = [&](double extra, double jitter) {
    std::vector<std::vector<double>> step_runs;
    for (std::size_t k = 0; k < 2; ++k)
      for (const auto& x : runs_at(steps[k], extra, k == 0 ? jitter : 0.0)) step_runs.push_back(x);
    return full_intervals(fs, fs, free, p, runs_at(p, 0.0, 0.0), steps, step_runs, identity);
  };
  // the full scenarios are the reduced model: the Wald interval of its own Jacobian, by hand
  const FullInterval same = interval(0.0, 0.0);
  ASSERT_TRUE(same.done);
  EXPECT_EQ(same.beds, 3);
  std::vector<std::size_t> idx;
  for (std::size_t f = 0; f < nf; ++f)
    if (fs.features[f].n_fit > 0) idx.push_back(f);
  const std::vector<double> r0 = fs.simulate(p);
  std::vector<double> jac(idx.size() * 2);
  for (std::size_t k = 0; k < 2; ++k) {
    const std::vector<double> rk = fs.simulate(steps[k]);
    for (std::size_t i = 0; i < idx.size(); ++i) {
      const double d = (rk[idx[i]] - r0[idx[i]]) / h[k] / fs.features[idx[i]].sigma;
      jac[i * 2 + k] = std::isfinite(d) ? d : 0.0;
    }
  }
  std::vector<double> id(idx.size() * idx.size(), 0.0);
  for (std::size_t i = 0; i < idx.size(); ++i) id[i * idx.size() + i] = 1.0;
  const LeastSquaresCovariance c = least_squares_covariance(jac, idx.size(), 2, id);
  const double z = normal_quantile(0.975);
  EXPECT_NEAR(same.lo[0], p.restitution - z * std::sqrt(c.naive[0]) * (0.99 - 0.05), 1e-6);
  EXPECT_NEAR(same.hi[1], p.static_friction + z * std::sqrt(c.naive[3]) * (1.5 - 0.02), 1e-6);
  EXPECT_NEAR(same.scale[0], 1.0, 1e-9);
  EXPECT_DOUBLE_EQ(same.value[1], p.static_friction);
  EXPECT_NEAR(std::abs(same.correlation[1]),
              std::abs(c.naive[1]) / std::sqrt(c.naive[0] * c.naive[3]), 1e-9);
  // a full slide that feels friction twice as much as the reduced model (its slip angle moves
  // about 85 deg per unit friction there): friction's interval halves
  const FullInterval steeper = interval(85.0, 0.0);
  EXPECT_LT(steeper.hi[1] - steeper.lo[1], 0.6 * (same.hi[1] - same.lo[1]));
  EXPECT_GT(steeper.hi[1] - steeper.lo[1], 0.4 * (same.hi[1] - same.lo[1]));
  // drop features whose paired differences scatter between beds: their slopes shrink (factor
  // below 1) and restitution's interval stays near the reduced model's
  const FullInterval noisy = interval(0.0, 3.0);
  EXPECT_LT(noisy.slope_factor[0], 1.0);
  EXPECT_DOUBLE_EQ(noisy.slope_factor[1], 1.0);
  EXPECT_DOUBLE_EQ(same.slope_factor[0], 1.0);
  EXPECT_THROW(full_intervals(fs, fs, free, p, {r0}, steps, {}, identity), std::invalid_argument);
  EXPECT_THROW(full_intervals(fs, fs, free, p, runs_at(p, 0, 0), {steps[0]}, {}, identity),
               std::invalid_argument);
  // one Gauss-Newton step from a point off the truth (restitution +0.1), by hand: the
  // Jacobian there (the full runs are the reduced model plus each bed's offset, so it is the
  // reduced model's), the residuals of the runs' mean, the linear least squares
  ModelParams off = p;
  off.restitution += 0.1;
  std::vector<ModelParams> off_steps(2, off);
  off_steps[0].restitution += 0.06 * (0.99 - 0.05);
  off_steps[1].static_friction += 0.06 * (1.5 - 0.02);
  std::vector<std::vector<double>> off_step_runs;
  for (const ModelParams& q : off_steps)
    for (const auto& x : runs_at(q, 0.0, 0.0)) off_step_runs.push_back(x);
  const ModelParams gn =
      gauss_newton_step(fs, fs, free, off, runs_at(off, 0.0, 0.0), off_steps, off_step_runs);
  {
    const std::vector<double> s0 = fs.simulate(off);
    Eigen::MatrixXd jm(static_cast<Eigen::Index>(idx.size()), 2);
    Eigen::VectorXd rv(static_cast<Eigen::Index>(idx.size()));
    for (std::size_t k = 0; k < 2; ++k) {
      const std::vector<double> sk = fs.simulate(off_steps[k]);
      for (std::size_t i = 0; i < idx.size(); ++i) {
        const double d = (sk[idx[i]] - s0[idx[i]]) / h[k] / fs.features[idx[i]].sigma;
        jm(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(k)) = std::isfinite(d) ? d : 0;
      }
    }
    for (std::size_t i = 0; i < idx.size(); ++i)
      rv(static_cast<Eigen::Index>(i)) =
          (fs.features[idx[i]].observed - s0[idx[i]]) / fs.features[idx[i]].sigma;
    const Eigen::VectorXd du = jm.colPivHouseholderQr().solve(rv);
    const double u_e = (off.restitution - 0.05) / (0.99 - 0.05) + du(0);
    const double u_f = (off.static_friction - 0.02) / (1.5 - 0.02) + du(1);
    EXPECT_NEAR(gn.restitution, 0.05 + std::clamp(u_e, 0.0, 1.0) * (0.99 - 0.05), 1e-9);
    EXPECT_NEAR(gn.static_friction, 0.02 + std::clamp(u_f, 0.0, 1.0) * (1.5 - 0.02), 1e-9);
    // the Levenberg-Marquardt step by hand: (J'J + damping diag(J'J)) du = J'r; shorter than
    // the Gauss-Newton step, and at a large damping along the scaled gradient diag(J'J)^-1 J'r
    const Eigen::MatrixXd nm = jm.transpose() * jm;
    const Eigen::VectorXd gr = jm.transpose() * rv;
    for (const double damping : {0.5, 1e4}) {
      Eigen::MatrixXd a = nm;
      a.diagonal() += damping * nm.diagonal();
      const Eigen::VectorXd dl = a.ldlt().solve(gr);
      const ModelParams lm = gauss_newton_step(fs, fs, free, off, runs_at(off, 0.0, 0.0), off_steps,
                                               off_step_runs, nullptr, nullptr, damping);
      const double ue =
          (lm.restitution - 0.05) / (0.99 - 0.05) - (off.restitution - 0.05) / (0.99 - 0.05);
      const double uf =
          (lm.static_friction - 0.02) / (1.5 - 0.02) - (off.static_friction - 0.02) / (1.5 - 0.02);
      EXPECT_NEAR(ue, dl(0), 1e-9 + 1e-7 * std::abs(dl(0)));
      EXPECT_NEAR(uf, dl(1), 1e-9 + 1e-7 * std::abs(dl(1)));
      EXPECT_LT(std::hypot(ue, uf), du.norm());
      if (damping > 1.0) {
        const Eigen::Vector2d sg(gr(0) / nm(0, 0), gr(1) / nm(1, 1));
        EXPECT_GT(Eigen::Vector2d(ue, uf).normalized().dot(sg.normalized()), 0.9999);
      }
    }
    EXPECT_THROW(gauss_newton_step(fs, fs, free, off, runs_at(off, 0.0, 0.0), off_steps,
                                   off_step_runs, nullptr, nullptr, -1.0),
                 std::invalid_argument);
  }
  // and it goes most of the way back to the truth the recordings were made at
  EXPECT_LT(std::abs(gn.restitution - p.restitution), 0.3 * 0.1);
  EXPECT_DOUBLE_EQ(gn.plasticity_ratio, off.plasticity_ratio);  // not a free parameter
  EXPECT_THROW(gauss_newton_step(fs, fs, free, off, {r0}, off_steps, off_step_runs),
               std::invalid_argument);
  // the ridge profile's inputs: the point normalised and both covariances, as computed above
  ASSERT_EQ(same.cov_naive.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR(same.cov_naive[i], c.naive[i], 1e-12 * std::abs(c.naive[0]));
    EXPECT_NEAR(same.cov_sandwich[i], c.sandwich[i], 1e-12 * std::abs(c.naive[0]));
  }
  EXPECT_NEAR(same.unit_value[0], (p.restitution - 0.05) / (0.99 - 0.05), 1e-12);
  EXPECT_NEAR(same.unit_value[1], (p.static_friction - 0.02) / (1.5 - 0.02), 1e-12);
}

// An --evaluate model stands for its own values, with each mechanism it leaves off at its null.
TEST(DiagnosisFull, AnEvaluatedModelKeepsItsValuesAndNullsTheMechanismsItLeavesOff) {
  Model m;
  m.params.restitution = 0.7;
  m.params.static_friction = 0.1;
  m.params.surface_energy = 2.7;
  m.params.plasticity_ratio = 0.41;
  m.params.rolling_friction = 0.05;
  m.on = {"plasticity"};
  ModelParams q = evaluation_point(m);
  EXPECT_DOUBLE_EQ(q.restitution, 0.7);
  EXPECT_DOUBLE_EQ(q.static_friction, 0.1);
  EXPECT_DOUBLE_EQ(q.plasticity_ratio, 0.41);
  EXPECT_DOUBLE_EQ(q.surface_energy, 0.0);    // normal_adhesion off
  EXPECT_DOUBLE_EQ(q.rolling_friction, 0.0);  // rolling_resistance off
  EXPECT_DOUBLE_EQ(q.tangential_multiplier, 1.0);
  m.on = {"plasticity", "normal_adhesion", "rolling_resistance"};
  q = evaluation_point(m);
  EXPECT_DOUBLE_EQ(q.surface_energy, 2.7);
  EXPECT_DOUBLE_EQ(q.rolling_friction, 0.05);
  m.on.clear();
  EXPECT_DOUBLE_EQ(evaluation_point(m).plasticity_ratio, 0.0);
}

// The profile along the least determined combination (FullRidge), on a hand-made interval of
// two parameters correlated at 0.99: its direction, offsets and segment by hand, for a chi^2
// that is the Wald quadratic, one flatter than it, one whose lowest point is off the point,
// and one with a failed run.
TEST(DiagnosisFull, RidgeProfileFollowsTheFullRunsAlongTheLeastDeterminedCombination) {
  FullInterval iv;
  iv.done = true;
  iv.beds = 5;
  iv.free = {"restitution", "plasticity_ratio"};
  iv.unit_value = {0.5, 0.5};
  iv.cov_naive = {0.01, 0.0099, 0.0099, 0.01};     // eigenvalues 0.0199 along (1, 1), 1e-4 across
  iv.cov_sandwich = {0.02, 0.0198, 0.0198, 0.02};  // twice: scale sqrt(2)
  const double z = normal_quantile(0.975);
  // each parameter's own Wald interval: +-z sqrt(0.02) in normalised units
  const double w = z * std::sqrt(0.02);
  auto value = [](double lower, double upper, double u) { return lower + u * (upper - lower); };
  iv.lo = {value(0.05, 0.99, 0.5 - w), value(0.0, 0.9, 0.5 - w)};
  iv.hi = {value(0.05, 0.99, 0.5 + w), value(0.0, 0.9, 0.5 + w)};
  FullRidge r = ridge_plan(iv);
  const double s2 = std::sqrt(0.5);
  EXPECT_NEAR(r.direction[0], s2, 1e-12);
  EXPECT_NEAR(r.direction[1], s2, 1e-12);
  EXPECT_NEAR(r.naive_variance, 0.0199, 1e-12);
  EXPECT_NEAR(r.scale, std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(r.sd, std::sqrt(0.0398), 1e-12);
  EXPECT_NEAR(r.threshold, 2.0 * z * z, 1e-12);
  // the Wald bound z sd = 0.391 each side; twice that leaves the ranges at 0.5 / sqrt(0.5)
  const double a = z * std::sqrt(0.0398), edge = 0.5 / s2;
  ASSERT_EQ(r.t.size(), 5u);
  const double t_expect[5] = {-edge, -a, 0.0, a, edge};
  for (std::size_t i = 0; i < 5; ++i) EXPECT_NEAR(r.t[i], t_expect[i], 1e-12);
  EXPECT_EQ(r.tested, 2u);
  ModelParams point;
  point.restitution = value(0.05, 0.99, 0.5);
  point.plasticity_ratio = 0.45;
  point.static_friction = 0.3;
  const std::vector<ModelParams> along = ridge_points(r, point);
  ASSERT_EQ(along.size(), 4u);
  EXPECT_NEAR(along[0].restitution, 0.05, 1e-12);  // at the lower ends of both ranges
  EXPECT_NEAR(along[0].plasticity_ratio, 0.0, 1e-12);
  EXPECT_NEAR(along[2].restitution, value(0.05, 0.99, 0.5 + a * s2), 1e-12);
  EXPECT_NEAR(along[3].plasticity_ratio, 0.9, 1e-12);
  EXPECT_DOUBLE_EQ(along[1].static_friction, 0.3);  // not a fitted parameter: untouched
  // chi^2 as the Wald interval assumes: the segment ends at the Wald bound, the parameters'
  // intervals are their Wald intervals (the ridge moves each by a s2 = 0.2765, their own
  // half-width is 0.2772)
  std::vector<double> quad;
  for (const double t : r.t) quad.push_back(10.0 + t * t / 0.0199);
  FullRidge q = r;
  profile_ridge(q, quad);
  ASSERT_TRUE(q.done);
  EXPECT_NEAR(q.t_lo, -a, 1e-9);
  EXPECT_NEAR(q.t_hi, a, 1e-9);
  EXPECT_FALSE(q.open_lo || q.open_hi);
  for (std::size_t c = 0; c < 2; ++c) {
    EXPECT_DOUBLE_EQ(q.lo[c], iv.lo[c]);
    EXPECT_DOUBLE_EQ(q.hi[c], iv.hi[c]);
    EXPECT_NEAR(q.chi2_wald[c], quad[c], 1e-9);
  }
  // a ridge five times flatter than the Wald quadratic: inside up to both ranges' ends, open
  std::vector<double> flat;
  for (const double t : r.t) flat.push_back(10.0 + 0.2 * t * t / 0.0199);
  FullRidge f = r;
  profile_ridge(f, flat);
  EXPECT_TRUE(f.open_lo && f.open_hi);
  EXPECT_NEAR(f.t_lo, -edge, 1e-12);
  EXPECT_NEAR(f.lo[0], 0.05, 1e-12);
  EXPECT_NEAR(f.hi[1], 0.9, 1e-12);
  EXPECT_NEAR(f.chi2_wald[4], 10.0 + edge * edge / 0.0199, 1e-9);  // the quadratic from t = 0
  // the lowest point off the tested one: Delta chi^2 from it, interpolated linearly
  FullRidge off = r;
  profile_ridge(off, {30.0, 12.0, 10.0, 9.0, 14.0});
  EXPECT_EQ(off.lowest, 3u);
  EXPECT_EQ(q.lowest, 2u);
  EXPECT_TRUE(off.open_hi);
  EXPECT_FALSE(off.open_lo);
  EXPECT_NEAR(off.t_hi, edge, 1e-12);
  const double thr = 2.0 * z * z;
  EXPECT_NEAR(off.t_lo, -a + (thr - 3.0) / (21.0 - 3.0) * (-edge + a), 1e-12);
  EXPECT_NEAR(off.lo[0], value(0.05, 0.99, 0.5 + off.t_lo * s2), 1e-12);
  EXPECT_NEAR(off.hi[1], 0.9, 1e-12);
  EXPECT_EQ(off.beyond_lo, 0u);  // the offset just outside, below; none above (open)
  EXPECT_EQ(off.beyond_hi, 5u);
  // a failed run (no chi^2) ends the segment at its neighbour, not open
  FullRidge failed = r;
  profile_ridge(failed, {std::nan(""), 11.0, 10.0, 11.0, 12.0});
  EXPECT_NEAR(failed.t_lo, -a, 1e-12);
  EXPECT_FALSE(failed.open_lo);
  EXPECT_TRUE(failed.open_hi);
  EXPECT_EQ(failed.beyond_lo, 5u);  // ended at a failed run: nothing outside to refit
  // refusals
  EXPECT_THROW(profile_ridge(failed, {1.0, 2.0}), std::invalid_argument);
  EXPECT_THROW(ridge_plan(FullInterval{}), std::invalid_argument);
  EXPECT_THROW(ridge_plan(iv, "", 1.0), std::invalid_argument);
  // a parameter's profile: the path is its column of the naive covariance (the others at their
  // linearised optimum for each value of it), the threshold its own sandwich scale's; at the
  // Wald bound it has moved by its own Wald half-width, and plasticity with it by 0.99 of that
  const FullRidge pr = ridge_plan(iv, "restitution");
  EXPECT_EQ(pr.parameter, "restitution");
  const double norm = std::hypot(0.01, 0.0099), v0 = 0.01 / norm;
  EXPECT_NEAR(pr.direction[0], v0, 1e-12);
  EXPECT_NEAR(pr.direction[1], 0.0099 / norm, 1e-12);
  EXPECT_NEAR(pr.naive_variance, 0.01 / (v0 * v0), 1e-12);
  EXPECT_NEAR(pr.scale, std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(pr.threshold, 2.0 * z * z, 1e-12);
  ASSERT_EQ(pr.t.size(), 5u);
  EXPECT_NEAR(pr.t[3] * pr.direction[0], w, 1e-12);
  std::vector<double> pq;
  for (const double t : pr.t) pq.push_back(10.0 + t * t / pr.naive_variance);
  FullRidge prq = pr;
  profile_ridge(prq, pq);
  EXPECT_NEAR(prq.lo[0], iv.lo[0], 1e-9);
  EXPECT_NEAR(prq.hi[0], iv.hi[0], 1e-9);
  EXPECT_NEAR(prq.t_hi * prq.direction[1], 0.99 * w, 1e-9);
  // a refit point (FullRidge::refit) inside the segment widens the others' intervals to hold
  // it; one outside the segment, or of the wrong size, does not
  FullRidge rf = prq;
  rf.refit.assign(rf.t.size(), {});
  rf.refit[1] = {prq.lo[0] + 0.01, 0.02};  // plasticity 0.02, inside (offset -a)
  rf.refit[0] = {0.05, 0.01};              // outside the segment
  rf.refit[4] = {0.9};                     // not one value per parameter
  profile_ridge(rf, pq);
  EXPECT_NEAR(rf.lo[1], 0.02, 1e-12);
  EXPECT_DOUBLE_EQ(rf.lo[0], prq.lo[0]);
  EXPECT_DOUBLE_EQ(rf.hi[1], prq.hi[1]);
  try {
    ridge_plan(iv, "static_friction");
    ADD_FAILURE() << "an unfitted parameter's profile was planned";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("restitution, plasticity_ratio"), std::string::npos)
        << e.what();
  }
}

// gauss_newton_refine on "full runs" that are the reduced model on three beds (the same
// values, so the Jacobian is the model's own), recorded without noise at the truth: from a
// start off it in friction and restitution, the points come back near the truth, to a chi^2
// of a hundredth of the start's, within the iterations given; one iteration takes one point;
// a second refine from the end finds little more; the refusals.
TEST(DiagnosisFull, GaussNewtonRefineWalksBackToTheTruth) {
  const FeatureSet fs = build_features(synthesize(clean_spec()), Holdout::none);
  const ModelParams truth = clean_spec().truth;
  constexpr std::size_t kBeds = 3;
  int points = 0;
  const BedRuns run = [&](const std::vector<ModelParams>& qs) {
    std::vector<std::vector<double>> out;
    for (const ModelParams& q : qs) {
      ++points;
      out.insert(out.end(), kBeds, fs.simulate(q));
    }
    return out;
  };
  auto score = [&](const std::vector<std::vector<double>>& runs) {
    double c = 0;
    const std::vector<double>& m = runs.front();
    for (std::size_t f = 0; f < fs.features.size(); ++f) {
      if (fs.features[f].n_fit == 0) continue;
      const double z = (fs.features[f].observed - m[f]) / fs.features[f].sigma;
      c += z * z;
    }
    return std::isfinite(c) ? c : std::numeric_limits<double>::infinity();
  };
  ModelParams start = truth;
  start.static_friction = truth.static_friction * 1.3;
  start.restitution = truth.restitution - 0.06;
  const std::vector<std::string> free = {"restitution", "static_friction"};
  const std::vector<std::vector<double>> start_runs = run({start});
  const double c0 = score(start_runs);
  ASSERT_GT(c0, 50.0);
  points = 0;
  const GaussNewtonRefit g = gauss_newton_refine(fs, fs, free, start, start_runs, c0, run, score, 6,
                                                 0.06, 0.01, [](double) { return true; });
  EXPECT_GE(g.taken, 1);
  EXPECT_LE(g.taken, 6);
  EXPECT_LT(g.chi2, 0.01 * c0);
  EXPECT_DOUBLE_EQ(g.chi2, score(g.runs));
  EXPECT_EQ(g.runs.size(), kBeds);
  EXPECT_NEAR(g.point.static_friction, truth.static_friction, 0.1 * truth.static_friction);
  EXPECT_NEAR(g.point.restitution, truth.restitution, 0.02);
  EXPECT_DOUBLE_EQ(g.point.plasticity_ratio, start.plasticity_ratio);  // not free
  EXPECT_GE(points, 2 + g.taken);  // the two steps, then a point (or two, halved) per iteration
  EXPECT_LE(points, 2 + 2 * 6);
  const GaussNewtonRefit one = gauss_newton_refine(fs, fs, free, start, start_runs, c0, run, score,
                                                   1, 0.06, 0.01, [](double) { return true; });
  EXPECT_EQ(one.taken, 1);
  EXPECT_LT(one.chi2, c0);
  EXPECT_GE(one.chi2, g.chi2);
  // with up to three halvings a step that fits worse is shortened to a quarter and an eighth
  // too: it gets at least as far in as many points, with no more than three runs per point
  points = 0;
  const GaussNewtonRefit h3 = gauss_newton_refine(
      fs, fs, free, start, start_runs, c0, run, score, 6, 0.06, 0.01, [](double) { return true; },
      3);
  EXPECT_LE(h3.chi2, 1.001 * g.chi2);
  EXPECT_LE(points, 2 + 4 * 6);
  EXPECT_THROW(gauss_newton_refine(
                   fs, fs, free, start, start_runs, c0, run, score, 6, 0.06, 0.01,
                   [](double) { return true; }, 0),
               std::invalid_argument);
  // from where it ended, a second refine finds little more: the start is near the lowest point
  const GaussNewtonRefit again =
      gauss_newton_refine(fs, fs, free, g.point, g.runs, g.chi2, run, score, 3, 0.06, 0.01,
                          [](double) { return true; });
  EXPECT_LE(again.chi2, g.chi2);
  EXPECT_LT(g.chi2 - again.chi2, 0.005 * c0);
  EXPECT_LT(std::abs(again.point.static_friction - g.point.static_friction),
            0.05 * truth.static_friction);
  EXPECT_THROW(gauss_newton_refine(fs, fs, {}, start, start_runs, c0, run, score, 3, 0.06, 0.01,
                                   [](double) { return true; }),
               std::invalid_argument);
  EXPECT_THROW(gauss_newton_refine(fs, fs, free, start, {start_runs.front()}, c0, run, score, 3,
                                   0.06, 0.01, [](double) { return true; }),
               std::invalid_argument);
}

// The damped refine (Levenberg-Marquardt, the Jacobian again at each point) against the chord
// with halvings, on "full runs" whose valley is bent: the runs are the reduced model at friction
// lowered by A (e - e_true)^2, so the lowest chi^2 (0, at the truth) lies along the parabola
// friction = true + A (e - e_true)^2. From a point on that parabola 0.2 below the true
// restitution, the chord's straight steps leave the bend and stall; the damped steps follow
// it down to the truth.
TEST(DiagnosisFull, DampedRefineFollowsACurvedValleyAChordLeaves) {
  const FeatureSet fs = build_features(synthesize(clean_spec()), Holdout::none);
  const ModelParams truth = clean_spec().truth;
  constexpr std::size_t kBeds = 3;
  constexpr double kBend = 1.0, kOff = 0.2;
  int points = 0;
  const BedRuns run = [&](const std::vector<ModelParams>& qs) {
    std::vector<std::vector<double>> out;
    for (ModelParams q : qs) {
      ++points;
      const double d = q.restitution - truth.restitution;
      q.static_friction -= kBend * d * d;
      out.insert(out.end(), kBeds, fs.simulate(q));
    }
    return out;
  };
  auto score = [&](const std::vector<std::vector<double>>& runs) {
    double c = 0;
    for (std::size_t f = 0; f < fs.features.size(); ++f) {
      if (fs.features[f].n_fit == 0) continue;
      const double z = (fs.features[f].observed - runs.front()[f]) / fs.features[f].sigma;
      c += z * z;
    }
    return std::isfinite(c) ? c : std::numeric_limits<double>::infinity();
  };
  ModelParams start = truth;
  start.restitution = truth.restitution - kOff;
  start.static_friction = truth.static_friction + kBend * kOff * kOff;
  const std::vector<std::string> free = {"restitution", "static_friction"};
  const std::vector<std::vector<double>> start_runs = run({start});
  const double c0 = score(start_runs);
  ASSERT_GT(c0, 100.0);
  auto yes = [](double) { return true; };
  const GaussNewtonRefit chord =
      gauss_newton_refine(fs, fs, free, start, start_runs, c0, run, score, 6, 0.06, 0.01, yes, 3);
  EXPECT_GT(chord.chi2, 0.5 * c0);
  points = 0;
  const GaussNewtonRefit lm = gauss_newton_refine(fs, fs, free, start, start_runs, c0, run, score,
                                                  6, 0.06, 0.01, yes, 3, true);
  EXPECT_LT(lm.chi2, 1e-3 * c0);
  EXPECT_DOUBLE_EQ(lm.chi2, score(lm.runs));
  EXPECT_NEAR(lm.point.restitution, truth.restitution, 0.005);
  EXPECT_NEAR(lm.point.static_friction, truth.static_friction, 0.01 * truth.static_friction);
  EXPECT_GE(lm.taken, 2);
  EXPECT_LE(lm.taken, 6);
  // two steps at the start and before each later point, up to four tries per point
  EXPECT_LE(points, 2 + 2 * (lm.taken - 1) + 4 * 6);
  // on the straight valley of the plain case it comes down as the chord does
  ModelParams near = truth;
  near.static_friction = truth.static_friction * 1.3;
  near.restitution = truth.restitution - 0.06;
  auto plain = [&](const std::vector<ModelParams>& qs) {
    std::vector<std::vector<double>> out;
    for (const ModelParams& q : qs) out.insert(out.end(), kBeds, fs.simulate(q));
    return out;
  };
  const std::vector<std::vector<double>> near_runs = plain({near});
  const double c1 = score(near_runs);
  const GaussNewtonRefit straight = gauss_newton_refine(fs, fs, free, near, near_runs, c1, plain,
                                                        score, 6, 0.06, 0.01, yes, 3, true);
  EXPECT_LT(straight.chi2, 0.01 * c1);
}

// refit_profile on "full runs" that are the reduced model (plus a packing offset per bed that
// cancels in a bed's differences), recorded without noise at the truth: restitution's profile
// along a straight path that moves friction with it (direction (1, 1)), where the true
// profile keeps friction at the truth. Friction is some thousand times steeper in chi^2 than
// restitution here, so the path leaves the valley at once. The true profile (friction refitted
// at each restitution, by a scan and a golden-section search here) is what the refits must
// reach; where they bring an end inside, the profile goes on further out.
TEST(DiagnosisFull, ProfileRefitFollowsAValleyTheStraightPathMisses) {
  const FeatureSet fs = build_features(synthesize(clean_spec()), Holdout::none);
  const std::size_t nf = fs.features.size(), beds = 3;
  const ModelParams truth = clean_spec().truth;
  auto runs_at = [&](const ModelParams& q) {
    std::vector<std::vector<double>> out;
    const std::vector<double> sim = fs.simulate(q);
    for (std::size_t b = 0; b < beds; ++b) {
      std::vector<double> x = sim;
      for (std::size_t f = 0; f < nf; ++f)
        x[f] += (static_cast<double>(b) - 1.0) * 0.4 * fs.features[f].sigma;
      out.push_back(x);
    }
    return out;
  };
  auto chi2_of = [&](const std::vector<double>& m) {
    double c = 0;
    for (std::size_t f = 0; f < nf; ++f) {
      if (fs.features[f].n_fit == 0) continue;
      if (!std::isfinite(m[f])) return std::nan("");
      const double z = (fs.features[f].observed - m[f]) / fs.features[f].sigma;
      c += z * z;
    }
    return c;
  };
  auto mean = [&](const std::vector<std::vector<double>>& runs) {
    std::vector<double> m(nf, 0.0);
    for (const auto& x : runs)
      for (std::size_t f = 0; f < nf; ++f) m[f] += x[f] / static_cast<double>(runs.size());
    return m;
  };
  const double e_lo = 0.05, e_span = 0.99 - 0.05, f_lo = 0.02, f_span = 1.5 - 0.02;
  const double s2 = std::sqrt(0.5), a = 0.034;
  const ModelParams point = truth;
  // the true profile at offset t (restitution moved by t s2 in normalised units): the lowest
  // chi^2 over friction
  std::map<double, double> profile_at;
  auto true_profile = [&](double t) {
    if (const auto known = profile_at.find(t); known != profile_at.end()) return known->second;
    ModelParams q = point;
    q.restitution = e_lo + ((point.restitution - e_lo) / e_span + t * s2) * e_span;
    auto at = [&](double u) {
      q.static_friction = f_lo + f_span * u;
      return chi2_of(fs.simulate(q));
    };
    // a scan of 21 points, then a golden-section search (one new point per step) in the
    // bracket of the best: some 60 runs per offset (the sanitizers' build runs it too)
    constexpr int kScan = 20;
    int best = 0;
    std::vector<double> c;
    for (int i = 0; i <= kScan; ++i) {
      c.push_back(at(static_cast<double>(i) / kScan));
      if (c[static_cast<std::size_t>(i)] < c[static_cast<std::size_t>(best)]) best = i;
    }
    double lo = std::max(0, best - 1) / static_cast<double>(kScan);
    double hi = std::min(kScan, best + 1) / static_cast<double>(kScan);
    const double g = (std::sqrt(5.0) - 1) / 2;
    double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo);
    double c1 = at(x1), c2 = at(x2);
    for (int i = 0; i < 36; ++i) {  // the bracket to 0.1 * 0.618^36, some 3e-9 of the range
      if (c1 < c2) {
        hi = x2;
        x2 = x1;
        c2 = c1;
        x1 = hi - g * (hi - lo);
        c1 = at(x1);
      } else {
        lo = x1;
        x1 = x2;
        c1 = c2;
        x2 = lo + g * (hi - lo);
        c2 = at(x2);
      }
    }
    return profile_at[t] = std::min({c[static_cast<std::size_t>(best)], c1, c2});
  };
  FullRidge r;
  r.parameter = "restitution";
  r.beds = static_cast<int>(beds);
  r.free = {"restitution", "static_friction"};
  r.unit_value = {(point.restitution - e_lo) / e_span, (point.static_friction - f_lo) / f_span};
  r.direction = {s2, s2};
  r.naive_variance = 1.0;
  r.wald_lo = {point.restitution, point.static_friction};
  r.wald_hi = r.wald_lo;
  r.t = {-2 * a, -a, 0.0, a, 2 * a};
  r.tested = 2;
  // a threshold that holds +-2a and not +-3a on the true profile (it is asymmetric: 24.5 and
  // 37.9 at -2a and 2a, 46.0 and 89.9 at -3a and 3a)
  const double inside = std::max(true_profile(2 * a), true_profile(-2 * a));
  const double outside = std::min(true_profile(3 * a), true_profile(-3 * a));
  ASSERT_LT(inside, 0.9 * outside);
  r.threshold = 0.5 * (inside + outside);
  const std::vector<ModelParams> along = ridge_points(r, point);
  std::vector<std::vector<double>> along_runs;
  for (const ModelParams& q : along)
    for (const auto& x : runs_at(q)) along_runs.push_back(x);
  std::vector<double> chi2;
  for (std::size_t i = 0, k = 0; i < r.t.size(); ++i)
    chi2.push_back(chi2_of(mean(runs_at(i == r.tested ? point : along[k++]))));
  profile_ridge(r, chi2);
  // the straight path: friction's error puts both first offsets outside
  ASSERT_EQ(r.lowest, 2u);
  ASSERT_EQ(r.beyond_lo, 1u);
  ASSERT_EQ(r.beyond_hi, 3u);
  ASSERT_GT(std::min(chi2[1], chi2[3]), 10 * r.threshold);
  int points = 0;
  const BedRuns run = [&](const std::vector<ModelParams>& qs) {
    std::vector<std::vector<double>> out;
    for (const ModelParams& q : qs) {
      ++points;
      EXPECT_DOUBLE_EQ(q.plasticity_ratio, point.plasticity_ratio);  // not a free parameter
      for (const auto& x : runs_at(q)) out.push_back(x);
    }
    return out;
  };
  auto refit = [&](int iterations, int beyond, std::vector<double>& c) {
    FullRidge out = r;
    c = chi2;
    ProfileRefitOptions o;
    o.iterations = iterations;
    o.beyond = beyond;
    refit_profile(out, c, point, along_runs, fs, fs, chi2_of, run, o);
    return out;
  };
  // one Gauss-Newton point per offset, no offset added: the step by hand at offset -a
  {
    std::vector<double> c1;
    const FullRidge one = refit(1, 0, c1);
    const ModelParams q = along[1];
    std::vector<ModelParams> steps = {q};  // the finite-difference step: 0.06 of the range up
    steps[0].static_friction = f_lo + ((q.static_friction - f_lo) / f_span + 0.06) * f_span;
    const ModelParams gn =
        gauss_newton_step(fs, fs, {"static_friction"}, q, runs_at(q), steps, runs_at(steps[0]));
    ASSERT_EQ(one.refit[1].size(), 2u);
    EXPECT_NEAR(c1[1], chi2_of(fs.simulate(gn)), 1e-6 * c1[1]);
    EXPECT_DOUBLE_EQ(one.refit[1][0], q.restitution);  // the profiled parameter stays
    EXPECT_NEAR(one.refit[1][1], gn.static_friction, 1e-12);
    EXPECT_EQ(one.added_offsets, 0);
    EXPECT_EQ(one.t.size(), 5u);
    EXPECT_DOUBLE_EQ(one.chi2_path[1], chi2[1]);
    // the refit brought -a and a inside, so the next offsets out were refitted too: a step
    // and one point each (a point that fit worse would have been halved: one more)
    int refitted = 0;
    for (std::size_t i = 0; i < 5; ++i) {
      EXPECT_LE(one.refit_steps[i], 1) << i;
      refitted += one.refit_steps[i];
    }
    EXPECT_GE(refitted, 2);
    EXPECT_GE(points, 2 * refitted);
    EXPECT_LE(points, 3 * 4);
  }
  points = 0;
  std::vector<double> c3;
  const FullRidge it = refit(4, 3, c3);
  // every offset but the tested one refitted to the true profile within the stopping rule (a
  // tenth of the threshold); the ends of the plan brought inside, the profile went on to +-3a,
  // where the true profile is outside again
  ASSERT_EQ(it.added_offsets, 2);
  ASSERT_EQ(it.t.size(), 7u);
  EXPECT_NEAR(it.t.front(), -3 * a, 1e-12);
  EXPECT_NEAR(it.t.back(), 3 * a, 1e-12);
  EXPECT_EQ(it.tested, 3u);
  EXPECT_DOUBLE_EQ(it.t[it.tested], 0.0);
  ASSERT_GT(std::min(true_profile(3 * a), true_profile(-3 * a)), r.threshold);
  for (std::size_t i = 0; i < it.t.size(); ++i) {
    if (i == it.tested) continue;
    const double expect = true_profile(it.t[i]);
    EXPECT_GE(c3[i], expect - 1e-6 * expect) << i;
    EXPECT_LT(c3[i] - expect, 0.1 * r.threshold) << i;
    EXPECT_GE(it.refit_steps[i], 1) << i;
    ASSERT_EQ(it.refit[i].size(), 2u) << i;
    EXPECT_LT(std::abs(it.refit[i][1] - truth.static_friction), 0.1 * a * s2 * f_span) << i;
    EXPECT_NEAR(it.refit[i][0], e_lo + (r.unit_value[0] + it.t[i] * s2) * e_span, 1e-12) << i;
    EXPECT_DOUBLE_EQ(it.chi2[i], c3[i]) << i;
  }
  EXPECT_GT(it.chi2_path.front(), 10 * r.threshold);  // the path's own point at the added offset
  EXPECT_FALSE(it.open_lo || it.open_hi);
  EXPECT_EQ(it.beyond_lo, 0u);
  EXPECT_EQ(it.beyond_hi, 6u);
  // the segment ends between 2a and 3a each side, where the true profile crosses the
  // threshold (within the interpolation between the refitted offsets)
  EXPECT_LT(it.t_lo, -2 * a);
  EXPECT_GT(it.t_lo, -3 * a);
  EXPECT_GT(it.t_hi, 2 * a);
  EXPECT_LT(it.t_hi, 3 * a);
  EXPECT_NEAR(it.lo[0], e_lo + (r.unit_value[0] + it.t_lo * s2) * e_span, 1e-12);
  // 4 offsets refitted (a step and 1 to 4 points each, a halved one more) and 2 added (the
  // path's point and the carried one each)
  EXPECT_GE(points, 4 * 2 + 2 * 2 + 2);
  EXPECT_LE(points, 6 * (1 + 2 * 4) + 2 * 2);
  // refusals: the least determined combination has no parameter to hold; runs that do not
  // match the offsets; no iteration
  FullRidge ls = r;
  ls.parameter.clear();
  std::vector<double> c0 = chi2;
  ProfileRefitOptions o;
  EXPECT_THROW(refit_profile(ls, c0, point, along_runs, fs, fs, chi2_of, run, o),
               std::invalid_argument);
  FullRidge bad = r;
  EXPECT_THROW(refit_profile(bad, c0, point, {along_runs.front()}, fs, fs, chi2_of, run, o),
               std::invalid_argument);
  ProfileRefitOptions none;
  none.iterations = 0;
  EXPECT_THROW(refit_profile(bad, c0, point, along_runs, fs, fs, chi2_of, run, none),
               std::invalid_argument);
}
