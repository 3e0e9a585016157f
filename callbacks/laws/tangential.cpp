#include "laws/tangential.h"

#include <cmath>

namespace seedsim::law {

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
