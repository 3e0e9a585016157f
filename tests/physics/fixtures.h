#pragma once
// Shared set-ups for the physics tier: materials of the published benchmarks and a helper that
// records one contact's history through a run.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "engine/world.h"

namespace seedsim::test {

inline law::Material material(double youngs, double poisson, double density) {
  law::Material m;
  m.density = density;
  m.poisson_ratio = poisson;
  m.shear_modulus = youngs / (2.0 * (1.0 + poisson));
  return m;
}

inline law::Material rigid_wall() {
  law::Material m;
  m.density = 1.0;
  m.shear_modulus = 1.0;
  m.poisson_ratio = 0.0;
  m.rigid = true;
  return m;
}

inline law::Interaction elastic(double restitution = 1.0, double friction = 0.0) {
  law::Interaction p;
  p.restitution = restitution;
  p.static_friction = friction;
  p.rolling_friction = 0.0;
  p.rolling = law::RollingModel::none;
  return p;
}

/// Time history of the first contact of a run.
struct ImpactTrace {
  double max_overlap = 0.0;
  double max_force = 0.0;
  double t_start = -1.0;  ///< interpolated first touch (s)
  double t_end = -1.0;    ///< interpolated separation (s)
  double duration() const { return t_end - t_start; }
};

/// Steps the world until the first contact has ended (or max_steps). `gap` returns the
/// surface gap of the pair (negative in contact); first touch and separation are interpolated
/// linearly in it between steps.
template <class GapFn>
ImpactTrace trace_impact(World& w, long max_steps, GapFn gap) {
  ImpactTrace tr;
  bool in_contact = false;
  double g_prev = gap();
  double t_prev = w.time();
  for (long k = 0; k < max_steps; ++k) {
    w.step();
    const double g = gap();
    for (const ContactRecord& c : w.contacts()) {
      tr.max_overlap = std::max(tr.max_overlap, c.overlap);
      tr.max_force = std::max(tr.max_force, c.normal_force);
    }
    if (!in_contact && g < 0) {
      in_contact = true;
      tr.t_start = t_prev + (w.time() - t_prev) * g_prev / (g_prev - g);
    }
    if (in_contact && g >= 0) {
      tr.t_end = t_prev + (w.time() - t_prev) * g_prev / (g_prev - g);
      return tr;
    }
    g_prev = g;
    t_prev = w.time();
  }
  return tr;
}

}  // namespace seedsim::test
