#include "contact_force.h"

namespace seedsim::scenario {

Vec3 contact_force_on(const World& w, int body) {
  const auto id = static_cast<std::uint32_t>(body);
  Vec3 f = Vec3::Zero();
  for (const ContactRecord& c : w.contacts()) {
    if (c.key.body_a == id)
      f += c.force;
    else if (!c.key.is_wall() && c.key.body_b == id)
      f -= c.force;
  }
  return f;
}

}  // namespace seedsim::scenario
