#include "diagnosis/reduced_model.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "laws/contact_law.h"
#include "laws/normal.h"

namespace seedsim::diag {

namespace {

constexpr double kPoisson = 0.3;  // seed; the soil half-space is folded into E*

law::Interaction interaction(const ModelParams& p) {
  law::Interaction i;
  i.normal = law::NormalModel::eepa;  // n = chi = 3/2, lambda_p = 0, no adhesion: Hertz-Mindlin
  i.restitution = p.restitution;
  i.static_friction = p.static_friction;
  i.rolling_friction = p.rolling_friction;
  i.rolling = law::RollingModel::constant_torque;
  i.plasticity_ratio = p.plasticity_ratio;
  i.surface_energy = p.surface_energy;
  i.tangential_multiplier = p.tangential_multiplier;
  return i;
}

law::PairLaw pair_law(const ModelParams& p) {
  // Through the laws' own constructor (a seed against a rigid half-space), so whatever a
  // PairLaw caches for its pair is filled; then E* and G* as the reduced model defines them.
  // Mindlin for a sphere on a half-space folded into E*: G* = G/(2 - nu), E = E*(1 - nu^2).
  const double e = p.effective_modulus * (1.0 - kPoisson * kPoisson);
  law::Material seed, ground;
  seed.shear_modulus = e / (2.0 * (1.0 + kPoisson));
  seed.poisson_ratio = kPoisson;
  ground.rigid = true;
  law::PairLaw law = law::make_pair_law(interaction(p), seed, ground);
  law.e_star = p.effective_modulus;
  law.g_star = e / (2.0 * (1.0 + kPoisson)) / (2.0 - kPoisson);
  law.beta = law::damping_beta(p.restitution);
  return law;
}

}  // namespace

SeedSpec seed_from_mass(double mass_kg) {
  SeedSpec s;
  s.mass = mass_kg;
  s.radius = std::cbrt(3.0 * mass_kg / (4.0 * std::numbers::pi * 1250.0));
  return s;
}

std::vector<double> simulate_compression(const ModelParams& p, const SeedSpec& s,
                                         const std::vector<double>& time,
                                         const std::vector<double>& displacement) {
  const law::PairLaw law = pair_law(p);
  std::vector<double> force(displacement.size(), 0.0);
  law::ContactHistory h;
  double d_prev = 0.0, t_prev = time.empty() ? 0.0 : time[0];
  constexpr double kMaxStep = 1e-6;  // m: the EEPA history needs a continuous overlap path
  for (std::size_t k = 0; k < displacement.size(); ++k) {
    const double d = displacement[k];
    const double span = d - d_prev;
    const double dt_total = std::max(time[k] - t_prev, 1e-9);
    const int sub = std::max(1, static_cast<int>(std::ceil(std::abs(span) / kMaxStep)));
    double f = 0.0;
    for (int i = 1; i <= sub; ++i) {
      const double delta = d_prev + span * i / sub;
      if (!(delta > 0.0)) {
        h = law::ContactHistory{};
        f = 0.0;
        continue;
      }
      law::ContactGeometry g;
      g.overlap = delta;
      g.normal = law::Vec3(0, 0, -1);
      const double v = span / dt_total;  // + into the soil
      g.velocity = law::Vec3(0, 0, -v);
      g.radius_eff = s.radius;
      g.mass_eff = s.mass;
      g.arm_i = s.radius - delta;
      g.j_is_wall = true;
      g.dt = dt_total / sub;
      const law::ContactResult r = law::evaluate_contact(law, g, h);
      f = r.normal_force + p.viscous_time * r.k_tangent * v;
    }
    force[k] = f;
    d_prev = d;
    t_prev = time[k];
  }
  return force;
}

DropTrajectory simulate_drop(const ModelParams& p, const SeedSpec& s, double height, double vx0,
                             const std::vector<double>& times) {
  const law::PairLaw law = pair_law(p);
  DropTrajectory out;
  out.x.assign(times.size(), 0.0);
  out.z.assign(times.size(), 0.0);
  const double m = s.mass, R = s.radius, g0 = s.gravity;
  const double inertia = s.inertia_factor * m * R * R;
  const double drag_k = 0.5 * s.air_density * p.drag_area;  // F = drag_k |v| v
  double t = 0.0, x = 0.0, z = height + R, vx = vx0, vz = 0.0, w = 0.0;
  const double t_end = times.empty() ? 0.0 : times.back();
  law::ContactHistory h;
  bool in_contact = false;
  bool bounced = false;
  double z_max = z;
  double dt_contact = 1e-5;
  int rest_steps = 0;
  std::size_t next = 0;
  auto emit = [&](double t0, double x0, double z0, double t1) {
    while (next < times.size() && times[next] <= t1) {
      const double a = t1 > t0 ? (times[next] - t0) / (t1 - t0) : 1.0;
      out.x[next] = x0 + a * (x - x0);
      out.z[next] = z0 + a * (z - z0);
      ++next;
    }
  };
  emit(0.0, x, z, 0.0);
  while (next < times.size()) {
    const double t0 = t, x0 = x, z0 = z;
    const double gap = z - R;
    if (gap > 0.0) {
      if (in_contact) {
        in_contact = false;
        h = law::ContactHistory{};
        z_max = z;
      }
      double dt = 2e-4;
      if (vz < 0.0) dt = std::min(dt, std::max(2e-6, 0.5 * gap / -vz));
      // velocity Verlet with the drag evaluated at the half-step velocity
      auto acc = [&](double ux, double uz, double& ax, double& az) {
        const double sp = std::hypot(ux, uz);
        ax = -drag_k * sp * ux / m;
        az = -g0 - drag_k * sp * uz / m;
      };
      double ax, az;
      acc(vx, vz, ax, az);
      const double hx = vx + 0.5 * dt * ax, hz = vz + 0.5 * dt * az;
      x += hx * dt;
      z += hz * dt;
      acc(hx, hz, ax, az);
      vx = hx + 0.5 * dt * ax;
      vz = hz + 0.5 * dt * az;
      t += dt;
      z_max = std::max(z_max, z);
      emit(t0, x0, z0, t);
      continue;
    }
    if (!in_contact) {
      in_contact = true;
      out.impact_time.push_back(t);
      out.impact_speed.push_back(-vz);
      if (bounced) out.apex.push_back(z_max - R);
      bounced = true;
      // Hertz contact duration at this impact speed, 2.87 (m*^2 / (R* E*^2 v))^(1/5): about 150
      // steps per impact; a slow (resting) contact steps at most 0.1 ms, ~40 per period
      const double v_imp = std::max(-vz, 1e-4);
      const double t_c =
          2.87 * std::pow(m * m / (R * p.effective_modulus * p.effective_modulus * v_imp), 0.2);
      dt_contact = std::clamp(t_c / 150.0, 1e-7, 1e-4);
    }
    const double delta = R - z;
    law::ContactGeometry geo;
    geo.overlap = delta;
    geo.normal = law::Vec3(0, 0, -1);
    const law::Vec3 arm(0, 0, -(R - delta));
    const law::Vec3 omega(0, w, 0);
    geo.velocity = law::Vec3(vx, 0, vz) + omega.cross(arm);
    geo.omega_i = omega;
    geo.arm_i = R - delta;
    geo.radius_eff = R;
    geo.mass_eff = m;
    geo.rolling_inertia_i = inertia + m * geo.arm_i * geo.arm_i;
    geo.j_is_wall = true;
    const double dt = dt_contact;
    geo.dt = dt;
    const law::ContactResult r = law::evaluate_contact(law, geo, h);
    law::Vec3 f = r.force;
    const double v_n = geo.velocity.dot(geo.normal);
    f += -(p.viscous_time * r.k_tangent * v_n) * geo.normal;  // rate-dependent damping
    const law::Vec3 torque = arm.cross(f) + r.torque_i;
    const double sp = std::hypot(vx, vz);
    vx += dt * (f.x() - drag_k * sp * vx) / m;
    vz += dt * (f.z() - drag_k * sp * vz - m * g0) / m;
    w += dt * torque.y() / inertia;
    x += vx * dt;
    z += vz * dt;
    t += dt;
    emit(t0, x0, z0, t);
    const bool still = std::abs(vz) < 2e-4 && std::abs(vx) < 2e-5 && std::abs(w * R) < 2e-5;
    rest_steps = still ? rest_steps + 1 : 0;
    if (rest_steps > 400) {
      out.rest_time = t;
      while (next < times.size()) {
        out.x[next] = x;
        out.z[next] = z;
        ++next;
      }
      break;
    }
    if (t > t_end + 1.0) break;  // guard
  }
  if (!in_contact && bounced && vz < 0.0) out.apex.push_back(z_max - R);
  return out;
}

double simulate_slide(const ModelParams& p, const SeedSpec& s) {
  const law::PairLaw law = pair_law(p);
  const law::EepaConstants c = law::eepa_constants(law.p, law.e_star, s.radius);
  const double weight = s.mass * s.gravity;
  // set the seed down: virgin loading to its weight (f0 = 0 in this model)
  const double delta0 = std::pow(weight / c.k1, 1.0 / c.n);
  law::ContactHistory h;
  for (int i = 1; i <= 40; ++i) law::eepa_normal(c, delta0 * i / 40.0, h);
  auto excess = [&](double theta) {
    const double n_load = weight * std::cos(theta);
    // the unloading (k2) line through the plastic overlap: k2 (d^n - dp^n) = N
    const double d = std::pow(n_load / c.k2 + std::pow(h.delta_p, c.n), 1.0 / c.n);
    law::ContactHistory hc = h;
    const law::NormalResult r = law::eepa_normal(c, std::min(d, delta0), hc);
    return weight * std::sin(theta) - p.static_friction * r.limit_force;
  };
  double lo = 0.0, hi = 89.9 * std::numbers::pi / 180.0;
  if (excess(hi) < 0.0) return 89.9;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    (excess(mid) < 0.0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi) * 180.0 / std::numbers::pi;
}

}  // namespace seedsim::diag
