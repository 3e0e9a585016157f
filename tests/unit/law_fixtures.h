#pragma once
// Shared fixtures of the contact-law unit tests: materials with hand-checkable numbers, and a
// driver that pushes one contact through a prescribed overlap history (a list of waypoints
// walked with a fixed step), so every test sees the same discretised path.
#include <algorithm>
#include <cmath>
#include <vector>

#include "laws/contact_law.h"
#include "laws/normal.h"
#include "laws/parameters.h"

namespace seedsim::law::test {

/// Soda-lime glass of Chung & Ooi (2011) Test 1: E = 48 GPa, nu = 0.2, so G = 20 GPa.
inline Material glass() {
  Material m;
  m.name = "glass";
  m.density = 2800.0;
  m.shear_modulus = 2.0e10;
  m.poisson_ratio = 0.2;
  return m;
}

inline Material rigid_wall() {
  Material m;
  m.name = "wall";
  m.density = 7800.0;
  m.rigid = true;
  return m;
}

/// A soft, soil-like material: E = 10 MPa, nu = 0.3 (the worked EEPA example of eepa.md 4.5).
inline Material soft() {
  Material m;
  m.name = "soft";
  m.density = 1400.0;
  m.poisson_ratio = 0.3;
  m.shear_modulus = 10.0e6 / (2.0 * (1.0 + m.poisson_ratio));
  return m;
}

/// Overlaps visited walking `waypoints` with steps no longer than `step`; each waypoint is hit
/// exactly. The first waypoint itself is not emitted (it is the state before the first step).
inline std::vector<double> walk(const std::vector<double>& waypoints, double step) {
  std::vector<double> out;
  for (std::size_t w = 1; w < waypoints.size(); ++w) {
    const double a = waypoints[w - 1], b = waypoints[w];
    const int m = std::max(1, static_cast<int>(std::ceil(std::abs(b - a) / step - 1e-9)));
    for (int k = 1; k <= m; ++k) out.push_back(k == m ? b : a + (b - a) * k / m);
  }
  return out;
}

struct Sample {
  double delta = 0.0;
  double force = 0.0;
  Branch branch = Branch::none;
  double delta_p = 0.0;
  double k_adh = 0.0;
};

/// eepa_normal along a path (overlaps > 0 only: the contact is not ended in between).
inline std::vector<Sample> drive_eepa(const EepaConstants& c, const std::vector<double>& path,
                                      ContactHistory& h) {
  std::vector<Sample> out;
  out.reserve(path.size());
  for (double d : path) {
    const NormalResult r = eepa_normal(c, d, h);
    out.push_back({d, r.f_spring, r.branch, h.delta_p, h.k_adh});
  }
  return out;
}

/// A quasi-static geometry: overlap only, no velocity (no damping), sphere on a wall.
inline ContactGeometry quasi_static(double delta, double r_star, double m_star = 1e-3) {
  ContactGeometry g;
  g.overlap = delta;
  g.radius_eff = r_star;
  g.mass_eff = m_star;
  g.arm_i = r_star;
  g.j_is_wall = true;
  g.dt = 1e-6;
  return g;
}

}  // namespace seedsim::law::test
