#include "clump_body.h"

#include <algorithm>
#include <limits>

#include "config.h"

namespace seedsim::scenario {

shapes::Clump load_clump(const std::string& name_or_path) {
  const bool is_path =
      name_or_path.find('/') != std::string::npos || name_or_path.ends_with(".toml");
  return shapes::read_clump_file(is_path ? std::filesystem::path(name_or_path)
                                         : meshes_dir() / (name_or_path + ".clump.toml"));
}

BodyDef clump_body(const shapes::Clump& c, int type, const Vec3& position,
                   const Quat& orientation) {
  BodyDef b;
  for (const shapes::ClumpSphere& s : c.spheres) b.spheres.push_back({s.center, s.radius});
  b.mass = c.mass;
  b.inertia = c.principal_moments.asDiagonal();
  b.type = type;
  b.position = position;
  b.orientation = orientation;
  return b;
}

Quat flat_side_down(const shapes::Clump& c) {
  // Body axes sorted by mesh extent: thinnest -> world z, longest -> world x.
  const Eigen::Vector3d e = c.fidelity.mesh_bbox;
  int thin = 0, lng = 0;
  for (int k = 1; k < 3; ++k) {
    if (e[k] < e[thin]) thin = k;
    if (e[k] > e[lng]) lng = k;
  }
  if (thin == lng) lng = (thin + 1) % 3;
  Eigen::Matrix3d r;  // rows: world axes in body coordinates
  r.row(0) = Eigen::Vector3d::Unit(lng).transpose();
  r.row(2) = Eigen::Vector3d::Unit(thin).transpose();
  r.row(1) = r.row(2).cross(r.row(0));
  return Quat(r).normalized();
}

double lowest_point(const World& w, int body) {
  double z = std::numeric_limits<double>::infinity();
  const std::size_t s0 = w.first_sphere(body);
  for (std::size_t s = s0; s < s0 + w.sphere_count(body); ++s)
    z = std::min(z, w.sphere_position(s).z() - w.sphere_radius(s));
  return z;
}

double lowest_offset(const shapes::Clump& c, const Quat& q) {
  double z = std::numeric_limits<double>::infinity();
  for (const shapes::ClumpSphere& s : c.spheres) z = std::min(z, (q * s.center).z() - s.radius);
  return z;
}

}  // namespace seedsim::scenario
