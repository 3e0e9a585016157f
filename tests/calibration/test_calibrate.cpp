// calibrate end to end. First on the identity model (src/sweep/identity.h), whose answer is
// known: the screening must keep exactly static friction, surface energy and plasticity ratio;
// the chosen set must give the target on the *true* function; the validation runs and the
// slide's relative error must be what the closed form says; the report and its figures must
// exist; a second invocation must recompute nothing. Then on the repose scenario's ci preset.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <set>

#include "calibration/design_csv.h"
#include "calibration/model.h"
#include "sweep/identity.h"
#include "sweep/sweep_file.h"
#include "sweep_test_util.h"

using namespace seedsim::sweep;
using seedsim::calibration::Design;
using seedsim::calibration::LinearModelFit;
using seedsim::calibration::ModelSpec;
using seedsim::calibration::read_design_csv;

namespace {

nlohmann::json read_json(const std::filesystem::path& p) {
  return nlohmann::json::parse(sweep_test::read(p));
}

bool is_png(const std::filesystem::path& p) {
  const std::string s = sweep_test::read(p);
  return s.size() > 1000 && s.substr(1, 3) == "PNG";
}

}  // namespace

TEST(CalibrateIdentity, KnownFactorsKnownOptimumReportAndResume) {
  const auto dir = sweep_test::scratch();
  const std::vector<std::string> cmd{SEEDSIM_CALIBRATE_EXE,
                                     "--scenario",
                                     "identity",
                                     "--slide-scenario",
                                     "identity",
                                     "--moisture",
                                     "20",
                                     "--slide-measured",
                                     "16.0",
                                     "-o",
                                     (dir / "cal").string(),
                                     "-j",
                                     "2"};
  ASSERT_EQ(sweep_test::run(cmd, dir / "run1.log"), 0) << sweep_test::read(dir / "run1.log");
  const auto j = read_json(dir / "cal" / "calibration.json");

  // Screening: exactly the three factors the identity model depends on.
  std::set<std::string> kept;
  for (const auto& k : j["composite_factors"]) kept.insert(k.get<std::string>());
  EXPECT_EQ(kept, (std::set<std::string>{"seed_soil.static_friction", "seed_soil.surface_energy",
                                         "seed_soil.plasticity_ratio"}));
  EXPECT_EQ(j["screening"]["runs"], 13);  // PB12 + 1 centre
  EXPECT_EQ(j["composite"]["runs"], 20);  // CCD k = 3: 8 + 6 + 6 centre

  // The chosen set, evaluated on the noise-free function: the target within 0.3 deg (the noise
  // is 0.3 deg per run; the fit averages 20 runs, its prediction error near the centre is
  // about 0.1 deg, so 0.3 is three of those).
  identity::Inputs x;  // held factors at the centres of their ranges, as calibrate holds them
  x.restitution = 0.45;
  x.rolling_friction = 0.055;
  x.tensile_exponent = 2.5;
  x.tangential_multiplier = 0.7;
  x.static_friction = j["chosen"]["seed_soil.static_friction"];
  x.surface_energy = j["chosen"]["seed_soil.surface_energy"];
  x.plasticity_ratio = j["chosen"]["seed_soil.plasticity_ratio"];
  EXPECT_NEAR(j["chosen_predicted"].get<double>(), 36.05, 1e-6);
  EXPECT_NEAR(identity::repose_deg(x), 36.05, 0.3);
  EXPECT_GT(j["family_size"].get<int>(), 10);  // a surface of solutions, not one point

  // Validation: 3 runs at the chosen set (seeds base + 100000 + i); their mean is reported.
  EXPECT_EQ(j["validation"]["runs"], 3);
  const SweepFile v = SweepFile::read(dir / "cal" / "validation.h5");
  double mean = 0;
  for (std::size_t i = 0; i < 3; ++i) {
    const auto seed = static_cast<std::uint64_t>(v.spec().seed_of(i));
    mean += (identity::repose_deg(x) + 0.3 * identity::normal(seed, 0)) / 3.0;
  }
  EXPECT_NEAR(j["validation"]["mean"].get<double>(), mean, 1e-9);
  // Slide: the relative error against the measured 16 deg, from the closed form.
  const SweepFile s = SweepFile::read(dir / "cal" / "slide.h5");
  const double slip = identity::slip_deg(x) +
                      0.3 * identity::normal(static_cast<std::uint64_t>(s.spec().seed_of(0)), 1);
  EXPECT_NEAR(j["slide"]["simulated"].get<double>(), slip, 1e-9);
  EXPECT_NEAR(j["slide"]["relative_error_percent"].get<double>(),
              100.0 * std::abs(slip - 16.0) / 16.0, 1e-9);

  // The report and its figures.
  const std::string md = sweep_test::read(dir / "cal" / "report.md");
  for (const char* png : {"screening_pareto.png", "ccd_pareto.png", "contour_0_1.png",
                          "contour_0_2.png", "contour_1_2.png"}) {
    EXPECT_NE(md.find(std::string("](") + png + ")"), std::string::npos) << png;
    EXPECT_TRUE(is_png(dir / "cal" / png)) << png;
  }
  EXPECT_NE(md.find("## 5. Validation"), std::string::npos);

  // Again: every stage is on record, nothing runs, the files are unchanged.
  const SweepFile ccd1 = SweepFile::read(dir / "cal" / "ccd.h5");
  ASSERT_EQ(sweep_test::run(cmd, dir / "run2.log"), 0) << sweep_test::read(dir / "run2.log");
  const std::string log2 = sweep_test::read(dir / "run2.log");
  for (const char* stage : {"screening: 13 runs, 13 already recorded (0 failed), 0 to run",
                            "ccd: 20 runs, 20 already recorded (0 failed), 0 to run",
                            "validation: 3 runs, 3 already recorded (0 failed), 0 to run",
                            "slide: 1 runs, 1 already recorded (0 failed), 0 to run"})
    EXPECT_NE(log2.find(stage), std::string::npos) << stage << "\n" << log2;
  const SweepFile ccd2 = SweepFile::read(dir / "cal" / "ccd.h5");
  for (std::size_t i = 0; i < ccd1.results().size(); ++i)
    EXPECT_EQ(ccd1.results()[i].finished, ccd2.results()[i].finished);
  EXPECT_EQ(read_json(dir / "cal" / "calibration.json"), j);
}

TEST(CalibrateIdentity, ClearErrors) {
  const auto dir = sweep_test::scratch();
  EXPECT_EQ(sweep_test::run({SEEDSIM_CALIBRATE_EXE, "--scenario", "identity"}, dir / "a.log"), 1);
  EXPECT_NE(sweep_test::read(dir / "a.log").find("--target"), std::string::npos);
  EXPECT_EQ(sweep_test::run({SEEDSIM_CALIBRATE_EXE, "--moisture", "30"}, dir / "b.log"), 1);
  EXPECT_NE(sweep_test::read(dir / "b.log").find("15, 20 and 25"), std::string::npos);
  EXPECT_EQ(sweep_test::run({SEEDSIM_CALIBRATE_EXE, "--scenario", "nosuch", "--target", "30", "-o",
                             (dir / "c").string()},
                            dir / "c.log"),
            1);
  EXPECT_NE(sweep_test::read(dir / "c.log").find("unknown scenario 'nosuch'"), std::string::npos);
  EXPECT_EQ(sweep_test::run({SEEDSIM_CALIBRATE_EXE, "--help"}, dir / "h.log"), 0);
  EXPECT_NE(sweep_test::read(dir / "h.log").find("--slide-measured"), std::string::npos);
}

// calibrate on the repose scenario's ci preset (a DEM run each, ~16 s of CPU on this machine
// type): one factor, soil-soil surface energy over 0.2 .. 4 J/m^2, five levels, target the
// paper's 36.05 deg (20 % moisture), one validation run, the slide's ci preset at the chosen
// set. What is checked:
//  - every run is done (the runner drives the real scenarios: presets, --set, seeds, summaries);
//  - the sweep's recorded angle of run 0 equals a direct `repose` run with the same overrides
//    and seed, bit for bit (parameters arrive by name exactly as a user's --set);
//  - the outcome agrees with the DEM data: the quadratic refitted here from ccd.csv is scanned
//    over the range; if it reaches 36.05 deg, calibrate must have succeeded and its validation
//    run must lie within 5 deg of the target and the slide's relative error against 26.62 deg
//    (slide ci, soil_20, scenarios/README.md) below 10 %; if it does not, calibrate must have
//    said so (exit status 2 and the report's sentence). 5 deg: the ci pile (8 seeds, ~300 soil
//    particles) is a lumpy mound whose image angle moves by about 3 deg from seed to seed.
// Measured on this machine: the five piles gave 33.9 .. 39.4 deg with no trend (residual sd
// 3.1 deg, R^2 0.05), the surface stays above 36.05: the ci pile does not resolve this factor,
// and calibrate reports the target as not reached. That is the ci preset's limit (it is a
// smoke-size pile), not the loop's; the loop's correctness is proven on the identity model.
// SEEDSIM_TEST_REPOSE_EXE / SEEDSIM_TEST_SLIDE_EXE may name other executables (a developer
// whose tree's engine is mid-change); by default this build's.
#ifdef SEEDSIM_REPOSE_EXE_DEFAULT
TEST(CalibrateRepose, CiPresetOutcomeAgreesWithTheSimulatedSurface) {
  const auto dir = sweep_test::scratch();
  const char* rep_env = std::getenv("SEEDSIM_TEST_REPOSE_EXE");
  const char* sli_env = std::getenv("SEEDSIM_TEST_SLIDE_EXE");
  const std::string repose = rep_env ? rep_env : "repose", slide = sli_env ? sli_env : "slide";
  const double target = 36.05;
  const std::vector<std::string> cmd{SEEDSIM_CALIBRATE_EXE,
                                     "--scenario",
                                     repose,
                                     "--preset",
                                     "ci",
                                     "--screening",
                                     "none",
                                     "-f",
                                     "soil_soil.surface_energy:J/m^2:0.2:4",
                                     "--ccd-centre",
                                     "1",
                                     "--target",
                                     "36.05",
                                     "--validation-replicates",
                                     "1",
                                     "--slide-scenario",
                                     slide,
                                     "--slide-measured",
                                     "26.62",
                                     "-o",
                                     (dir / "cal").string(),
                                     "-j",
                                     "2"};
  const int status = sweep_test::run(cmd, dir / "cal.log");
  ASSERT_TRUE(status == 0 || status == 2) << sweep_test::read(dir / "cal.log");
  const SweepFile ccd = SweepFile::read(dir / "cal" / "ccd.h5");
  EXPECT_EQ(ccd.count(Status::done), 5u);

  // Run 0 again by hand.
  std::vector<std::string> direct{
      repose.find('/') != std::string::npos ? repose : std::string(SEEDSIM_REPOSE_EXE_DEFAULT),
      "--preset",
      "ci",
      "--quiet",
      "--out",
      (dir / "direct").string()};
  for (const auto& a : ccd.spec().assignments(0)) direct.insert(direct.end(), {"--set", a});
  ASSERT_EQ(sweep_test::run(direct, dir / "direct.log"), 0) << sweep_test::read(dir / "direct.log");
  const auto d = read_json(dir / "direct" / "repose_summary.json");
  EXPECT_EQ(d["repose_angle_deg"].get<double>(), ccd.response("repose_angle_deg")[0]);

  // The surface from the design file calibrate wrote, scanned over the range.
  const Design design = read_design_csv(dir / "cal" / "ccd.csv");
  const LinearModelFit fit(design, "repose_angle_deg",
                           ModelSpec::make(1, {0}, ModelSpec::Order::quadratic));
  double lo = 1e300, hi = -1e300;
  for (int k = 0; k <= 400; ++k) {
    const double y = fit.predict_coded(Eigen::VectorXd::Constant(1, -1.0 + k / 200.0));
    lo = std::min(lo, y);
    hi = std::max(hi, y);
  }
  const auto j = read_json(dir / "cal" / "calibration.json");
  if (target > lo + 0.01 && target < hi - 0.01) {
    EXPECT_EQ(status, 0) << "surface " << lo << " .. " << hi;
    ASSERT_TRUE(j["reached"].get<bool>());
    EXPECT_NEAR(j["validation"]["mean"].get<double>(), target, 5.0);
    EXPECT_LT(j["slide"]["relative_error_percent"].get<double>(), 10.0);
  } else if (target < lo - 0.01 || target > hi + 0.01) {
    EXPECT_EQ(status, 2) << "surface " << lo << " .. " << hi;
    EXPECT_FALSE(j["reached"].get<bool>());
    EXPECT_NE(sweep_test::read(dir / "cal" / "report.md").find("does not reach 36.05"),
              std::string::npos);
  }
}
#endif
