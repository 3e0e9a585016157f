#pragma once
// The reduced single-contact model the diagnosis refits many times: one seed, represented by a
// sphere of its mass and of a contact radius R*, against the soil, represented by a flat
// half-space of effective modulus E*. It runs the project's own contact laws
// (callbacks/laws: EEPA with n = chi = 3/2, which collapses exactly onto Hertz-Mindlin when the
// plasticity ratio and the surface energy are zero) with the additive terms the laws lack
// (air drag and a rate-dependent normal damping), which are applied here and only when their
// strength is non-zero, so the laws' behaviour is unchanged when a mechanism is off.
//
//  - compression: the seed is glued to the probe; the overlap is the recorded probe travel past
//    first touch (quasi-static: the probe speed enters the damping only).
//  - drop: a sphere in the x-z plane (x, z, spin about y) released at rest in z with a small
//    horizontal velocity; gravity, optional quadratic drag, the full composed contact law
//    (normal, tangential, rolling) against the plane z = 0; adaptive step (fine in contact).
//  - slide: quasi-static tilt: the seed is set down (virgin loading to its weight), the tray
//    tilts, the normal load falls along the unloading branch, and the seed slips where the
//    down-slope weight reaches mu_s times the law's Coulomb limit force (which EEPA raises by
//    the adhesion, Thakur 2014 eq. 13). Slip angle from bisection.
//
// Why reduced: a full scenario costs seconds to minutes; the diagnosis needs thousands of
// evaluations. The reduced model is the model the twin data of the tests are made with, so it
// is faithful there; for lab data it is a single-contact idealisation of many soil contacts.
#include <vector>

namespace seedsim::diag {

/// Every physical parameter of the reduced model; mechanisms switch some of them on.
struct ModelParams {
  double effective_modulus = 2.5e6;    ///< E* seed-soil (unit: Pa)
  double restitution = 0.6;            ///< e (unit: -)
  double static_friction = 0.3;        ///< mu_s (unit: -)
  double plasticity_ratio = 0.0;       ///< lambda_p (unit: -), EEPA
  double surface_energy = 0.0;         ///< Delta gamma (unit: J/m^2), EEPA
  double rolling_friction = 0.0;       ///< mu_r (unit: -), constant torque (EDEM standard)
  double tangential_multiplier = 1.0;  ///< k_t / k_t(Mindlin) (unit: -)
  double viscous_time = 0.0;           ///< A of the rate-dependent damping F = A k_n v_n (unit: s)
  double drag_area = 0.0;              ///< C_d times frontal area (unit: m^2)
};

/// What the recording set fixes about the seed.
struct SeedSpec {
  double mass = 3.1e-4;         ///< (unit: kg)
  double radius = 3.9e-3;       ///< R* of the seed-soil contact and the sphere (unit: m)
  double inertia_factor = 0.4;  ///< I = f m R^2 (unit: -)
  double air_density = 1.2;     ///< (unit: kg/m^3)
  double gravity = 9.81;        ///< (unit: m/s^2)
};

/// A seed of `mass_kg` with a density of 1250 kg/m^3 (maize kernels, 1200-1300): the radius of
/// the sphere of the same volume.
SeedSpec seed_from_mass(double mass_kg);

/// Force on the probe at each recorded displacement (unit: N; + pushing into the soil).
/// `time` gives the probe speed for the damping terms.
std::vector<double> simulate_compression(const ModelParams& p, const SeedSpec& s,
                                         const std::vector<double>& time,
                                         const std::vector<double>& displacement);

struct DropTrajectory {
  std::vector<double> x, z;          ///< centroid at the requested times (unit: m)
  std::vector<double> apex;          ///< lowest point's height at each apex after a bounce (m)
  std::vector<double> impact_time;   ///< time of each contact start (unit: s)
  std::vector<double> impact_speed;  ///< normal speed at each contact start (unit: m/s)
  double rest_time = -1.0;           ///< first time the seed is at rest, -1 if never (s)
};

/// Drop released from `height` (lowest point above the soil, unit: m) with horizontal velocity
/// `vx0` (unit: m/s), sampled at `times` (unit: s, ascending, from 0).
DropTrajectory simulate_drop(const ModelParams& p, const SeedSpec& s, double height, double vx0,
                             const std::vector<double>& times);

/// Slip angle (unit: deg) of a seed on a tray tilted quasi-statically.
double simulate_slide(const ModelParams& p, const SeedSpec& s);

}  // namespace seedsim::diag
