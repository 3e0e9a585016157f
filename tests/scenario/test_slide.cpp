// slide scenario: a flat-resting seed on a flat soil layer (layer "plane") slips at atan(mu_s)
// without adhesion; EEPA adhesion raises the slip angle; the ci preset against stored values.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "cli.h"
#include "slide_case.h"

namespace seedsim::slide {
namespace {

struct Outcome {
  std::vector<TrialResult> trials;
  double mean = 0.0, sd = 0.0, mu_s = 0.0;
};

Outcome run_preset(const std::string& contacts, const std::vector<std::string>& sets) {
  scenario::CommonOptions opt("slide");
  opt.preset = "ci";
  opt.contacts = contacts;
  opt.sets = sets;
  scenario::Setup s = scenario::Setup::load(opt);
  const SlideSpec spec = SlideSpec::read(s.config);
  s.config.finish();
  World w(s.world_config());
  SlideRun run(w, s.seed, s.params, spec, nullptr);
  w.initialize();
  while (w.time() < spec.end_time()) {
    w.step();
    if (!run.observe(w)) break;
  }
  Outcome o;
  o.trials = run.trials();
  std::tie(o.mean, o.sd) = slip_statistics(o.trials);
  o.mu_s = s.params.seed_soil.static_friction;
  return o;
}

/// The ci preset as shipped (eepa, soil_20), run once for the two tests that need it.
const Outcome& ci_outcome() {
  static const Outcome o = run_preset("eepa", {});
  return o;
}

void print(const char* what, const Outcome& o) {
  std::printf("%s: slip %.3f deg (sd %.3f), atan(mu_s) %.3f deg; trials", what, o.mean, o.sd,
              std::atan(o.mu_s) * 180 / M_PI);
  for (const TrialResult& t : o.trials) std::printf(" %.3f", t.slip_angle_deg);
  std::printf("\n");
}

TEST(Slide, WithoutAdhesionSlipsAtTheFrictionAngle) {
  for (const char* mu : {"0.19", "0.4"}) {
    const Outcome o = run_preset("hertz-mindlin", {std::string("seed_soil.static_friction=") + mu});
    print((std::string("hertz-mindlin, mu_s ") + mu).c_str(), o);
    const double expected = std::atan(o.mu_s) * 180 / M_PI;
    for (const TrialResult& t : o.trials) {
      ASSERT_TRUE(t.slipped);
      EXPECT_NEAR(t.slip_angle_deg, expected, 1.5);
    }
  }
}

TEST(Slide, AdhesionRaisesTheSlipAngle) {
  // The same EEPA law with and without surface energy (soil_20: 1.12 J/m^2).
  const Outcome dry = run_preset("eepa", {"seed_soil.surface_energy=0"});
  const Outcome& wet = ci_outcome();
  print("eepa, no surface energy", dry);
  print("eepa, 1.12 J/m^2", wet);
  EXPECT_NEAR(dry.mean, std::atan(dry.mu_s) * 180 / M_PI, 1.5);
  for (std::size_t k = 0; k < wet.trials.size(); ++k) {
    // A seed held until max_tilt_deg counts as raised (no slip angle at all).
    const double a = wet.trials[k].slipped ? wet.trials[k].slip_angle_deg : 90.0;
    EXPECT_GT(a, dry.trials[k].slip_angle_deg + 1.0) << "trial " << k + 1;
  }
}

TEST(Slide, CiPresetMatchesStoredValues) {
  // Stored from the ci run (eepa, soil_20) when this test was written; a change beyond the
  // tolerance is a change of results and needs its own commit saying why.
  constexpr double kStoredMean = 26.622;  // deg (trials 23.29, 25.34, 31.24)
  constexpr double kTolerance = 0.5;      // deg
  const Outcome& o = ci_outcome();
  print("ci preset", o);
  for (const TrialResult& t : o.trials) EXPECT_TRUE(t.slipped);
  EXPECT_NEAR(o.mean, kStoredMean, kTolerance);
}

}  // namespace
}  // namespace seedsim::slide
