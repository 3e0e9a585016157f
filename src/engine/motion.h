#pragma once
// Prescribed motion of walls and kinematic bodies: piecewise-constant linear and angular
// velocity, the rotation taken about a pivot that moves with the linear velocity. This covers
// the cylinder lift (translation), the tilting tray (rotation about a hinge) and the probe of
// the texture analyser (down, then up). Poses are evaluated in closed form from the initial
// pose at any time, so a resumed run reproduces them exactly.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

namespace seedsim {

using Vec3 = Eigen::Vector3d;
using Quat = Eigen::Quaterniond;

struct Pose {
  Vec3 position{0, 0, 0};
  Quat orientation = Quat::Identity();
  Vec3 apply(const Vec3& local) const { return position + orientation * local; }
};

struct MotionSegment {
  double t_start = 0.0;            ///< (unit: s)
  double t_end = 0.0;              ///< (unit: s)
  Vec3 velocity{0, 0, 0};          ///< of the pivot (unit: m/s)
  Vec3 angular_velocity{0, 0, 0};  ///< about the pivot (unit: rad/s)
  Vec3 pivot{0, 0, 0};             ///< world position of the pivot at t_start (unit: m)
};

class Motion {
 public:
  std::vector<MotionSegment> segments;  ///< in time order, not overlapping

  bool empty() const { return segments.empty(); }
  /// Pose at time t of an object whose pose at t = 0 is `initial`.
  Pose pose_at(const Pose& initial, double t) const;
  /// Velocity of the material point at world position `point` at time t (unit: m/s).
  Vec3 point_velocity(const Pose& current, const Vec3& point, double t) const;
  Vec3 angular_velocity(double t) const;
  Vec3 linear_velocity(double t) const;  ///< of the current pivot

 private:
  const MotionSegment* active(double t) const;
};

}  // namespace seedsim
