#include "engine/walls.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace seedsim {

const char* to_string(WallKind k) {
  switch (k) {
    case WallKind::plane:
      return "plane";
    case WallKind::box:
      return "box";
    case WallKind::cylinder:
      return "cylinder";
    case WallKind::mesh:
      return "mesh";
  }
  return "?";
}

SurfacePoint closest_on_plane(const Vec3& p) {
  return {Vec3(p.x(), p.y(), 0.0), p.z(), true};
}

SurfacePoint closest_on_box(const Vec3& h, const Vec3& p) {
  const Vec3 q = p.cwiseMax(-h).cwiseMin(h);
  if (q != p) return {q, (p - q).norm(), true};
  // Inside: leave through the nearest face.
  int axis = 0;
  double best = h.x() - std::abs(p.x());
  for (int k = 1; k < 3; ++k) {
    const double d = h[k] - std::abs(p[k]);
    if (d < best) {
      best = d;
      axis = k;
    }
  }
  Vec3 out = p;
  out[axis] = p[axis] >= 0 ? h[axis] : -h[axis];
  return {out, -best, true};
}

SurfacePoint closest_on_cylinder(double radius, double height, const Vec3& p) {
  const double rho = std::hypot(p.x(), p.y());
  const double z = std::clamp(p.z(), 0.0, height);
  Vec3 dir = rho > 0.0 ? Vec3(p.x() / rho, p.y() / rho, 0.0) : Vec3(1.0, 0.0, 0.0);
  const Vec3 q(radius * dir.x(), radius * dir.y(), z);
  return {q, (p - q).norm(), true};
}

SurfacePoint closest_on_triangle(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& p) {
  // Voronoi-region walk (Ericson, Real-Time Collision Detection, 5.1.5).
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  auto make = [&](const Vec3& q, bool face) { return SurfacePoint{q, (p - q).norm(), face}; };
  if (d1 <= 0 && d2 <= 0) return make(a, false);
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return make(b, false);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return make(a + ab * (d1 / (d1 - d3)), false);
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return make(c, false);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return make(a + ac * (d2 / (d2 - d6)), false);
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    return make(b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6))), false);
  }
  const double denom = 1.0 / (va + vb + vc);
  return make(a + ab * (vb * denom) + ac * (vc * denom), true);
}

SurfacePoint closest_on_analytic_wall(const WallDef& wall, const Vec3& local) {
  switch (wall.kind) {
    case WallKind::plane:
      return closest_on_plane(local);
    case WallKind::box:
      return closest_on_box(wall.half_extents, local);
    case WallKind::cylinder:
      return closest_on_cylinder(wall.radius, wall.height, local);
    case WallKind::mesh:
      break;
  }
  throw std::logic_error("closest_on_analytic_wall: a mesh wall has no single closest point");
}

void mesh_surface_points(const WallDef& mesh, const int* triangles, std::size_t count,
                         const Vec3& p, double r, std::vector<SurfacePoint>& out) {
  out.clear();
  // Triangles arrive in ascending index order (the candidate list is sorted).
  SurfacePoint found[64];
  std::size_t n = 0;
  bool any_face = false;
  for (std::size_t k = 0; k < count && n < 64; ++k) {
    const auto& t = mesh.triangles[static_cast<std::size_t>(triangles[k])];
    const SurfacePoint sp = closest_on_triangle(mesh.vertices[static_cast<std::size_t>(t[0])],
                                                mesh.vertices[static_cast<std::size_t>(t[1])],
                                                mesh.vertices[static_cast<std::size_t>(t[2])], p);
    if (sp.distance >= r) continue;
    found[n++] = sp;
    any_face = any_face || sp.on_face;
  }
  for (std::size_t k = 0; k < n; ++k) {
    const SurfacePoint& sp = found[k];
    if (any_face && !sp.on_face) continue;
    const bool dup = std::any_of(out.begin(), out.end(), [&](const SurfacePoint& q) {
      return (q.point - sp.point).norm() <= 1e-9 * r;
    });
    if (!dup) out.push_back(sp);
  }
  std::stable_sort(out.begin(), out.end(), [](const SurfacePoint& x, const SurfacePoint& y) {
    return x.distance < y.distance;
  });
}

namespace {
Quat rotation_to(const Vec3& normal) {
  return Quat::FromTwoVectors(Vec3::UnitZ(), normal.normalized());
}
}  // namespace

WallDef make_plane(const std::string& name, int type, const Vec3& point, const Vec3& normal) {
  WallDef w;
  w.name = name;
  w.kind = WallKind::plane;
  w.type = type;
  w.pose.position = point;
  w.pose.orientation = rotation_to(normal);
  return w;
}

WallDef make_box(const std::string& name, int type, const Vec3& center, const Vec3& half) {
  WallDef w;
  w.name = name;
  w.kind = WallKind::box;
  w.type = type;
  w.pose.position = center;
  w.half_extents = half;
  return w;
}

WallDef make_cylinder(const std::string& name, int type, const Vec3& base_center, double radius,
                      double height) {
  WallDef w;
  w.name = name;
  w.kind = WallKind::cylinder;
  w.type = type;
  w.pose.position = base_center;
  w.radius = radius;
  w.height = height;
  return w;
}

WallDef make_rectangle_mesh(const std::string& name, int type, const Vec3& center,
                            const Vec3& normal, double half_size) {
  WallDef w;
  w.name = name;
  w.kind = WallKind::mesh;
  w.type = type;
  w.pose.position = center;
  w.pose.orientation = rotation_to(normal);
  const double s = half_size;
  w.vertices = {Vec3(-s, -s, 0), Vec3(s, -s, 0), Vec3(s, s, 0), Vec3(-s, s, 0)};
  w.triangles = {{0, 1, 2}, {0, 2, 3}};
  return w;
}

}  // namespace seedsim
