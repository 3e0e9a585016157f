#pragma once
// The settle-N benchmark case of ../shared/reference/benchmark.md, built once here so the
// bench, the settle scenario and the tests measure the same work.
#include <cstdint>

#include "engine/world.h"

namespace seedsim {

struct SettleCase {
  int layers = 2;                 ///< 2: settle-1k (968), 22: settle-10k, 103: settle-50k
  std::uint64_t seed = 20261212;  ///< random offsets of the lattice (stated in the output)
  double dt = 1.0e-5;             ///< (unit: s)
  law::NormalModel normal = law::NormalModel::hertz_mindlin;
  double rolling_friction = 0.05;  ///< mu_r, constant torque (benchmark.md: 0.05)
  /// benchmark.md: EDEM's constant torque; relative_cdt is LIGGGHTS' definition of the same
  /// name (the cross-check of src/bench/README.md).
  law::RollingModel rolling = law::RollingModel::constant_torque;
};

/// Adds the box (floor and four side walls), the spheres and their parameters to `world`.
void build_settle_case(World& world, const SettleCase& c);
/// The world configuration the case needs (time step, gravity) in the given contact mode.
WorldConfig settle_config(const SettleCase& c, ContactMode mode);
/// Mean sphere centre height (unit: m).
double mean_height(const World& world);

}  // namespace seedsim
