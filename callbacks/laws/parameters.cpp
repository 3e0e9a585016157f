#include "laws/parameters.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>

namespace seedsim::law {

const char* to_string(NormalModel m) {
  switch (m) {
    case NormalModel::hertz_mindlin:
      return "hertz-mindlin";
    case NormalModel::eepa:
      return "eepa";
  }
  return "?";
}
const char* to_string(RollingModel m) {
  switch (m) {
    case RollingModel::none:
      return "none";
    case RollingModel::constant_torque:
      return "constant-torque";
    case RollingModel::epsd:
      return "epsd";
    case RollingModel::relative_cdt:
      return "relative-cdt";
  }
  return "?";
}
const char* to_string(TangentialSpring m) {
  switch (m) {
    case TangentialSpring::total_displacement:
      return "total-displacement";
    case TangentialSpring::incremental_force:
      return "incremental-force";
  }
  return "?";
}

namespace {
// %g, not std::to_string: 1e-7 must not print as "0.000000" in a message about that value.
std::string show(double value) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", value);
  return buf;
}

void need(bool ok, const std::string& key, const char* field, double value, const char* rule,
          std::vector<std::string>& problems) {
  if (ok && std::isfinite(value)) return;
  problems.push_back(key + "." + field + " = " + show(value) + ": must be " + rule);
}

// An EEPA-only key given a non-default value under another normal law would be silently ignored.
void eepa_only(double value, double default_value, const std::string& key, const char* field,
               NormalModel normal, std::vector<std::string>& problems) {
  if (value == default_value) return;
  problems.push_back(key + "." + field + " = " + show(value) +
                     ": belongs to the EEPA law and "
                     "cannot be used with " +
                     to_string(normal) +
                     " (set normal = eepa, or "
                     "remove it)");
}
}  // namespace

void validate(const Material& m, const std::string& key, std::vector<std::string>& problems) {
  need(m.density > 0.0, key, "density", m.density, "> 0 kg/m^3", problems);
  if (!m.rigid) {
    need(m.shear_modulus > 0.0, key, "shear_modulus", m.shear_modulus, "> 0 Pa", problems);
  }
  need(m.poisson_ratio > -1.0 && m.poisson_ratio < 0.5, key, "poisson_ratio", m.poisson_ratio,
       "in (-1, 0.5)", problems);
}

void validate(const Interaction& p, const std::string& key, std::vector<std::string>& problems) {
  need(p.restitution > 0.0 && p.restitution <= 1.0, key, "restitution", p.restitution, "in (0, 1]",
       problems);
  need(p.static_friction >= 0.0, key, "static_friction", p.static_friction, ">= 0", problems);
  need(p.rolling_friction >= 0.0, key, "rolling_friction", p.rolling_friction, ">= 0", problems);
  need(p.rolling_damping_ratio >= 0.0, key, "rolling_damping_ratio", p.rolling_damping_ratio,
       ">= 0", problems);
  if (p.normal != NormalModel::eepa) {
    // One message per key actually set, naming it (a first version listed all five keys in one
    // sentence whichever was set, and let the exponents and m_t through silently).
    const Interaction d;  // the defaults
    eepa_only(p.pull_off_force, d.pull_off_force, key, "pull_off_force", p.normal, problems);
    eepa_only(p.surface_energy, d.surface_energy, key, "surface_energy", p.normal, problems);
    eepa_only(p.plasticity_ratio, d.plasticity_ratio, key, "plasticity_ratio", p.normal, problems);
    eepa_only(p.slope_exponent, d.slope_exponent, key, "slope_exponent", p.normal, problems);
    eepa_only(p.tensile_exponent, d.tensile_exponent, key, "tensile_exponent", p.normal, problems);
    eepa_only(p.tangential_multiplier, d.tangential_multiplier, key, "tangential_multiplier",
              p.normal, problems);
    eepa_only(p.k1_direct, d.k1_direct, key, "k1", p.normal, problems);
    eepa_only(p.k_adh_direct, d.k_adh_direct, key, "k_adh", p.normal, problems);
    return;
  }
  need(p.pull_off_force <= 0.0, key, "pull_off_force", p.pull_off_force,
       "<= 0 N (signed: negative is attractive)", problems);
  need(p.surface_energy >= 0.0, key, "surface_energy", p.surface_energy, ">= 0 J/m^2", problems);
  need(p.plasticity_ratio >= 0.0 && p.plasticity_ratio < 1.0, key, "plasticity_ratio",
       p.plasticity_ratio, "in [0, 1)", problems);
  need(p.slope_exponent > 0.0, key, "slope_exponent", p.slope_exponent, "> 0", problems);
  need(p.tensile_exponent >= 0.0, key, "tensile_exponent", p.tensile_exponent, ">= 0", problems);
  need(p.tangential_multiplier > 0.0, key, "tangential_multiplier", p.tangential_multiplier, "> 0",
       problems);
  need(p.k1_direct >= 0.0, key, "k1", p.k1_direct, ">= 0 (0 = derive from the moduli)", problems);
  need(p.k_adh_direct >= 0.0, key, "k_adh", p.k_adh_direct,
       ">= 0 (0 = derive from the surface energy)", problems);
  if (p.k_adh_direct > 0.0 && p.surface_energy > 0.0) {
    // eepa_adhesive_stiffness would silently ignore the surface energy.
    problems.push_back(key + ".k_adh = " + show(p.k_adh_direct) + " and " + key +
                       ".surface_energy = " + show(p.surface_energy) +
                       ": give one or the other (k_adh replaces the surface energy)");
  }
}

double effective_youngs_modulus(const Material& a, const Material& b) {
  double inv = 0.0;
  for (const Material* m : {&a, &b}) {
    if (!m->rigid) inv += (1.0 - m->poisson_ratio * m->poisson_ratio) / m->youngs_modulus();
  }
  return inv > 0.0 ? 1.0 / inv : std::numeric_limits<double>::infinity();
}

double effective_shear_modulus(const Material& a, const Material& b) {
  double inv = 0.0;
  for (const Material* m : {&a, &b}) {
    if (!m->rigid) inv += (2.0 - m->poisson_ratio) / m->shear_modulus;
  }
  return inv > 0.0 ? 1.0 / inv : std::numeric_limits<double>::infinity();
}

double effective_radius(double r_i, double r_j) {
  if (r_j <= 0.0 || !std::isfinite(r_j)) return r_i;
  if (r_i <= 0.0 || !std::isfinite(r_i)) return r_j;
  return r_i * r_j / (r_i + r_j);
}

double effective_mass(double m_i, double m_j) {
  const bool inf_i = !(m_i > 0.0) || !std::isfinite(m_i);
  const bool inf_j = !(m_j > 0.0) || !std::isfinite(m_j);
  if (inf_i && inf_j) return std::numeric_limits<double>::infinity();
  if (inf_j) return m_i;
  if (inf_i) return m_j;
  return m_i * m_j / (m_i + m_j);
}

double damping_beta(double restitution) {
  if (restitution >= 1.0) return 0.0;
  const double l = std::log(restitution);
  return l / std::sqrt(l * l + std::numbers::pi * std::numbers::pi);
}

}  // namespace seedsim::law
