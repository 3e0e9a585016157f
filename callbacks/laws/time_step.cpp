#include "laws/time_step.h"

#include <cmath>
#include <numbers>

namespace seedsim::law {

double rayleigh_time_step(double radius, double density, double shear_modulus, double poisson) {
  return std::numbers::pi * radius * std::sqrt(density / shear_modulus) /
         (0.1631 * poisson + 0.8766);
}

double hertz_max_overlap(double e_star, double r_star, double m_star, double v) {
  return std::pow(15.0 * m_star * v * v / (16.0 * e_star * std::sqrt(r_star)), 0.4);
}

double hertz_contact_time(double e_star, double r_star, double m_star, double v) {
  // t_c = 2 (delta_max / v) int_0^1 (1 - x^(5/2))^(-1/2) dx = (delta_max / v) 0.8 sqrt(pi)
  // Gamma(2/5) / Gamma(9/10) = 2.9432752 delta_max / v. (The 2.94392 quoted in validation.md
  // 1.2, used by a first version, is 2.2e-4 too large; a converged impact shows it.)
  const double c = 0.8 * std::sqrt(std::numbers::pi) * std::tgamma(0.4) / std::tgamma(0.9);
  return c * hertz_max_overlap(e_star, r_star, m_star, v) / v;
}

double steps_per_oscillation(double mass_eff, double k_tangent, double dt) {
  return 2.0 * std::numbers::pi * std::sqrt(mass_eff / k_tangent) / dt;
}

}  // namespace seedsim::law
