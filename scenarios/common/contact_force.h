#pragma once
// The total contact force on one body, summed from the world's contact records of the last
// step. Under our laws (ContactMode::dem) this is what World::force holds for a fixed or
// prescribed body (no gravity acts on those); under Bullet's contacts (ContactMode::bullet)
// World::force of a prescribed body stays zero, and the records are the only account of what
// Bullet's solver did: each manifold point's applied impulses (normal and both lateral
// friction directions) over the step (callbacks/bullet_glue.cpp, bullet_records). That is the
// force a load cell on a kinematic probe would feel from Bullet's contacts. With Bullet's
// defaults (split impulse on, but only for penetrations deeper than 4 cm) the Baumgarte
// position correction of a millimetre overlap is part of the normal impulse, so it is counted:
// it is a force Bullet applies, not a separate push.
#include "engine/world.h"

namespace seedsim::scenario {

/// Sum over the last step's contact records of the force on `body` (records hold the force on
/// their body a; body b gets minus that). Needs WorldConfig::record_contacts (the scenarios'
/// worlds keep it on). (unit: N)
Vec3 contact_force_on(const World& w, int body);

}  // namespace seedsim::scenario
