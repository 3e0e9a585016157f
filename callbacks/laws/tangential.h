#pragma once
// Tangential spring with a Coulomb limit and viscous damping (EDEM Hertz-Mindlin; Thakur et al.
// 2014 eq. 9-13 for EEPA), the two rolling-resistance models of EDEM, and the relative-omega
// constant directional torque of LIGGGHTS.
#include <algorithm>
#include <cmath>

#include "laws/geometry.h"
#include "laws/parameters.h"

namespace seedsim::law {

/// Rotate a spring vector onto the tangent plane of `normal`, keeping its length (a rigid
/// rotation of the contact frame must not change the stored force).
inline Vec3 rotate_onto_plane(const Vec3& spring, const Vec3& normal) {
  const double len = spring.norm();
  if (len == 0.0) return spring;
  Vec3 t = spring - spring.dot(normal) * normal;
  const double tl = t.norm();
  if (tl <= 1e-14 * len) return Vec3::Zero();  // spring along the new normal: nothing tangential
  return t * (len / tl);
}

struct TangentialResult {
  Vec3 force{0, 0, 0};  ///< on body i (unit: N)
  bool sliding = false;
  double stored = 0.0;              ///< spring energy |F_s|^2 / (2 k_t) (unit: J)
  double dissipated_sliding = 0.0;  ///< limit * slip length this step (unit: J)
  double dissipated_damping = 0.0;  ///< -F_d . v_t dt (unit: J)
};

/// One step of the tangential spring. `spring` is the history slot: a displacement (m) in the
/// total form, a force (N) in the incremental form. k_t in N/m, c_t in N s/m, limit in N.
/// While sliding no tangential damping acts (the force sits on the Coulomb limit); otherwise
/// spring plus damping is clipped to the limit. After a slip only the elastic part is kept.
inline TangentialResult tangential_step(TangentialSpring form, double k_t, double c_t, double limit,
                                        const ContactGeometry& g, Vec3& spring) {
  TangentialResult r;
  const Vec3& n = g.normal;
  const Vec3 v_t = g.velocity - g.velocity.dot(n) * n;
  const Vec3 ds = v_t * g.dt;
  spring = rotate_onto_plane(spring, n);
  Vec3 f_spring;
  if (form == TangentialSpring::total_displacement) {
    spring += ds;
    f_spring = -k_t * spring;
  } else {
    spring -= k_t * ds;
    f_spring = spring;
  }
  const double f_trial = f_spring.norm();
  if (f_trial > limit) {
    // Coulomb slip: keep the elastic part on the limit, dissipate limit * slip length.
    r.sliding = true;
    const double scale = f_trial > 0.0 ? limit / f_trial : 0.0;
    f_spring *= scale;
    if (k_t > 0.0) r.dissipated_sliding = limit * (f_trial - limit) / k_t;
    if (form == TangentialSpring::total_displacement) {
      spring = k_t > 0.0 ? Vec3(-f_spring / k_t) : Vec3::Zero();
    } else {
      spring = f_spring;
    }
    r.force = f_spring;
  } else {
    const Vec3 f_damp = -c_t * v_t;
    Vec3 f = f_spring + f_damp;
    const double fl = f.norm();
    if (fl > limit && fl > 0.0) f *= limit / fl;
    r.force = f;
    r.dissipated_damping = -(f - f_spring).dot(v_t) * g.dt;
  }
  r.stored = k_t > 0.0 ? 0.5 * f_spring.squaredNorm() / k_t : 0.0;
  return r;
}

namespace detail {
inline Vec3 clipped_constant_torque(double magnitude, const Vec3& omega, double inertia,
                                    double dt) {
  const double w = omega.norm();
  if (w == 0.0 || magnitude <= 0.0) return Vec3::Zero();
  double m = magnitude;
  if (inertia > 0.0) m = std::min(m, inertia * w / dt);
  return -m * (omega / w);
}
}  // namespace detail

struct RollingResult {
  Vec3 torque_i{0, 0, 0};   ///< on body i (unit: N m)
  Vec3 torque_j{0, 0, 0};   ///< on body j (unit: N m)
  double stored = 0.0;      ///< Type C spring energy (unit: J)
  double dissipated = 0.0;  ///< this step (unit: J)
};

/// EDEM "standard" rolling friction, constant directional torque (Sakaguchi 1993; the paper's
/// eq. 11): tau_i = -mu_r F_n R_i omega_i/|omega_i| with each body's own angular velocity and
/// arm. The torque is clipped so it cannot reverse omega_i within one step on its own
/// (|tau_i| <= I_i |omega_i| / dt with I_i the body's inertia about the contact point): without
/// the clip a body at rest chatters about omega = 0 (eepa.md 6.1, 9.12).
inline RollingResult rolling_constant_torque(double mu_r, double normal_force,
                                             const ContactGeometry& g) {
  RollingResult r;
  const double f = std::abs(normal_force) * mu_r;
  r.torque_i = detail::clipped_constant_torque(f * g.arm_i, g.omega_i, g.rolling_inertia_i, g.dt);
  if (!g.j_is_wall) {
    r.torque_j = detail::clipped_constant_torque(f * g.arm_j, g.omega_j, g.rolling_inertia_j, g.dt);
  }
  r.dissipated = -(r.torque_i.dot(g.omega_i) + r.torque_j.dot(g.omega_j)) * g.dt;
  return r;
}

/// Constant directional torque on the relative rotation (Ai et al. 2011 model A, in the form
/// LIGGGHTS documents for `rolling_friction cdt`): one torque of size mu_r F_n R* against the
/// rolling part of the relative angular velocity, w_r = (omega_i - omega_j) with its component
/// along the normal (torsion) removed; -M w_r/|w_r| on i and +M w_r/|w_r| on j, so the pair
/// gets no net torque from it. omega_j is zero for a static wall, which takes no torque. No
/// clip: it vanishes at w_r = 0 only, so a pair rolling together at the same rate (a column of
/// spheres leaning over as one) feels none, unlike constant_torque, which resists each body's
/// own rotation. Dissipates M |w_r| dt >= 0 per step.
inline RollingResult rolling_relative_cdt(double mu_r, double normal_force,
                                          const ContactGeometry& g) {
  RollingResult r;
  const Vec3& n = g.normal;
  Vec3 w_r = g.omega_i - g.omega_j;
  w_r -= w_r.dot(n) * n;
  const double w = w_r.norm();
  const double m = mu_r * std::abs(normal_force) * g.radius_eff;
  if (w == 0.0 || !(m > 0.0)) return r;
  r.torque_i = -m * (w_r / w);
  if (!g.j_is_wall) r.torque_j = -r.torque_i;
  r.dissipated = -(r.torque_i.dot(g.omega_i) + r.torque_j.dot(g.omega_j)) * g.dt;
  return r;
}

/// EDEM "Type C" elastic-plastic spring-dashpot (Ai et al. 2011 model C): k_r = 2.25 k_n mu_r^2
/// R*^2 with k_n the tangent normal stiffness of the active branch, limit mu_r R* F_n, damping
/// eta_r 2 sqrt(I_r k_r) switched off while the spring sits on its limit (Ai's f = 0).
RollingResult rolling_epsd(double mu_r, double eta_r, double k_normal, double normal_force,
                           const ContactGeometry& g, Vec3& spring);

}  // namespace seedsim::law
