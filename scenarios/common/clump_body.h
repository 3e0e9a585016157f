#pragma once
// Shipped clumps (meshes/<name>.clump.toml) as engine bodies.
#include <filesystem>
#include <string>

#include "engine/world.h"
#include "shapes/clump.h"

namespace seedsim::scenario {

/// A clump by shipped name ("horse_tooth", "soil_sphere", ...) or by path to a .clump.toml.
shapes::Clump load_clump(const std::string& name_or_path);
/// A body of the clump's spheres, mass and principal moments (body frame = principal frame, so
/// the inertia tensor is diagonal), at this pose.
BodyDef clump_body(const shapes::Clump& c, int type, const Vec3& position,
                   const Quat& orientation = Quat::Identity());
/// The orientation that puts the clump's thinnest mesh extent along world z (the flat side
/// down, as the seed is fixed to the texture analyser's probe) and its longest along x.
Quat flat_side_down(const shapes::Clump& c);
/// Lowest point of a body's spheres in the world (unit: m).
double lowest_point(const World& w, int body);
/// Lowest point of the clump's spheres at a pose, relative to the centre (unit: m, <= 0).
double lowest_offset(const shapes::Clump& c, const Quat& orientation);

}  // namespace seedsim::scenario
