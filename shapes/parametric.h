#pragma once
// Parametric closed meshes: the four maize seed shapes of the paper (Figure 2), the three soil
// particle shapes (Figure 3), and the simple solids the tests check against closed forms.
// Lengths in whatever unit the caller uses (make_meshes works in millimetres, tests in metres).
//
// Seed frame: x = width, y = height (tip at -y, crown at +y), z = thickness; the bounding box
// is centred on the origin and equals the requested width x height x thickness exactly.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "shapes/mesh.h"

namespace seedsim::shapes {

/// Triaxial ellipsoid with semi-axes (a, b, c) along (x, y, z); `rings` latitude bands,
/// `segments` around. Vertices lie on the ellipsoid (the mesh is inscribed).
TriMesh make_ellipsoid(double a, double b, double c, int rings = 64, int segments = 128);
TriMesh make_sphere(double radius, int rings = 64, int segments = 128);
/// Axis-aligned box centred on the origin.
TriMesh make_box(const Eigen::Vector3d& size);
/// Tetrahedron with the given corners, oriented outward whatever their order.
TriMesh make_tetrahedron(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                         const Eigen::Vector3d& p2, const Eigen::Vector3d& p3);
/// Regular tetrahedron of edge `edge`, centroid at the origin, one face parallel to z = const.
TriMesh make_regular_tetrahedron(double edge);
/// Circular cylinder along z, centred on the origin.
TriMesh make_cylinder(double radius, double length, int segments = 96);

enum class SeedShape { horse_tooth, truncated_pyramid, ellipsoid_cone, spheroid };
std::string to_string(SeedShape shape);
std::vector<SeedShape> all_seed_shapes();

struct SeedSize {
  double width = 8.22;      ///< x, mm (measured seed of the paper)
  double height = 12.21;    ///< y, crown to tip
  double thickness = 4.83;  ///< z
};

/// The seed shape, scaled so its bounding box is exactly width x height x thickness.
/// Resolution: `rings` latitude bands and `segments` around for the curved shapes.
TriMesh make_seed(SeedShape shape, const SeedSize& size = {}, int rings = 96, int segments = 128);

/// Scales each axis so the bounding box is exactly `size`, centred on the origin.
void fit_to_box(TriMesh& mesh, const Eigen::Vector3d& size);

}  // namespace seedsim::shapes
