#include "slide_case.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "clump_body.h"
#include "common/error.h"

namespace seedsim::slide {

namespace {
constexpr double kDeg = M_PI / 180.0;
constexpr double kSampleInterval = 0.005;  // s, for the figure
}  // namespace

SlideSpec SlideSpec::read(scenario::Config& c) {
  SlideSpec s;
  s.tilt_rate_deg_s = c.positive("slide.tilt_rate_deg_s");
  s.max_tilt_deg = c.number("slide.max_tilt_deg", 0.0, 90.0, true, false);
  s.settle_time_s = c.non_negative("slide.settle_time_s");
  s.drop_gap = 1e-3 * c.non_negative("slide.drop_gap_mm");
  s.onset_speed = 1e-3 * c.positive("slide.onset_speed_mm_s");
  s.onset_distance = 1e-3 * c.positive("slide.onset_distance_mm");
  s.layer = c.choice("slide.layer", {"plane", "bed"}) == "plane" ? Layer::plane : Layer::bed;
  s.bed_keep_depth = 1e-3 * c.positive("slide.bed_keep_depth_mm");
  const std::vector<double> x = c.numbers("slide.spots_x_mm");
  const std::vector<double> y = c.numbers("slide.spots_y_mm");
  const std::vector<double> yaw = c.numbers("slide.spots_yaw_deg");
  if (x.empty() || x.size() != y.size() || x.size() != yaw.size())
    throw InputError(c.where("slide.spots_x_mm"),
                     "slide.spots_x_mm, spots_y_mm and spots_yaw_deg: one value per trial, the "
                     "same number in each (at least one)");
  for (std::size_t i = 0; i < x.size(); ++i) s.spots.push_back({1e-3 * x[i], 1e-3 * y[i], yaw[i]});
  return s;
}

SlideRun::SlideRun(World& w, const shapes::Clump& seed, const scenario::SeedSoilParams& p,
                   const SlideSpec& spec, const scenario::Bed* bed)
    : spec_(spec) {
  const scenario::TypeIds t = p.add_to(w);
  if (spec.layer == Layer::bed && bed == nullptr)
    throw std::invalid_argument("slide: the bed layer needs a prepared bed");
  surface_z_ = spec.layer == Layer::bed ? bed->surface_z : 0.0;
  // The tray turns about the y axis through the middle of the layer's surface: +x goes down,
  // so the down-slope direction in the tray's frame is omega_hat x z = +x.
  tray0_.position = Vec3(0, 0, surface_z_);
  const double end = spec.end_time() + 1.0;
  motion_.segments.push_back(
      {spec.settle_time_s, end, Vec3::Zero(), Vec3(0, spec.tilt_rate(), 0), tray0_.position});
  downslope_local_ = Vec3::UnitY().cross(Vec3::UnitZ());

  // Sphere tops of the layer (for placing the seeds without overlap).
  std::vector<std::pair<Vec3, double>> layer_spheres;
  if (spec.layer == Layer::plane) {
    WallDef tray = make_plane("tray", t.soil, tray0_.position, Vec3::UnitZ());
    tray.motion = motion_;
    w.add_wall(tray);
  } else {
    for (const scenario::BedParticle& q : bed->particles) {
      if (q.position.z() < surface_z_ - spec.bed_keep_depth) continue;
      const shapes::Clump& c = bed->clumps[static_cast<std::size_t>(q.shape)];
      BodyDef b = scenario::clump_body(c, t.soil, q.position, q.orientation);
      b.motion = BodyMotion::prescribed;
      b.prescribed = motion_;
      w.add_body(b);
      ++layer_particles_;
      for (const shapes::ClumpSphere& s : c.spheres)
        layer_spheres.emplace_back(q.position + q.orientation * s.center, s.radius);
    }
  }

  const Quat flat = scenario::flat_side_down(seed);
  for (const Spot& spot : spec.spots) {
    const Quat q = Quat(Eigen::AngleAxisd(spot.yaw_deg * kDeg, Vec3::UnitZ())) * flat;
    // Height of the centre at which no seed sphere overlaps the layer.
    double z = surface_z_ - scenario::lowest_offset(seed, q);
    for (const shapes::ClumpSphere& s : seed.spheres) {
      const Vec3 off = q * s.center;
      const Eigen::Vector2d at(spot.x + off.x(), spot.y + off.y());
      for (const auto& [c, r] : layer_spheres) {
        const double reach = r + s.radius, d2 = (c.head<2>() - at).squaredNorm();
        if (d2 < reach * reach) z = std::max(z, c.z() + std::sqrt(reach * reach - d2) - off.z());
      }
    }
    TrialResult tr;
    tr.spot = spot;
    tr.body =
        w.add_body(scenario::clump_body(seed, t.seed, Vec3(spot.x, spot.y, z + spec.drop_gap), q));
    trials_.push_back(tr);
  }
}

double SlideRun::tilt_deg(double t) const {
  return std::max(0.0, t - spec_.settle_time_s) * spec_.tilt_rate_deg_s;
}

bool SlideRun::observe(const World& w) {
  const double t = w.time();
  if (t < spec_.settle_time_s) return true;
  const Pose tp = tray_pose(t);
  const Eigen::Matrix3d rt = tp.orientation.conjugate().toRotationMatrix();
  bool waiting = false;
  for (TrialResult& tr : trials_) {
    if (tr.slipped) continue;
    const Vec3 x = w.position(tr.body);
    const Vec3 local = rt * (x - tp.position);
    if (!tr.started) {
      tr.started = true;
      tr.local0 = local;
      tr.next_sample = t;
    }
    const double s = (local - tr.local0).dot(downslope_local_);
    const Vec3 v_rel = w.velocity(tr.body) - motion_.point_velocity(tp, x, t);
    const double u = (rt * v_rel).dot(downslope_local_);
    if (u > spec_.onset_speed) {
      if (std::isnan(tr.run_start)) tr.run_start = t;
    } else {
      tr.run_start = std::numeric_limits<double>::quiet_NaN();
    }
    if (t >= tr.next_sample) {
      tr.tilt_deg.push_back(tilt_deg(t));
      tr.travel_mm.push_back(1e3 * s);
      tr.next_sample += kSampleInterval;
    }
    if (!std::isnan(tr.run_start) && s >= spec_.onset_distance) {
      tr.slipped = true;
      tr.onset_time_s = tr.run_start - spec_.settle_time_s;
      tr.slip_angle_deg = tilt_deg(tr.run_start);
      tr.tilt_deg.push_back(tilt_deg(t));
      tr.travel_mm.push_back(1e3 * s);
      continue;
    }
    waiting = true;
  }
  return waiting && tilt_deg(t) < spec_.max_tilt_deg;
}

std::string SlideRun::save_state() const {
  std::ostringstream o;
  o.precision(17);
  o << trials_.size() << "\n";
  for (const TrialResult& t : trials_) {
    o << t.slipped << ' ' << t.slip_angle_deg << ' ' << t.onset_time_s << ' ' << t.started << ' '
      << t.local0.x() << ' ' << t.local0.y() << ' ' << t.local0.z() << ' ' << t.run_start << ' '
      << t.next_sample << ' ' << t.tilt_deg.size();
    for (std::size_t k = 0; k < t.tilt_deg.size(); ++k)
      o << ' ' << t.tilt_deg[k] << ' ' << t.travel_mm[k];
    o << "\n";
  }
  return o.str();
}

void SlideRun::load_state(const std::string& text) {
  std::istringstream in(text);
  // NaN is written as "nan", which operator>> does not read: parse every number by strtod.
  auto num = [&in]() {
    std::string w;
    if (!(in >> w)) throw std::invalid_argument("slide state: truncated");
    return std::strtod(w.c_str(), nullptr);
  };
  const auto n = static_cast<std::size_t>(num());
  if (n != trials_.size()) throw std::invalid_argument("slide state: another number of trials");
  for (TrialResult& t : trials_) {
    t.slipped = num() != 0;
    t.slip_angle_deg = num();
    t.onset_time_s = num();
    t.started = num() != 0;
    t.local0.x() = num();
    t.local0.y() = num();
    t.local0.z() = num();
    t.run_start = num();
    t.next_sample = num();
    const auto m = static_cast<std::size_t>(num());
    t.tilt_deg.resize(m);
    t.travel_mm.resize(m);
    for (std::size_t k = 0; k < m; ++k) {
      t.tilt_deg[k] = num();
      t.travel_mm[k] = num();
    }
  }
}

std::pair<double, double> slip_statistics(const std::vector<TrialResult>& trials) {
  std::vector<double> a;
  for (const TrialResult& t : trials)
    if (t.slipped) a.push_back(t.slip_angle_deg);
  if (a.empty()) return {std::numeric_limits<double>::quiet_NaN(), 0.0};
  double m = 0;
  for (double v : a) m += v;
  m /= static_cast<double>(a.size());
  double ss = 0;
  for (double v : a) ss += (v - m) * (v - m);
  return {m, a.size() > 1 ? std::sqrt(ss / static_cast<double>(a.size() - 1)) : 0.0};
}

}  // namespace seedsim::slide
