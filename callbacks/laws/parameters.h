#pragma once
// Materials and interaction parameters, the mixing rules that combine two of them, and the one
// place where parameters are validated (every problem reported at once, each naming its key).
//
// Units are SI throughout and written on every field. Names follow the EDEM/EEPA vocabulary of
// ../shared/reference/eepa.md so a user can carry values across from EDEM.
#include <string>
#include <vector>

namespace seedsim::law {

/// One particle (or wall) material.
struct Material {
  std::string name;
  double density = 0.0;        ///< (unit: kg/m^3)
  double shear_modulus = 0.0;  ///< G (unit: Pa). EDEM's input; E = 2 G (1 + nu)
  double poisson_ratio = 0.0;  ///< nu (unit: -), in (-1, 0.5)
  /// A rigid wall: contributes nothing to 1/E* and 1/G* (Chung & Ooi's "rigid plane").
  bool rigid = false;

  double youngs_modulus() const { return 2.0 * shear_modulus * (1.0 + poisson_ratio); }
};

enum class NormalModel { hertz_mindlin, eepa };
/// Rolling resistance. `constant_torque`: EDEM's standard model, each body's torque against its
/// own angular velocity. `relative_cdt`: one torque against the relative rolling velocity,
/// equal and opposite on the two bodies (Ai et al. 2011 model A as LIGGGHTS' `cdt`). `epsd`:
/// Ai et al.'s elastic-plastic spring-dashpot (EDEM's Type C).
enum class RollingModel { none, constant_torque, epsd, relative_cdt };
/// Tangential spring bookkeeping. `total_displacement`: EDEM Hertz-Mindlin, F_t = -S_t xi.
/// `incremental_force`: Thakur et al. 2014 eq. 9-10, F_t(n) = F_t(n-1) - k_t dxi.
enum class TangentialSpring { total_displacement, incremental_force };

const char* to_string(NormalModel m);
const char* to_string(RollingModel m);
const char* to_string(TangentialSpring m);

/// Parameters of one pair of types (seed-soil, soil-wall, ...).
struct Interaction {
  NormalModel normal = NormalModel::hertz_mindlin;
  double restitution = 0.5;       ///< e (unit: -), in (0, 1]
  double static_friction = 0.5;   ///< mu_s (unit: -), >= 0
  double rolling_friction = 0.0;  ///< mu_r (unit: -), >= 0
  RollingModel rolling = RollingModel::constant_torque;
  double rolling_damping_ratio = 0.3;  ///< eta_r for Type C (unit: -), >= 0

  // ---- EEPA (used when normal == eepa) --------------------------------------------------------
  double pull_off_force = 0.0;         ///< f0, signed: negative is attractive (unit: N)
  double surface_energy = 0.0;         ///< Delta gamma (unit: J/m^2), >= 0
  double plasticity_ratio = 0.0;       ///< lambda_p = 1 - k1/k2 (unit: -), in [0, 1)
  double slope_exponent = 1.5;         ///< n (unit: -), > 0
  double tensile_exponent = 1.5;       ///< chi (unit: -), >= 0
  double tangential_multiplier = 1.0;  ///< m_t (unit: -), > 0
  /// Direct stiffnesses instead of the physical ones (the rig's "direct" mode); 0 = derive.
  double k1_direct = 0.0;     ///< virgin loading stiffness (unit: N/m^n)
  double k_adh_direct = 0.0;  ///< adhesive stiffness (unit: N/m^chi); replaces surface energy

  TangentialSpring tangential_spring = TangentialSpring::total_displacement;
};

/// Validate a material; appends one message per problem, each starting with `key`.
void validate(const Material& m, const std::string& key, std::vector<std::string>& problems);
void validate(const Interaction& p, const std::string& key, std::vector<std::string>& problems);

// ---- Mixing rules (eepa.md section 1) -----------------------------------------------------------
/// 1/E* = (1 - nu_i^2)/E_i + (1 - nu_j^2)/E_j; a rigid material adds nothing.
double effective_youngs_modulus(const Material& a, const Material& b);
/// 1/G* = (2 - nu_i)/G_i + (2 - nu_j)/G_j (Mindlin); a rigid material adds nothing.
double effective_shear_modulus(const Material& a, const Material& b);
/// 1/R* = 1/R_i + 1/R_j; a wall (r_j <= 0) gives R* = R_i.
double effective_radius(double r_i, double r_j);
/// 1/m* = 1/m_i + 1/m_j; an infinite mass (m <= 0 or inf) gives the other mass.
double effective_mass(double m_i, double m_j);
/// beta = ln e / sqrt(ln^2 e + pi^2) (Tsuji et al. 1992); negative for e < 1, 0 for e = 1.
double damping_beta(double restitution);

}  // namespace seedsim::law
