#pragma once
// Volume, centre of mass and inertia tensor of the solid bounded by a closed triangle mesh.
//
// Method: the solid is the signed sum of the tetrahedra (o, a, b, c) over the faces, o a
// reference point (divergence theorem, as in Mirtich 1996, "Fast and accurate computation of
// polyhedral mass properties", J. Graphics Tools 1(2)). For each tetrahedron the second-moment
// (covariance) matrix is det(A) A C' A^T with A = [a-o b-o c-o] and the canonical covariance
// C' = (1/120) [[2,1,1],[1,2,1],[1,1,2]] (Tonon 2004, J. Math. Stat. 1(1); Blow & Binstock 2004).
// Exact for the polyhedron; the reference point is the vertex mean, to keep round-off small.
//
// The clump's body uses these figures, not a sum over its spheres: overlapping spheres would
// count their shared volume twice.
#include <Eigen/Core>

#include "shapes/mesh.h"

namespace seedsim::shapes {

struct MassProperties {
  double volume = 0;                     ///< m^3
  Eigen::Vector3d centroid;              ///< m, mesh frame (= centre of mass, uniform)
  Eigen::Matrix3d inertia_unit_density;  ///< m^5, about the centroid, mesh frame
  /// Principal moments per unit density (m^5), in the order of the body axes below.
  Eigen::Vector3d principal_unit_density;
  /// Rows are the principal axes in mesh coordinates: body = R (mesh - centroid). Among the
  /// 24 proper orderings/sign choices of the eigenvectors we take the one closest to the
  /// identity (largest trace), so a mesh modelled along its axes keeps them (x stays x).
  Eigen::Matrix3d rotation_mesh_to_body;
};

MassProperties compute_mass_properties(const TriMesh& mesh);

/// Second moments of volume about the origin, int x x^T dV (m^5), and volume, first moment;
/// exposed for tests.
void volume_moments(const TriMesh& mesh, const Eigen::Vector3d& origin, double& volume,
                    Eigen::Vector3d& first, Eigen::Matrix3d& second);

/// Turns principal axes from an eigen-solver into the closest-to-identity proper rotation.
/// `axes` columns are unit eigenvectors; `moments` is reordered to match. Returns R (rows =
/// axes).
Eigen::Matrix3d closest_proper_frame(const Eigen::Matrix3d& axes, Eigen::Vector3d& moments);

}  // namespace seedsim::shapes
