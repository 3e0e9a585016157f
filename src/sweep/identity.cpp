#include "sweep/identity.h"

#include <cmath>
#include <numbers>

namespace seedsim::sweep::identity {

double repose_deg(const Inputs& x) {
  const double u = (x.static_friction - 0.125) / 0.075;
  const double v = (x.surface_energy - 3.0) / 2.0;
  const double w = (x.plasticity_ratio - 0.55) / 0.15;
  return 36.0 + 2.5 * u + 3.0 * v + 1.5 * w - 1.2 * u * u - 0.8 * v * v - 0.3 * w * w + 0.4 * u * v;
}

double slip_deg(const Inputs& x) {
  return std::atan(x.static_friction + 0.05 * x.surface_energy) * 180.0 / std::numbers::pi;
}

namespace {
std::uint64_t splitmix64(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}
// (0, 1]: never 0, so the logarithm below is finite.
double unit(std::uint64_t bits) {
  return (static_cast<double>(bits >> 11) + 1.0) / 9007199254740992.0;
}
}  // namespace

double normal(std::uint64_t seed, std::uint64_t stream) {
  const std::uint64_t a = splitmix64(seed * 0x100000001b3ULL + 2 * stream);
  const std::uint64_t b = splitmix64(a ^ (2 * stream + 1));
  return std::sqrt(-2.0 * std::log(unit(a))) * std::cos(2.0 * std::numbers::pi * unit(b));
}

}  // namespace seedsim::sweep::identity
