#include "laws/contact_law.h"

#include <cmath>

namespace seedsim::law {

PairLaw make_pair_law(const Interaction& p, const Material& a, const Material& b) {
  PairLaw law;
  law.p = p;
  law.e_star = effective_youngs_modulus(a, b);
  law.g_star = effective_shear_modulus(a, b);
  law.beta = damping_beta(p.restitution);
  law.eepa = eepa_constants(p, law.e_star, 1.0);
  return law;
}

ContactResult evaluate_contact(const PairLaw& law, const ContactGeometry& g, ContactHistory& h) {
  ContactResult r;
  const Interaction& p = law.p;
  const double delta = g.overlap;
  const bool first_step = h.steps == 0;
  const double d_prev = h.delta_prev;  // 0 for a new contact

  // 1. normal spring
  NormalResult nr;
  double slope_exponent = 1.5;
  double virgin_work = 0.0;  // integral of the virgin branch from 0 to delta (first step only)
  EepaConstants c;
  if (p.normal == NormalModel::eepa) {
    c = eepa_constants_at(law.eepa, p, law.e_star, g.radius_eff);
    nr = eepa_normal(c, delta, h);
    slope_exponent = c.n;
    if (first_step) virgin_work = c.f0 * delta + c.k1 * power(delta, c.n + 1.0) / (c.n + 1.0);
  } else {
    nr = hertz_normal(law.e_star, g.radius_eff, delta);
    h.delta_prev = delta;
    h.delta_max = std::max(h.delta_max, delta);
    virgin_work = nr.stored;
  }
  // Work on the spring: by the trapezoid rule over this step's overlap change, except in the
  // step a contact is born, where the overlap grew from 0 on the virgin branch within the step
  // and the exact integral is known (a trapezoid from zero force would book 0.1 k delta^2.5 of
  // phantom Hertz hysteresis per new contact).
  const double v_n = g.velocity.dot(g.normal);
  if (first_step) {
    // The contact is born within this step: the exact work along the virgin branch splits into
    // stored energy and (EEPA) plastic loss; what the Verlet step really did, half the new
    // force times this step's approach, differs from it by an O(dt) integration residual.
    r.energy.hysteresis = virgin_work - nr.stored;
  } else {
    const double work = 0.5 * (h.f_hys_prev + nr.f_spring) * (delta - d_prev);
    r.energy.hysteresis = work - (nr.stored - h.normal_stored_prev);
  }

  // 2. normal damping
  const Vec3& n = g.normal;
  const double c_n = damping_coefficient(law.beta, g.mass_eff, nr.k_tangent, slope_exponent);
  const double f_damp = c_n * v_n;
  // Dissipated by the trapezoid rule over the overlap change, like the spring work above, so
  // that the tallies match what the Verlet kicks take from the kinetic energy (a one-sided
  // f_d v_n dt misses ~1 % of it in a settling packing). A new contact starts from zero.
  r.energy.normal_damping =
      first_step ? 0.5 * f_damp * v_n * g.dt : 0.5 * (h.f_damp_prev + f_damp) * (delta - d_prev);
  h.f_damp_prev = f_damp;
  r.f_spring = nr.f_spring;
  r.normal_force = nr.f_spring + f_damp;
  r.k_tangent = nr.k_tangent;
  r.branch = nr.branch;
  // Force on i: repulsive pushes i away from j, i.e. along -n. Tensile (negative) forces from
  // damping or adhesion are kept: clipping them raises e_out above e_in (validation.md 2.3).
  r.normal_force_vec = -r.normal_force * n;

  // 3.-4. tangential
  double k_t;
  if (p.normal == NormalModel::eepa && slope_exponent == 1.0) {
    k_t = p.tangential_multiplier * c.k1;
  } else {
    const double mult = p.normal == NormalModel::eepa ? p.tangential_multiplier : 1.0;
    k_t = mult * 8.0 * law.g_star * std::sqrt(g.radius_eff * delta);  // S_t, eepa.md 3 and 5
  }
  const double c_t = damping_coefficient(law.beta, g.mass_eff, k_t, slope_exponent);
  const double limit = p.static_friction * nr.limit_force;
  const TangentialResult tr =
      tangential_step(p.tangential_spring, k_t, c_t, limit, g, h.tangential_spring);
  r.sliding = tr.sliding;
  r.energy.sliding = tr.dissipated_sliding;
  r.energy.tangential_damping = tr.dissipated_damping;
  r.force = r.normal_force_vec + tr.force;

  // 5. rolling: the paper's eq. 11 uses |f_hys|, the spring force.
  if (p.rolling_friction > 0.0) {
    RollingResult rr;
    if (p.rolling == RollingModel::constant_torque) {
      rr = rolling_constant_torque(p.rolling_friction, nr.f_spring, g);
    } else if (p.rolling == RollingModel::relative_cdt) {
      rr = rolling_relative_cdt(p.rolling_friction, nr.f_spring, g);
    } else if (p.rolling == RollingModel::epsd) {
      rr = rolling_epsd(p.rolling_friction, p.rolling_damping_ratio, nr.k_tangent, nr.f_spring, g,
                        h.rolling_spring);
    }
    r.torque_i = rr.torque_i;
    r.torque_j = rr.torque_j;
    r.energy.rolling = rr.dissipated;
    r.stored_rolling = rr.stored;
  }

  // 6. The discrete step's own work on the contact: what the velocity Verlet kicks took from
  // the bodies, half the previous plus half the new force and torques times this step's
  // relative motion. What the exact tallies above do not account for (a contact born or ended
  // inside the step, the stiffness of the tangential spring changing under a stored force) is
  // the integration residual; it closes the energy balance and vanishes as dt -> 0.
  {
    const double work = -0.5 * (h.force_prev + r.force).dot(g.velocity) * g.dt -
                        0.5 * (h.torque_i_prev + r.torque_i).dot(g.omega_i) * g.dt -
                        0.5 * (h.torque_j_prev + r.torque_j).dot(g.omega_j) * g.dt;
    const double stored_prev =
        first_step ? 0.0 : h.normal_stored_prev + h.tangential_stored + h.rolling_stored;
    const double stored_now = nr.stored + tr.stored + r.stored_rolling;
    const EnergyStep& e = r.energy;
    r.energy.numerical =
        work - (stored_now - stored_prev) -
        (e.normal_damping + e.tangential_damping + e.sliding + e.rolling + e.hysteresis);
    h.force_prev = r.force;
    h.torque_i_prev = r.torque_i;
    h.torque_j_prev = r.torque_j;
  }

  // 7. bookkeeping for the next step
  r.stored_normal = nr.stored;
  r.stored_tangential = tr.stored;
  h.f_hys_prev = nr.f_spring;
  h.normal_stored_prev = nr.stored;
  h.tangential_stored = tr.stored;
  h.rolling_stored = r.stored_rolling;
  h.branch = nr.branch;
  ++h.steps;
  return r;
}

EnergyStep finish_contact(const PairLaw& law, const ContactHistory& h,
                          const ContactGeometry* last_step) {
  EnergyStep e;
  if (h.steps == 0) return e;
  const double f_at_zero = law.p.normal == NormalModel::eepa ? law.p.pull_off_force : 0.0;
  const double work = 0.5 * (h.f_hys_prev + f_at_zero) * (0.0 - h.delta_prev);
  e.hysteresis = work + h.normal_stored_prev;
  e.sliding = h.tangential_stored;
  e.rolling = h.rolling_stored;
  if (last_step) {
    // The step that ended the contact took half its last force and torques times its motion.
    const ContactGeometry& g = *last_step;
    const double verlet = -0.5 * h.force_prev.dot(g.velocity) * g.dt -
                          0.5 * h.torque_i_prev.dot(g.omega_i) * g.dt -
                          0.5 * h.torque_j_prev.dot(g.omega_j) * g.dt;
    const double stored_prev = h.normal_stored_prev + h.tangential_stored + h.rolling_stored;
    e.numerical = verlet + stored_prev - (e.hysteresis + e.sliding + e.rolling);
  }
  return e;
}

}  // namespace seedsim::law
