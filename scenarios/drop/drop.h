#pragma once
// drop: the bedding stage. A seed is released at rest, its lowest point `height` above the
// levelled soil surface, flat side down and then tilted by `tilt_deg` about its long axis; it
// falls, bounces on the soil and comes to rest. Measured: the impact speed (at first contact),
// for each flight after an impact how high the seed's lowest point rose above its lift-off
// (rebound_height_mm; a bounce rises more than bounce_min_mm) and its apex above the soil
// surface (rebound_apex_mm; it may be below 0 when the seed sits in its own dent), how far the seed
// ends from where it first touched, and when it came to rest (speed of every point below
// rest_speed_m_s for rest_time_s). The total mechanical energy (kinetic + potential + stored
// elastic, of every body) is tracked each step; its largest rise is reported as energy_max_rise_J
// (it must not rise: the walls are static and every law dissipates).
#include <nlohmann/json.hpp>
#include <vector>

#include "cli.h"

namespace seedsim::scenario {

struct DropSpec {
  double height = 0.02;         ///< lowest point above the soil surface at release (unit: m)
  double tilt_deg = 0;          ///< about the seed's long axis after flat side down (unit: deg)
  double duration = 0.4;        ///< longest simulated time (unit: s)
  double rest_speed = 0.01;     ///< (unit: m/s)
  double rest_time = 0.02;      ///< (unit: s)
  double bounce_min = 0.05e-3;  ///< (unit: m)
  double frame_rate = 500;      ///< recording-set rows per second, as a camera (unit: Hz)
  int trial = 1;
  /// Reads drop.{height_mm, tilt_deg, duration_s, rest_speed_m_s, rest_time_s, bounce_min_mm,
  /// frame_rate_hz, trial}.
  static DropSpec read(Config& c);
};

struct DropSample {
  double time = 0;    ///< since release (unit: s)
  double x = 0;       ///< centre of mass, horizontal along the seed's initial long axis (unit: m)
  double y = 0;       ///< centre of mass, horizontal across it (unit: m)
  double z = 0;       ///< centre of mass above the soil surface (unit: m)
  double z_low = 0;   ///< lowest point above the soil surface (unit: m)
  double energy = 0;  ///< kinetic + potential + stored of the whole world (unit: J)
};

struct DropResult {
  std::vector<DropSample> track;  ///< at the frame rate
  nlohmann::ordered_json summary;
};

/// Runs the scenario; writes <out>/drop.h5 (+ .xdmf), <out>/drop.png, <out>/recording/
/// (experiment.toml + drop_<trial>.csv) and the summary JSON.
DropResult run_drop(const CommonOptions& opt);

}  // namespace seedsim::scenario
