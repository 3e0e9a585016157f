#pragma once
// Walls: static or kinematic geometry that particles touch. Bullet gets a collision shape for
// each (it finds which bodies are near which wall); the exact distance from a sphere to the
// wall is computed here in closed form, so the overlap a law sees is exact to round-off.
#include <array>
#include <string>
#include <vector>

#include "engine/motion.h"

namespace seedsim {

enum class WallKind { plane, box, cylinder, mesh };
const char* to_string(WallKind k);

struct WallDef {
  std::string name;
  WallKind kind = WallKind::plane;
  int type = 0;  ///< material / interaction type
  Pose pose;     ///< local frame at t = 0
  // plane: the local z = 0 plane, particles on the +z side (the normal is local +z).
  // box: solid box of these half extents centred at the local origin (unit: m).
  Vec3 half_extents{0, 0, 0};
  // cylinder: open shell of this radius about the local z axis from z = 0 to z = height, no
  // thickness; particles may touch it from inside or outside (unit: m).
  double radius = 0.0;
  double height = 0.0;
  // mesh: triangles in the local frame (unit: m); particles touch either side.
  std::vector<Vec3> vertices;
  std::vector<std::array<int, 3>> triangles;
  Motion motion;  ///< empty: static
};

/// Closest point on the wall surface (local frame) to a local point; `inside` tells whether
/// the point is behind the surface (under the plane, inside the box). For the cylinder shell
/// and meshes inside is always false.
struct SurfacePoint {
  Vec3 point{0, 0, 0};
  double distance = 0.0;  ///< signed: negative when inside
  bool on_face = true;    ///< mesh: the closest point is inside a triangle (not edge/vertex)
};
SurfacePoint closest_on_plane(const Vec3& p);
SurfacePoint closest_on_box(const Vec3& half, const Vec3& p);
SurfacePoint closest_on_cylinder(double radius, double height, const Vec3& p);
SurfacePoint closest_on_triangle(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& p);

/// Closest point on an analytic wall (plane, box, cylinder) to a point in its local frame; the
/// one place that dispatches on the kind, for the glue's candidates and the exact contacts.
/// A mesh has no single closest point: see mesh_surface_points.
SurfacePoint closest_on_analytic_wall(const WallDef& wall, const Vec3& local);

/// The contacts of a sphere (centre `p` in the mesh's local frame, radius r) with the listed
/// triangles of a mesh wall, nearest first: one per touched face; edge and vertex contacts only
/// where no face is touched, each distinct closest point once (two triangles share an edge).
void mesh_surface_points(const WallDef& mesh, const int* triangles, std::size_t count,
                         const Vec3& p, double r, std::vector<SurfacePoint>& out);

/// Helpers to make common walls.
WallDef make_plane(const std::string& name, int type, const Vec3& point, const Vec3& normal);
WallDef make_box(const std::string& name, int type, const Vec3& center, const Vec3& half_extents);
WallDef make_cylinder(const std::string& name, int type, const Vec3& base_center, double radius,
                      double height);
/// A rectangle (two triangles) in the plane through `center` with `normal`, as a mesh wall.
WallDef make_rectangle_mesh(const std::string& name, int type, const Vec3& center,
                            const Vec3& normal, double half_size);

}  // namespace seedsim
