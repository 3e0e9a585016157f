#pragma once
// Inclined slide (paper section 2.3): seeds rest flat side down on a soil layer, the layer
// tilts at a constant rate about a horizontal axis, and the tilt at which each seed starts to
// slide is its slip angle.
//
// The tilting layer is either
//   plane: a flat wall of the soil's material (the "flat soil layer" of the analytic check:
//          a flat-resting seed must slip at atan(mu_s) without adhesion), or
//   bed:   the top of a prepared soil bed (scenario::prepare_bed), its particles glued to the
//          tray: BodyMotion::prescribed with the tray's rotation, so the seed meets a rough,
//          packed soil surface that tilts as one body, as moist soil in the paper's tray does.
// The tray rotates; gravity stays fixed (WorldConfig::gravity is fixed at construction).
//
// Onset of sustained sliding (the definition the summary's slip_angle_deg uses; also in
// scenarios/README.md): let s(t) be the seed's centre-of-mass displacement relative to the
// tray, in the tray's frame, along the down-slope direction, from where it was when the tilt
// began, and u(t) its down-slope velocity relative to the tray material under it. The seed
// slides once s >= onset_distance while u has stayed above onset_speed without interruption
// since a time t_on; the slip angle is the tilt at t_on, rate * (t_on - t_tilt). A jerk that
// stops (u falling below onset_speed) resets t_on, so stick-slip events do not count until one
// of them carries the seed onset_distance.
#include <limits>
#include <string>
#include <vector>

#include "bed.h"
#include "config.h"
#include "engine/world.h"
#include "params.h"
#include "shapes/clump.h"

namespace seedsim::slide {

enum class Layer { plane, bed };

/// Where one trial's seed rests: a spot on the layer and its heading.
struct Spot {
  double x = 0.0, y = 0.0;  ///< (unit: m)
  double yaw_deg = 0.0;     ///< long axis from the down-slope direction (unit: deg)
};

struct SlideSpec {
  double tilt_rate_deg_s = 10.0;  ///< (unit: deg/s), the paper's rate
  double max_tilt_deg = 60.0;     ///< a seed still at rest here has no slip angle (unit: deg)
  double settle_time_s = 0.3;     ///< seeds come to rest before the tilt starts (unit: s)
  double drop_gap = 5e-5;         ///< seed's lowest point above the layer at start (unit: m)
  double onset_speed = 5e-5;      ///< u threshold of the onset definition (unit: m/s)
  double onset_distance = 1e-3;   ///< s threshold of the onset definition (unit: m)
  Layer layer = Layer::plane;
  double bed_keep_depth = 3e-3;  ///< bed layer: particles with centres this far under the
                                 ///< surface or less are kept (unit: m)
  std::vector<Spot> spots;
  /// Reads slide.{tilt_rate_deg_s, max_tilt_deg, settle_time_s, drop_gap_mm, onset_speed_mm_s,
  /// onset_distance_mm, layer, bed_keep_depth_mm, spots_x_mm, spots_y_mm, spots_yaw_deg}.
  static SlideSpec read(scenario::Config& c);
  double tilt_rate() const { return tilt_rate_deg_s * M_PI / 180.0; }  ///< (unit: rad/s)
  double end_time() const { return settle_time_s + max_tilt_deg / tilt_rate_deg_s; }
};

struct TrialResult {
  Spot spot;
  int body = -1;
  bool slipped = false;
  double slip_angle_deg = std::numeric_limits<double>::quiet_NaN();
  double onset_time_s = std::numeric_limits<double>::quiet_NaN();  ///< since the tilt began
  std::vector<double> tilt_deg, travel_mm;  ///< s(t) against the tilt, every 5 ms
  // state of the onset detector
  bool started = false;
  Vec3 local0{0, 0, 0};
  double run_start = std::numeric_limits<double>::quiet_NaN();
  double next_sample = 0.0;
};

/// Builds the slide in `w` (types, layer, seeds) and watches the seeds after every step.
class SlideRun {
 public:
  /// `p` already under the contact choice; `bed` is needed for Layer::bed only.
  SlideRun(World& w, const shapes::Clump& seed, const scenario::SeedSoilParams& p,
           const SlideSpec& spec, const scenario::Bed* bed);
  /// Call after every step; false once every seed has slipped or the tilt passed max_tilt_deg.
  bool observe(const World& w);
  const std::vector<TrialResult>& trials() const { return trials_; }
  double tilt_deg(double t) const;
  /// The detectors' state and the sampled curves, for a checkpoint (text, full precision).
  std::string save_state() const;
  /// Restores save_state()'s text; throws std::invalid_argument for another set of trials.
  void load_state(const std::string& text);
  double surface_z() const { return surface_z_; }
  std::size_t layer_particles() const { return layer_particles_; }

 private:
  Pose tray_pose(double t) const { return motion_.pose_at(tray0_, t); }
  SlideSpec spec_;
  Motion motion_;
  Pose tray0_;
  Vec3 downslope_local_{1, 0, 0};
  double surface_z_ = 0.0;
  std::size_t layer_particles_ = 0;
  std::vector<TrialResult> trials_;
};

/// Mean and sample standard deviation of the slipped trials' angles (NaN when none).
std::pair<double, double> slip_statistics(const std::vector<TrialResult>& trials);

}  // namespace seedsim::slide
