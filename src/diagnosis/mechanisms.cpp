#include "diagnosis/mechanisms.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace seedsim::diag {

double to_unit(const ParameterInfo& i, double v) {
  if (i.log_scale)
    return (std::log(v) - std::log(i.lower)) / (std::log(i.upper) - std::log(i.lower));
  return (v - i.lower) / (i.upper - i.lower);
}

double from_unit(const ParameterInfo& i, double u) {
  u = std::clamp(u, 0.0, 1.0);
  if (i.log_scale) return std::exp(std::log(i.lower) + u * (std::log(i.upper) - std::log(i.lower)));
  return i.lower + u * (i.upper - i.lower);
}

const std::vector<ParameterInfo>& baseline_parameters() {
  static const std::vector<ParameterInfo> p = {
      {"effective_modulus", "Pa", 2e5, 2e8, true, &ModelParams::effective_modulus},
      {"restitution", "-", 0.05, 0.99, false, &ModelParams::restitution},
      {"static_friction", "-", 0.02, 1.5, false, &ModelParams::static_friction},
  };
  return p;
}

const std::vector<Mechanism>& mechanisms() {
  static const std::vector<Mechanism> m = {
      {"normal_adhesion",
       {"surface_energy", "J/m^2", 0.0, 20.0, false, &ModelParams::surface_energy},
       0.0,
       true,
       0.05,
       "EEPA surface energy: moist soil holds the seed back on separation (pull-off force "
       "1.5 pi Delta-gamma a on the plastic contact radius a) and raises the friction a contact "
       "can carry (Coulomb limit on the load plus the adhesion)",
       "compression: negative force during withdrawal (pull-off); drop: low-speed bounces lose "
       "more and are captured early; slide: higher slip angle for a light seed",
       "the withdrawal phase of the compression test (pull-off), or the slide with a heavier "
       "seed (adhesion matters less against a larger weight)",
       {"plasticity"}},
      {"plasticity",
       {"plasticity_ratio", "-", 0.0, 0.9, false, &ModelParams::plasticity_ratio},
       0.0,
       true,
       0.01,
       "EEPA contact plasticity ratio lambda_p: the soil yields under the seed, so unloading is "
       "stiffer than loading (k2 = k1/(1 - lambda_p)) and an indentation remains",
       "compression: unloading branch steeper than loading, residual indentation at zero force; "
       "drop: lower bounces at every height (speed-independent for n = 3/2)",
       "the unloading branch of the compression test; drops alone cannot tell it from a lower "
       "restitution",
       {}},
      {"rolling_resistance",
       {"rolling_friction", "-", 0.0, 0.5, false, &ModelParams::rolling_friction},
       0.0,
       true,
       0.002,
       "rolling friction mu_r (EDEM constant torque): the soil resists the seed rolling",
       "drop: shorter roll-out after the bounces",
       "the roll-out of a drop released with a horizontal velocity, filmed until rest",
       {}},
      {"tangential_stiffness",
       {"tangential_multiplier", "-", 0.2, 5.0, true, &ModelParams::tangential_multiplier},
       1.0,
       false,
       0.05,
       "tangential stiffness multiplier m_t (k_t relative to Mindlin's 8 G* a): how much the "
       "contact shears elastically before it slides",
       "drop: spin and horizontal rebound at oblique impacts",
       "oblique impacts over a range of incidence angles",
       {}},
      {"rate_dependent_damping",
       {"viscous_time", "s", 0.0, 5e-4, false, &ModelParams::viscous_time},
       0.0,
       true,
       2e-6,
       "viscoelastic (Kuwabara-Kono) damping F = A k_n v_n: the restitution falls with impact "
       "speed instead of being one constant",
       "drop: the rebound ratio differs between high and low bounces and between drop heights",
       "drops from a second height (held out)",
       {}},
      {"air_drag",
       {"drag_area", "m^2", 0.0, 5e-4, false, &ModelParams::drag_area},
       0.0,
       true,
       5e-6,
       "quadratic air drag 0.5 rho C_d A |v| v on the seed in flight",
       "drop: the flight is slower than free fall and lands later; the effect grows with v^2",
       "a longer drop (a higher release), fitted on the flight segments",
       {}},
  };
  return m;
}

const Mechanism& mechanism(const std::string& name) {
  for (const Mechanism& m : mechanisms())
    if (m.name == name) return m;
  throw std::invalid_argument("unknown mechanism '" + name +
                              "' (normal_adhesion, plasticity, rolling_resistance, "
                              "tangential_stiffness, rate_dependent_damping, air_drag)");
}

}  // namespace seedsim::diag
