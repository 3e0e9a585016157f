// repose scenario, ci preset: both measurements of the pile match the values stored when this
// test was written (a change beyond the tolerance is a change of results: its own commit,
// saying why), and the mix is 4:3 soil:seed by mass.
//
// The 2-degree agreement of the two measurements is checked on a cone of known angle
// (test_repose_measure: rendered side view against positions). The ci pile is only ~14 mm
// high, about one seed length, and lumpy (8 seeds, cohesive soil): its two measurements
// differ by several degrees, which is recorded here as a stored difference, not hidden.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "cli.h"
#include "repose_case.h"

namespace seedsim::repose {
namespace {

TEST(Repose, CiPresetMatchesStoredValuesWithAFourToThreeMix) {
  // Stored from the ci run at commit 94777fd's engine (neighbour lists). The pile is a chaotic
  // outcome of ~300 collisions: the engine's change of force summation order before that
  // commit moved the two values by 0.7 and 2.8 degrees, hence the tolerance; the same build
  // reproduces them bit for bit.
  constexpr double kStoredImage = 38.568;      // deg, mean of the two side views
  constexpr double kStoredParticles = 44.421;  // deg, mean of the four sectors
  constexpr double kTolerance = 3.0;           // deg
  scenario::CommonOptions opt("repose");
  opt.preset = "ci";
  opt.quiet = true;
  scenario::Setup s = scenario::Setup::load(opt);
  const ReposeSpec spec = ReposeSpec::read(s.config);
  s.config.finish();
  const scenario::Bed bed = scenario::prepare_bed(s.bed_spec, s.params_for_bed, opt.cache(), false);
  World w(s.world_config());
  ReposeRun run(w, s.seed, s.params, spec, bed, 1);
  w.initialize();
  while (w.time() < run.end_time()) w.step();
  const PileMeasure m = measure_pile(run.spheres(w), run.surface_z(),
                                     0.5 * std::min(bed.spec.length, bed.spec.width), spec);
  std::printf(
      "repose ci: %d seeds, %d soil, image %.2f deg (views %.2f %.2f), particles %.2f "
      "deg, pile %.1f mm high\n",
      run.seeds(), run.soil_particles(), m.image_deg, m.view_y.angle_deg, m.view_x.angle_deg,
      m.particles_deg, 1e3 * (m.particles.apex_z - run.surface_z()));
  // Same pile, same definition of the flanks: the methods differ by roughness only.
  EXPECT_NEAR(m.image_deg - m.particles_deg, kStoredImage - kStoredParticles, kTolerance);
  EXPECT_NEAR(m.image_deg, kStoredImage, kTolerance);
  EXPECT_NEAR(m.particles_deg, kStoredParticles, kTolerance);
  // Soil : seed = 4 : 3 by mass, within one soil particle.
  const double seed_mass = run.seeds() * s.seed.mass;
  const double soil_mass = run.soil_particles() * bed.clumps[0].mass;
  EXPECT_NEAR(soil_mass / seed_mass, 4.0 / 3.0, bed.clumps[0].mass / seed_mass);
}

}  // namespace
}  // namespace seedsim::repose
