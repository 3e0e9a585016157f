#pragma once
// Materials and pair interactions of a scenario, read from a Config (keys `materials.<type>.*`
// and `<type_a>_<type_b>.*`, e.g. `seed_soil.surface_energy`), and the contact-mode switch
// (--contacts eepa | hertz-mindlin | bullet).
#include <map>
#include <string>
#include <vector>

#include "config.h"
#include "engine/world.h"
#include "laws/parameters.h"

namespace seedsim::scenario {

enum class Contacts { eepa, hertz_mindlin, bullet };
/// "eepa", "hertz-mindlin", "bullet"; anything else is an InputError naming --contacts.
Contacts parse_contacts(const std::string& text);
const char* to_string(Contacts c);
ContactMode contact_mode(Contacts c);

/// A material from `materials.<name>.{density, shear_modulus, poisson_ratio, rigid}`. When
/// `density` is given (> 0), the key `materials.<name>.density` is not read (a clump's density).
law::Material read_material(Config& c, const std::string& name, double density = 0.0);
/// An interaction from `<key>.*` (normal, restitution, static_friction, rolling_friction,
/// rolling, rolling_damping_ratio, pull_off_force, surface_energy, plasticity_ratio,
/// slope_exponent, tensile_exponent, tangential_multiplier, tangential_spring). Throws
/// ParameterError listing every problem (law::validate), each starting with the key.
law::Interaction read_interaction(Config& c, const std::string& key);
/// The same parameters under another contact choice: hertz-mindlin keeps restitution, friction
/// and rolling and resets every EEPA-only field to its default (law::validate refuses them
/// with Hertz-Mindlin); eepa and bullet leave the parameters as they are (Bullet maps
/// restitution and friction itself).
law::Interaction under(const law::Interaction& p, Contacts c);

/// The types of a seed-soil scenario and their ids in a World.
struct TypeIds {
  int seed = -1, soil = -1, wall = -1;
};

/// Everything a seed-in-soil world needs, read once from the config.
struct SeedSoilParams {
  law::Material seed, soil, wall;
  law::Interaction seed_soil, soil_soil, seed_seed, soil_wall, seed_wall;
  std::string set_name;           ///< e.g. "soil_25"
  double moisture_percent = 0.0;  ///< of the soil, informative
  /// Reads materials.{seed,soil,wall}, the five interactions and set.{name,moisture_percent}.
  /// The seed's density is the clump's (mass / mesh volume).
  static SeedSoilParams read(Config& c, double seed_density);
  /// The interactions under a contact choice (see under()).
  SeedSoilParams under(Contacts c) const;
  /// Adds the three types and all pair interactions to a world.
  TypeIds add_to(World& w) const;
  /// Canonical text of the soil's material and soil_soil / soil_wall (the bed's hash).
  std::string soil_text() const;
};

/// One interaction as canonical text (for hashes and logs).
std::string to_text(const law::Interaction& p);
std::string to_text(const law::Material& m);

}  // namespace seedsim::scenario
