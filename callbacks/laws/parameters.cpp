#include "laws/parameters.h"

#include <cmath>
#include <limits>
#include <numbers>

namespace seedsim::law {

const char* to_string(NormalModel m) {
  switch (m) {
    case NormalModel::hertz_mindlin: return "hertz-mindlin";
    case NormalModel::eepa: return "eepa";
  }
  return "?";
}
const char* to_string(RollingModel m) {
  switch (m) {
    case RollingModel::none: return "none";
    case RollingModel::constant_torque: return "constant-torque";
    case RollingModel::epsd: return "epsd";
  }
  return "?";
}
const char* to_string(TangentialSpring m) {
  switch (m) {
    case TangentialSpring::total_displacement: return "total-displacement";
    case TangentialSpring::incremental_force: return "incremental-force";
  }
  return "?";
}

namespace {
void need(bool ok, const std::string& key, const char* field, double value, const char* rule,
          std::vector<std::string>& problems) {
  if (ok && std::isfinite(value)) return;
  problems.push_back(key + "." + field + " = " + std::to_string(value) + ": must be " + rule);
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
  need(p.restitution > 0.0 && p.restitution <= 1.0, key, "restitution", p.restitution,
       "in (0, 1]", problems);
  need(p.static_friction >= 0.0, key, "static_friction", p.static_friction, ">= 0", problems);
  need(p.rolling_friction >= 0.0, key, "rolling_friction", p.rolling_friction, ">= 0", problems);
  need(p.rolling_damping_ratio >= 0.0, key, "rolling_damping_ratio", p.rolling_damping_ratio,
       ">= 0", problems);
  if (p.normal != NormalModel::eepa) {
    const bool eepa_only_set = p.pull_off_force != 0.0 || p.surface_energy != 0.0 ||
                               p.plasticity_ratio != 0.0 || p.k1_direct != 0.0 ||
                               p.k_adh_direct != 0.0;
    if (eepa_only_set) {
      problems.push_back(key +
                         ": pull_off_force, surface_energy, plasticity_ratio, k1 and k_adh "
                         "belong to the EEPA law; they cannot be used with hertz-mindlin");
    }
    return;
  }
  need(p.pull_off_force <= 0.0, key, "pull_off_force", p.pull_off_force,
       "<= 0 N (signed: negative is attractive)", problems);
  need(p.surface_energy >= 0.0, key, "surface_energy", p.surface_energy, ">= 0 J/m^2", problems);
  need(p.plasticity_ratio >= 0.0 && p.plasticity_ratio < 1.0, key, "plasticity_ratio",
       p.plasticity_ratio, "in [0, 1)", problems);
  need(p.slope_exponent > 0.0, key, "slope_exponent", p.slope_exponent, "> 0", problems);
  need(p.tensile_exponent >= 0.0, key, "tensile_exponent", p.tensile_exponent, ">= 0", problems);
  need(p.tangential_multiplier > 0.0, key, "tangential_multiplier", p.tangential_multiplier,
       "> 0", problems);
  need(p.k1_direct >= 0.0, key, "k1", p.k1_direct, ">= 0 (0 = derive from the moduli)",
       problems);
  need(p.k_adh_direct >= 0.0, key, "k_adh", p.k_adh_direct,
       ">= 0 (0 = derive from the surface energy)", problems);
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
