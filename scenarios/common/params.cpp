#include "params.h"

#include <sstream>

#include "common/error.h"
#include "io/csv.h"

namespace seedsim::scenario {

Contacts parse_contacts(const std::string& text) {
  if (text == "eepa") return Contacts::eepa;
  if (text == "hertz-mindlin") return Contacts::hertz_mindlin;
  if (text == "bullet") return Contacts::bullet;
  throw InputError("--contacts", "'" + text + "': one of eepa, hertz-mindlin, bullet expected");
}

const char* to_string(Contacts c) {
  switch (c) {
    case Contacts::eepa:
      return "eepa";
    case Contacts::hertz_mindlin:
      return "hertz-mindlin";
    case Contacts::bullet:
      return "bullet";
  }
  return "?";
}

ContactMode contact_mode(Contacts c) {
  return c == Contacts::bullet ? ContactMode::bullet : ContactMode::dem;
}

law::Material read_material(Config& c, const std::string& name, double density) {
  const std::string k = "materials." + name + ".";
  law::Material m;
  m.name = name;
  m.density = density > 0 ? density : c.positive(k + "density");
  m.shear_modulus = c.positive(k + "shear_modulus");
  m.poisson_ratio = c.number(k + "poisson_ratio", -1.0, 0.5, true, true);
  m.rigid = c.boolean(k + "rigid");
  return m;
}

law::Interaction read_interaction(Config& c, const std::string& key) {
  const std::string k = key + ".";
  law::Interaction p;
  p.normal = c.choice(k + "normal", {"eepa", "hertz_mindlin"}) == "eepa"
                 ? law::NormalModel::eepa
                 : law::NormalModel::hertz_mindlin;
  p.restitution = c.number(k + "restitution", 0.0, 1.0, true, false);
  p.static_friction = c.non_negative(k + "static_friction");
  p.rolling_friction = c.non_negative(k + "rolling_friction");
  const std::string r = c.choice(k + "rolling", {"none", "constant_torque", "epsd"});
  p.rolling = r == "none"              ? law::RollingModel::none
              : r == "constant_torque" ? law::RollingModel::constant_torque
                                       : law::RollingModel::epsd;
  p.rolling_damping_ratio = c.non_negative(k + "rolling_damping_ratio");
  p.tangential_spring =
      c.choice(k + "tangential_spring", {"total_displacement", "incremental_force"}) ==
              "total_displacement"
          ? law::TangentialSpring::total_displacement
          : law::TangentialSpring::incremental_force;
  p.pull_off_force = c.number(k + "pull_off_force");
  p.surface_energy = c.non_negative(k + "surface_energy");
  p.plasticity_ratio = c.number(k + "plasticity_ratio", 0.0, 1.0, false, true);
  p.slope_exponent = c.positive(k + "slope_exponent");
  p.tensile_exponent = c.non_negative(k + "tensile_exponent");
  p.tangential_multiplier = c.positive(k + "tangential_multiplier");
  std::vector<std::string> problems;
  law::validate(p, key, problems);
  if (!problems.empty()) {
    std::string msg;
    for (const std::string& s : problems) msg += (msg.empty() ? "" : "; ") + s;
    throw ParameterError(msg);
  }
  return p;
}

law::Interaction under(const law::Interaction& p, Contacts c) {
  if (c != Contacts::hertz_mindlin) return p;
  law::Interaction h = p;
  const law::Interaction d;  // the defaults of every EEPA-only field
  h.normal = law::NormalModel::hertz_mindlin;
  h.pull_off_force = d.pull_off_force;
  h.surface_energy = d.surface_energy;
  h.plasticity_ratio = d.plasticity_ratio;
  h.slope_exponent = d.slope_exponent;
  h.tensile_exponent = d.tensile_exponent;
  h.tangential_multiplier = d.tangential_multiplier;
  h.k1_direct = d.k1_direct;
  h.k_adh_direct = d.k_adh_direct;
  return h;
}

SeedSoilParams SeedSoilParams::read(Config& c, double seed_density) {
  SeedSoilParams s;
  s.set_name = c.string("set.name");
  s.moisture_percent = c.number("set.moisture_percent", 0.0, 100.0);
  s.seed = read_material(c, "seed", seed_density);
  s.soil = read_material(c, "soil");
  s.wall = read_material(c, "wall");
  s.seed_soil = read_interaction(c, "seed_soil");
  s.soil_soil = read_interaction(c, "soil_soil");
  s.seed_seed = read_interaction(c, "seed_seed");
  s.soil_wall = read_interaction(c, "soil_wall");
  s.seed_wall = read_interaction(c, "seed_wall");
  return s;
}

SeedSoilParams SeedSoilParams::under(Contacts c) const {
  SeedSoilParams s = *this;
  for (law::Interaction* p : {&s.seed_soil, &s.soil_soil, &s.seed_seed, &s.soil_wall, &s.seed_wall})
    *p = scenario::under(*p, c);
  return s;
}

TypeIds SeedSoilParams::add_to(World& w) const {
  TypeIds t;
  t.seed = w.add_type("seed", seed);
  t.soil = w.add_type("soil", soil);
  t.wall = w.add_type("wall", wall);
  w.set_interaction(t.seed, t.soil, seed_soil);
  w.set_interaction(t.soil, t.soil, soil_soil);
  w.set_interaction(t.seed, t.seed, seed_seed);
  w.set_interaction(t.soil, t.wall, soil_wall);
  w.set_interaction(t.seed, t.wall, seed_wall);
  // Walls never touch walls, but every pair of types needs an entry: reuse soil_wall.
  w.set_interaction(t.wall, t.wall, soil_wall);
  return t;
}

std::string to_text(const law::Interaction& p) {
  std::ostringstream s;
  const auto f = [](double v) { return io::format_double(v); };
  s << law::to_string(p.normal) << " e=" << f(p.restitution) << " mus=" << f(p.static_friction)
    << " mur=" << f(p.rolling_friction) << " rolling=" << law::to_string(p.rolling)
    << " etar=" << f(p.rolling_damping_ratio) << " spring=" << law::to_string(p.tangential_spring)
    << " f0=" << f(p.pull_off_force) << " dg=" << f(p.surface_energy)
    << " lp=" << f(p.plasticity_ratio) << " n=" << f(p.slope_exponent)
    << " chi=" << f(p.tensile_exponent) << " mt=" << f(p.tangential_multiplier)
    << " k1d=" << f(p.k1_direct) << " kad=" << f(p.k_adh_direct);
  return s.str();
}

std::string to_text(const law::Material& m) {
  return m.name + " rho=" + io::format_double(m.density) +
         " G=" + io::format_double(m.shear_modulus) + " nu=" + io::format_double(m.poisson_ratio) +
         (m.rigid ? " rigid" : "");
}

std::string SeedSoilParams::soil_text() const {
  return "soil: " + to_text(soil) + "\nwall: " + to_text(wall) +
         "\nsoil_soil: " + to_text(soil_soil) + "\nsoil_wall: " + to_text(soil_wall) + "\n";
}

}  // namespace seedsim::scenario
