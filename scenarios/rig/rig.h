#pragma once
// The single-contact rig: one contact of any law (sphere-sphere or sphere-wall) driven through a
// prescribed overlap history, quasi-statically (no velocity, so no damping and no tangential
// motion: what is seen is the normal spring law itself, e.g. Thakur et al. 2014 Fig. 10b for the
// user's own parameters). The logic lives here, in seedsim_rig, so tests run it without a process.
//
// Units: the rig's inputs use the units a user reads off a seed (mm for radii and overlaps);
// everything passed to the laws, and every CSV column, is SI.
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "laws/contact_law.h"

namespace seedsim::rig {

/// What a user gives (CLI flags and TOML keys carry these names, '_' written '-' on the CLI).
struct RigInputs {
  std::string law = "eepa";             ///< "eepa" or "hertz-mindlin"
  std::string contact = "sphere-wall";  ///< "sphere-wall" or "sphere-sphere"
  // ---- physical parameters ---------------------------------------------------------------------
  double youngs_modulus = 10e6;  ///< E of sphere i (unit: Pa); ignored if shear_modulus > 0
  double shear_modulus = 0.0;    ///< G of sphere i (unit: Pa); EDEM's input, replaces E when > 0
  double poisson_ratio = 0.3;    ///< nu of sphere i (unit: -)
  /// Body j: NaN = same as sphere i (sphere-sphere) or a rigid wall (sphere-wall).
  double youngs_modulus_j = std::numeric_limits<double>::quiet_NaN();  ///< (unit: Pa)
  double shear_modulus_j = std::numeric_limits<double>::quiet_NaN();   ///< (unit: Pa)
  double poisson_ratio_j = std::numeric_limits<double>::quiet_NaN();   ///< (unit: -)
  double radius_mm = 1.0;                                              ///< R_i (unit: mm)
  double radius_j_mm = std::numeric_limits<double>::quiet_NaN();       ///< R_j (mm); NaN = R_i
  double surface_energy = 0.0;    ///< Delta gamma (unit: J/m^2)
  double plasticity_ratio = 0.0;  ///< lambda_p (unit: -), in [0, 1)
  double pull_off_force = 0.0;    ///< f0, signed, negative = attractive (unit: N)
  double slope_exponent = 1.5;    ///< n (unit: -)
  double tensile_exponent = 1.5;  ///< chi (unit: -)
  // ---- direct parameters (EEPA): replace the moduli and the surface energy -------------------
  double k1 = 0.0;     ///< virgin loading stiffness (unit: N/m^n); 0 = from E*, R*
  double k_adh = 0.0;  ///< adhesive stiffness (unit: N/m^chi); 0 = from the surface energy
  // ---- the overlap history -------------------------------------------------------------------
  std::vector<double> path_mm = {0.0, 0.05, 0.0};  ///< overlap waypoints (unit: mm)
  double step_mm = 0.0;  ///< largest overlap step (unit: mm); 0 = 1/2000 of the largest waypoint
};

struct RigRow {
  double overlap = 0.0;  ///< (unit: m)
  double force = 0.0;    ///< normal spring force, + repulsive (unit: N)
  law::Branch branch = law::Branch::none;
  double delta_p = 0.0;     ///< plastic overlap (unit: m)
  double k_adh = 0.0;       ///< adhesive stiffness in use (unit: N/m^chi)
  double stored = 0.0;      ///< stored normal elastic energy (unit: J)
  double dissipated = 0.0;  ///< cumulative hysteresis since the start of the path (unit: J)
};

struct RigResult {
  std::vector<RigRow> rows;  ///< one per step; the first is the path's first waypoint
  law::PairLaw law;
  double r_star = 0.0;           ///< (unit: m)
  law::EepaConstants constants;  ///< k1, k2, ... (EEPA only)
  std::string description;       ///< one line of all the parameters, for file headers
  std::string title;             ///< a short one for the plot
};

/// Every problem with the inputs, each naming its parameter; empty when they are usable.
std::vector<std::string> validate(const RigInputs& in);

/// Runs the rig. Throws seedsim::ParameterError listing every problem of validate().
RigResult run(const RigInputs& in);

/// Reads a TOML file whose keys are RigInputs' field names (path_mm an array). Throws
/// seedsim::InputError naming the file (and line) for a syntax error, a wrong type or an
/// unknown key. Keys not in the file keep the values of `base`.
RigInputs load_toml(const std::filesystem::path& file, RigInputs base = {});

/// CSV: "# ..." lines with the parameters, then overlap_m, force_N, branch, delta_p_m,
/// k_adh, stored_J, dissipated_J. Throws seedsim::InputError naming the file on failure.
void write_csv(const std::filesystem::path& file, const RigResult& r);

/// Parses "0,0.1,0.02" (CLI --path) into numbers; throws seedsim::ParameterError naming `key`.
std::vector<double> parse_list(const std::string& text, const std::string& key);

}  // namespace seedsim::rig
