#pragma once
// Three-view PNG of a clump over the outline of its mesh (cairo), for a person to judge the fit:
// front (body x right, y up), side (z right, y up), top (x right, z up).
#include <filesystem>

#include "shapes/clump.h"
#include "shapes/mesh.h"

namespace seedsim::shapes {

/// `body_mesh` must be in the clump's body frame (metres). Throws seedsim::InputError if the
/// PNG cannot be written.
void render_clump_png(const std::filesystem::path& png, const TriMesh& body_mesh,
                      const Clump& clump);

}  // namespace seedsim::shapes
