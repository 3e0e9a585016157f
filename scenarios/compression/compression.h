#pragma once
// compression: the texture-analyser test of the paper (section 2.1, Figure 9, Table 1). A seed
// fixed to the probe, flat side down, is pressed into a levelled soil bed at a set speed until
// it has travelled `max_depth` past first touch, then withdrawn at the same speed. The force on
// the probe (positive pushing into the soil, negative when the soil holds the seed back) is
// recorded against the probe's travel past first touch.
//
// The probe's path is fixed before the run (World motion is set up front): first touch is found
// geometrically, as the smallest vertical travel that brings a seed sphere onto a bed sphere,
// and the seed starts `start_gap` above it. The first step with a seed contact is the measured
// first touch; the summary reports the depth actually reached past it.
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
  double probe_speed = 0.02;     ///< (unit: m/s)
  double max_depth = 1.45e-3;    ///< travel past first touch (unit: m)
  double start_gap = 0.2e-3;     ///< (unit: m)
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
  double time = 0;          ///< since first touch (unit: s)
  double displacement = 0;  ///< probe travel past first touch (unit: m)
  double force = 0;         ///< on the probe, + into the soil (unit: N)
  bool withdrawing = false;
};

struct CompressionResult {
  std::vector<CompressionSample> curve;  ///< every step from first touch on
  nlohmann::ordered_json summary;
  bool inertia_ok = true;
};

/// Runs the scenario with these options (the executable's main() is a thin wrapper, so tests
/// run it in-process). Writes <out>/compression.h5 (+ .xdmf), <out>/compression.png,
/// <out>/recording/ (experiment.toml + compression_<trial>.csv) and the summary JSON.
CompressionResult run_compression(const CommonOptions& opt);

}  // namespace seedsim::scenario
