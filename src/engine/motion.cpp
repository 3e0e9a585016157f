#include "engine/motion.h"

#include <algorithm>

namespace seedsim {

namespace {
Quat rotation_vector(const Vec3& w, double t) {
  const double angle = w.norm() * t;
  if (angle == 0.0) return Quat::Identity();
  return Quat(Eigen::AngleAxisd(angle, w.normalized()));
}
}  // namespace

Pose Motion::pose_at(const Pose& initial, double t) const {
  Pose p = initial;
  for (const MotionSegment& s : segments) {
    if (t <= s.t_start) break;
    const double tau = std::min(t, s.t_end) - s.t_start;
    const Quat r = rotation_vector(s.angular_velocity, tau);
    // The pivot is where it was at t_start; the object turns about it, then both translate.
    p.position = s.pivot + r * (p.position - s.pivot) + s.velocity * tau;
    p.orientation = (r * p.orientation).normalized();
  }
  return p;
}

const MotionSegment* Motion::active(double t) const {
  for (const MotionSegment& s : segments) {
    if (t >= s.t_start && t < s.t_end) return &s;
  }
  return nullptr;
}

Vec3 Motion::angular_velocity(double t) const {
  const MotionSegment* s = active(t);
  return s ? s->angular_velocity : Vec3::Zero();
}

Vec3 Motion::linear_velocity(double t) const {
  const MotionSegment* s = active(t);
  return s ? s->velocity : Vec3::Zero();
}

Vec3 Motion::point_velocity(const Pose& /*current*/, const Vec3& point, double t) const {
  const MotionSegment* s = active(t);
  if (!s) return Vec3::Zero();
  const Vec3 pivot_now = s->pivot + s->velocity * (t - s->t_start);
  return s->velocity + s->angular_velocity.cross(point - pivot_now);
}

}  // namespace seedsim
