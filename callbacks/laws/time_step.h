#pragma once
// Time-step criteria (eepa.md 7).
namespace seedsim::law {

/// EDEM's Rayleigh time step T_R = pi R sqrt(rho / G) / (0.1631 nu + 0.8766) (unit: s), with R
/// the smallest particle radius.
double rayleigh_time_step(double radius, double density, double shear_modulus, double poisson);

/// Hertz contact duration of a sphere pair at normal impact speed v (Johnson 1985):
/// t_c = 2.9432752 delta_max / v with delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5).
double hertz_contact_time(double e_star, double r_star, double m_star, double v);
/// Maximum overlap of that impact (unit: m).
double hertz_max_overlap(double e_star, double r_star, double m_star, double v);

/// Steps per period of the stiffest linearised contact oscillation, 2 pi sqrt(m*/k) / dt: the
/// check the Rayleigh criterion misses for EEPA, whose unloading stiffness is k1/(1 - lambda_p).
double steps_per_oscillation(double mass_eff, double k_tangent, double dt);

}  // namespace seedsim::law
