#pragma once
// compression: the texture-analyser test of the paper (section 2.1, Figure 9, Table 1). A seed
// fixed to the probe, flat side down, approaches a levelled soil bed at the probe speed until
// the force on the probe reaches the trigger force, is pressed on to `max_depth` past that
// trigger point, then withdrawn at the same speed. The force on the probe (positive pushing
// into the soil, negative when the soil holds the seed back) is recorded against the probe's
// travel past the trigger point, as a texture analyser records it (time and displacement 0 at
// the trigger).
//
// Why a trigger and not the geometric first touch: the bed's surface under the seed's
// footprint is not its mean surface, and the first sphere touched may be a loose one that
// gives way. A probe path counted from a geometric first touch reached only 1.165 mm of its
// 1.45 mm in the paper preset; counted from the trigger, the stroke is the set depth.
//
// How, with the world's motion fixed up front: the approach runs in a world whose probe moves
// down at the probe speed for at most `trigger_search` past the geometric first touch (never
// into the floor). At the step where the force reaches the trigger, that world is
// checkpointed; a second world, identical but for the probe's path (down until `max_depth`
// past the trigger time, then up), loads the checkpoint and continues. Prescribed poses are
// closed-form functions of time and the two paths agree up to the trigger, so the second world
// continues exactly the first (World::load_checkpoint: bit-identical continuation; this relies
// on World::setup_hash not covering a prescribed body's path, which it does not); the
// HDF5 trajectory is appended as on a resume. If the trigger is not reached within the search,
// the run stops with a ParameterError naming compression.trigger_force_N.
//
// Speed-up: a faster probe is allowed when the bed's kinetic energy stays small against the
// elastic energy stored in the contacts at peak load (the ratio is printed and written as
// inertia_ratio; above compression.inertia_limit the run exits with status 3).
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli.h"

namespace seedsim::scenario {

struct CompressionSpec {
  double probe_speed = 0.02;   ///< (unit: m/s)
  double max_depth = 1.45e-3;  ///< travel past the trigger point (unit: m)
  double start_gap = 0.2e-3;   ///< above the geometric first touch at the start (unit: m)
  /// The force that starts the stroke (unit: N). See the presets for the value and its source.
  double trigger_force = 9.81e-4;
  /// How far past the geometric first touch the probe may travel looking for the trigger
  /// before the run is refused (unit: m).
  double trigger_search = 2e-3;
  std::string trigger_where;     ///< "file:line" of compression.trigger_force_N (for errors)
  double hold = 0.005;           ///< bed settles before the probe moves (unit: s)
  double withdraw_extra = 1e-3;  ///< above the start height on the way up (unit: m)
  double inertia_limit = 0.05;   ///< (unit: -)
  double sample_rate = 5000;     ///< recording-set rows per second (unit: Hz)
  /// The instrument's force resolution (unit: N): a withdrawal force less negative than minus
  /// this is no pull-off. Hertz-Mindlin's viscous damping keeps its tensile part while two
  /// spheres separate (README, law choices), a transient pull of ~1e-5 N that is not adhesion.
  double force_resolution = 1e-4;
  int trial = 1;
  /// Reads compression.* (keys with units in their names: probe_speed_mm_s, ...).
  static CompressionSpec read(Config& c);
};

struct CompressionSample {
  double time = 0;          ///< since the trigger point (unit: s)
  double displacement = 0;  ///< probe travel past the trigger point (unit: m)
  double force = 0;         ///< on the probe, + into the soil (unit: N)
  bool withdrawing = false;
};

struct CompressionResult {
  std::vector<CompressionSample> curve;  ///< every step from the trigger point on
  nlohmann::ordered_json summary;
  bool inertia_ok = true;
};

/// Runs the scenario with these options (the executable's main() is a thin wrapper, so tests
/// run it in-process). Writes <out>/compression.h5 (+ .xdmf), <out>/compression.png,
/// <out>/recording/ (experiment.toml + compression_<trial>.csv) and the summary JSON.
CompressionResult run_compression(const CommonOptions& opt);

}  // namespace seedsim::scenario
