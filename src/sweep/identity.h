#pragma once
// The identity model: a cheap, closed-form stand-in for the repose and slide scenarios, run by
// the sweep runner exactly as a scenario is (a child process reading a preset, --set
// overrides and writing a JSON summary), so the calibration loop is proven before a single DEM
// run: its significant factors, its response surface and its solutions are known.
//
// Inputs are the seven seed-soil EEPA parameters the paper screens (Table 3), by the same keys
// the scenarios read. With the coded values u, v, w of static friction, surface energy and
// plasticity ratio over the paper's ranges (u = (mu_s - 0.125) / 0.075, v = (gamma - 3) / 2,
// w = (lambda_p - 0.55) / 0.15):
//
//   repose_angle_deg = 36 + 2.5 u + 3 v + 1.5 w - 1.2 u^2 - 0.8 v^2 - 0.3 w^2 + 0.4 u v
//   slip_angle_deg   = atan(mu_s + 0.05 gamma)  in degrees
//
// plus, on each, noise_deg times a standard normal drawn from identity.seed (the replicate
// seed). Restitution, rolling friction, tensile exponent and tangential multiplier have no
// effect: a screening must find exactly static friction, surface energy and plasticity ratio.
#include <cstdint>

namespace seedsim::sweep::identity {

struct Inputs {
  double restitution = 0.45;
  double static_friction = 0.125;
  double rolling_friction = 0.055;
  double surface_energy = 3.0;  ///< (unit: J/m^2)
  double plasticity_ratio = 0.55;
  double tensile_exponent = 2.5;
  double tangential_multiplier = 0.7;
};

/// The noise-free angle of repose (unit: deg).
double repose_deg(const Inputs& x);
/// The noise-free slip angle of the inclined slide (unit: deg).
double slip_deg(const Inputs& x);
/// A standard normal number determined by `seed` and `stream` alone (splitmix64 + Box-Muller),
/// the same on every platform.
double normal(std::uint64_t seed, std::uint64_t stream);

}  // namespace seedsim::sweep::identity
