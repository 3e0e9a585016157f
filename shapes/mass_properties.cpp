#include "shapes/mass_properties.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>

namespace seedsim::shapes {

void volume_moments(const TriMesh& mesh, const Eigen::Vector3d& origin, double& volume,
                    Eigen::Vector3d& first, Eigen::Matrix3d& second) {
  Eigen::Matrix3d canonical;
  canonical << 2, 1, 1, 1, 2, 1, 1, 1, 2;
  canonical /= 120.0;
  volume = 0;
  first.setZero();
  second.setZero();
  for (const auto& t : mesh.triangles) {
    Eigen::Matrix3d a;
    a.col(0) = mesh.vertices[static_cast<std::size_t>(t[0])] - origin;
    a.col(1) = mesh.vertices[static_cast<std::size_t>(t[1])] - origin;
    a.col(2) = mesh.vertices[static_cast<std::size_t>(t[2])] - origin;
    const double det = a.determinant();  // 6 x signed tetrahedron volume
    volume += det / 6.0;
    first += det / 24.0 * (a.col(0) + a.col(1) + a.col(2));  // volume x tetra centroid
    second += det * a * canonical * a.transpose();
  }
}

Eigen::Matrix3d closest_proper_frame(const Eigen::Matrix3d& axes, Eigen::Vector3d& moments) {
  std::array<int, 3> perm = {0, 1, 2};
  Eigen::Matrix3d best = Eigen::Matrix3d::Identity();
  Eigen::Vector3d best_m = moments;
  double best_trace = -10;
  do {
    for (int s = 0; s < 8; ++s) {
      Eigen::Matrix3d r;
      for (int k = 0; k < 3; ++k) {
        const double sign = ((s >> k) & 1) ? -1.0 : 1.0;
        r.row(k) = sign * axes.col(perm[static_cast<std::size_t>(k)]).transpose();
      }
      if (r.determinant() < 0) continue;
      // Prefer the larger trace; on a tie (a symmetric body) keep the first found, which is
      // deterministic because the loop order is.
      if (r.trace() > best_trace + 1e-12) {
        best_trace = r.trace();
        best = r;
        for (int k = 0; k < 3; ++k) best_m[k] = moments[perm[static_cast<std::size_t>(k)]];
      }
    }
  } while (std::next_permutation(perm.begin(), perm.end()));
  moments = best_m;
  return best;
}

MassProperties compute_mass_properties(const TriMesh& mesh) {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  for (const auto& v : mesh.vertices) origin += v;
  if (!mesh.vertices.empty()) origin /= static_cast<double>(mesh.vertices.size());
  double volume = 0;
  Eigen::Vector3d first;
  Eigen::Matrix3d second;
  volume_moments(mesh, origin, volume, first, second);
  MassProperties mp;
  mp.volume = volume;
  const Eigen::Vector3d c_rel = first / volume;
  mp.centroid = origin + c_rel;
  // Parallel-axis shift of the covariance to the centroid, then I = tr(C) 1 - C.
  const Eigen::Matrix3d cov = second - volume * c_rel * c_rel.transpose();
  mp.inertia_unit_density = cov.trace() * Eigen::Matrix3d::Identity() - cov;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(mp.inertia_unit_density);
  Eigen::Vector3d moments = eig.eigenvalues();
  mp.rotation_mesh_to_body = closest_proper_frame(eig.eigenvectors(), moments);
  mp.principal_unit_density = moments;
  return mp;
}

}  // namespace seedsim::shapes
