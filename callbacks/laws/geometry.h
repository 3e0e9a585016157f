#pragma once
// The one immutable record of a contact's geometry and kinematics for one step. The Bullet glue
// fills it; every law family reads it; nothing in a law knows about Bullet.
#include <Eigen/Core>

namespace seedsim::law {

using Vec3 = Eigen::Vector3d;

struct ContactGeometry {
  double overlap = 0.0;  ///< delta > 0 in contact (unit: m)
  Vec3 normal{0, 0, 1};  ///< unit normal from body i towards body j (or into the wall)
  /// Velocity of body i's material point at the contact relative to body j's, v_i - v_j
  /// including rotation (unit: m/s). Its normal part v.n > 0 means approaching.
  Vec3 velocity{0, 0, 0};
  Vec3 omega_i{0, 0, 0};    ///< angular velocity of body i (unit: rad/s)
  Vec3 omega_j{0, 0, 0};    ///< angular velocity of body j, zero for a static wall (rad/s)
  double arm_i = 0.0;       ///< distance contact point to body i's centre of mass (unit: m)
  double arm_j = 0.0;       ///< same for body j; 0 for a wall (unit: m)
  double radius_eff = 0.0;  ///< R* (unit: m)
  double mass_eff = 0.0;    ///< m* (unit: kg)
  /// Inertia about the contact point of each body, I + m r^2, for the rolling models' damping
  /// and their no-reversal clip (unit: kg m^2); 0 means infinite (a wall or a fixed body).
  double rolling_inertia_i = 0.0;
  double rolling_inertia_j = 0.0;
  bool j_is_wall = false;  ///< body j is a wall or a body of infinite mass
  double dt = 0.0;         ///< time step (unit: s)
};

}  // namespace seedsim::law
