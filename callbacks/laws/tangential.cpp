#include "laws/tangential.h"

#include <cmath>

namespace seedsim::law {

Vec3 rotate_onto_plane(const Vec3& spring, const Vec3& normal) {
  const double len = spring.norm();
  if (len == 0.0) return spring;
  Vec3 t = spring - spring.dot(normal) * normal;
  const double tl = t.norm();
  if (tl <= 1e-14 * len) return Vec3::Zero();  // spring along the new normal: nothing tangential
  return t * (len / tl);
}

TangentialResult tangential_step(TangentialSpring form, double k_t, double c_t, double limit,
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

namespace {
Vec3 clipped_constant_torque(double magnitude, const Vec3& omega, double inertia, double dt) {
  const double w = omega.norm();
  if (w == 0.0 || magnitude <= 0.0) return Vec3::Zero();
  double m = magnitude;
  if (inertia > 0.0) m = std::min(m, inertia * w / dt);
  return -m * (omega / w);
}
}  // namespace

RollingResult rolling_constant_torque(double mu_r, double normal_force, const ContactGeometry& g) {
  RollingResult r;
  const double f = std::abs(normal_force) * mu_r;
  r.torque_i = clipped_constant_torque(f * g.arm_i, g.omega_i, g.rolling_inertia_i, g.dt);
  if (!g.j_is_wall) {
    r.torque_j = clipped_constant_torque(f * g.arm_j, g.omega_j, g.rolling_inertia_j, g.dt);
  }
  r.dissipated = -(r.torque_i.dot(g.omega_i) + r.torque_j.dot(g.omega_j)) * g.dt;
  return r;
}

RollingResult rolling_epsd(double mu_r, double eta_r, double k_normal, double normal_force,
                           const ContactGeometry& g, Vec3& spring) {
  RollingResult r;
  const Vec3& n = g.normal;
  const double rr = g.radius_eff;
  const double k_r = 2.25 * k_normal * mu_r * mu_r * rr * rr;
  const Vec3 w_rel = g.omega_i - g.omega_j;
  const Vec3 w_r = w_rel - w_rel.dot(n) * n;
  spring = rotate_onto_plane(spring, n);
  spring -= k_r * w_r * g.dt;
  const double limit = mu_r * rr * std::abs(normal_force);
  const double m_trial = spring.norm();
  Vec3 torque;
  if (m_trial > limit) {
    spring *= m_trial > 0.0 ? limit / m_trial : 0.0;
    if (k_r > 0.0) r.dissipated += limit * (m_trial - limit) / k_r;
    torque = spring;
  } else {
    double inertia = 0.0;  // I_r = (1/I_i + 1/I_j)^-1, a wall or fixed body counts as infinite
    if (g.rolling_inertia_i > 0.0 && g.rolling_inertia_j > 0.0) {
      inertia =
          g.rolling_inertia_i * g.rolling_inertia_j / (g.rolling_inertia_i + g.rolling_inertia_j);
    } else {
      inertia = g.rolling_inertia_i > 0.0 ? g.rolling_inertia_i : g.rolling_inertia_j;
    }
    const Vec3 damping = -eta_r * 2.0 * std::sqrt(inertia * k_r) * w_r;
    torque = spring + damping;
    r.dissipated -= damping.dot(w_r) * g.dt;
  }
  r.stored = k_r > 0.0 ? 0.5 * spring.squaredNorm() / k_r : 0.0;
  r.torque_i = torque;
  r.torque_j = -torque;
  return r;
}

}  // namespace seedsim::law
