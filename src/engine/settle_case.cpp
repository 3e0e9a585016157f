#include "engine/settle_case.h"

#include <random>

namespace seedsim {

WorldConfig settle_config(const SettleCase& c, ContactMode mode) {
  WorldConfig cfg;
  cfg.dt = c.dt;
  cfg.mode = mode;
  cfg.gravity = Vec3(0, 0, -9.81);
  cfg.record_contacts = true;
  return cfg;
}

void build_settle_case(World& w, const SettleCase& c) {
  law::Material m;  // benchmark.md: R 1 mm, rho 2600, E 1e7 Pa, nu 0.3; walls the same
  m.name = "glass-like";
  m.density = 2600;
  m.poisson_ratio = 0.3;
  m.shear_modulus = 1.0e7 / (2 * 1.3);
  const int sphere = w.add_type("sphere", m);
  const int wall = w.add_type("wall", m);
  law::Interaction p;
  p.normal = c.normal;
  p.restitution = 0.5;
  p.static_friction = 0.5;
  p.rolling_friction = c.rolling_friction;
  p.rolling = c.rolling;
  if (c.normal == law::NormalModel::eepa) {
    p.plasticity_ratio = 0.5;
    p.surface_energy = 0.5;
    p.tensile_exponent = 1.5;
    p.tangential_spring = law::TangentialSpring::incremental_force;
  }
  w.set_interaction(sphere, sphere, p);
  w.set_interaction(sphere, wall, p);
  const double side = 0.05;
  w.add_wall(make_plane("floor", wall, Vec3::Zero(), Vec3::UnitZ()));
  w.add_wall(make_plane("wall-x0", wall, Vec3(0, 0, 0), Vec3::UnitX()));
  w.add_wall(make_plane("wall-x1", wall, Vec3(side, 0, 0), -Vec3::UnitX()));
  w.add_wall(make_plane("wall-y0", wall, Vec3(0, 0, 0), Vec3::UnitY()));
  w.add_wall(make_plane("wall-y1", wall, Vec3(0, side, 0), -Vec3::UnitY()));
  std::mt19937_64 rng(c.seed);
  std::uniform_real_distribution<double> jitter(-0.05e-3, 0.05e-3);
  for (int l = 0; l < c.layers; ++l) {
    for (int i = 0; i < 22; ++i) {
      for (int j = 0; j < 22; ++j) {
        const Vec3 x(1.1e-3 + 2.2e-3 * i, 1.1e-3 + 2.2e-3 * j, 1.1e-3 + 2.2e-3 * l);
        const Vec3 d(jitter(rng), jitter(rng), jitter(rng));
        w.add_body(sphere_body(1.0e-3, 2600, sphere, x + d));
      }
    }
  }
}

double mean_height(const World& w) {
  double z = 0.0;
  for (std::size_t b = 0; b < w.body_count(); ++b) z += w.position(static_cast<int>(b)).z();
  return w.body_count() ? z / static_cast<double>(w.body_count()) : 0.0;
}

}  // namespace seedsim
