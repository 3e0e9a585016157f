#pragma once
// Closed triangle meshes: the in-memory form every shapes routine works on, the checks a mesh
// must pass before its volume or a clump is computed from it, and the repairs we dare to do.
//
// Why validate at all: the divergence-theorem mass properties (mass_properties.h) and the
// inside/outside test of the clump fitter are only meaningful for a closed, manifold,
// consistently and outwardly oriented surface. A scan with a hole gives a plausible-looking but
// wrong volume, so such a mesh is refused with the edge or face that is at fault.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

namespace seedsim::shapes {

struct TriMesh {
  std::vector<Eigen::Vector3d> vertices;      ///< m (after reading with a unit)
  std::vector<std::array<int, 3>> triangles;  ///< indices into vertices, counter-clockwise
                                              ///< seen from outside (outward normal)
  Eigen::Vector3d bbox_min() const;
  Eigen::Vector3d bbox_max() const;
  double surface_area() const;
  Eigen::Vector3d face_normal(std::size_t f) const;  ///< unit; zero for a degenerate face
  void transform(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation);
  void scale(double factor);
};

/// One thing wrong with a mesh, with where it is (face index, or edge as two vertex indices).
struct MeshProblem {
  std::string what;
};

struct ValidationOptions {
  /// A triangle whose area is below this fraction of (bbox diagonal)^2 is degenerate.
  double degenerate_area_fraction = 1e-14;
};

/// Every problem found, in a fixed order: degenerate faces, open (boundary) edges, non-manifold
/// edges, inconsistently oriented edges, then inward orientation or zero volume. Empty if fine.
std::vector<MeshProblem> find_mesh_problems(const TriMesh& mesh,
                                            const ValidationOptions& options = {});

/// Throws seedsim::InputError naming `source` and the first problems (at most 5 listed, with
/// the count of the rest) if find_mesh_problems is not empty.
void validate_mesh(const TriMesh& mesh, const std::filesystem::path& source,
                   const ValidationOptions& options = {});

struct RepairReport {
  std::size_t merged_vertices = 0;     ///< vertices welded into another within tolerance
  std::size_t removed_degenerate = 0;  ///< zero-area or repeated-index faces removed
  std::size_t removed_duplicate = 0;   ///< faces listed twice removed
  std::size_t flipped_faces = 0;       ///< faces reversed for a consistent outward orientation
  std::string summary() const;
};

/// Welds vertices that share exactly the same coordinates (STL stores every triangle with its
/// own three corners, so this is part of reading, not a repair). Returns the number merged.
std::size_t weld_identical_vertices(TriMesh& mesh);

/// The repairs that cannot change the shape: weld vertices closer than `weld_fraction` of the
/// bbox diagonal, drop degenerate and duplicated faces, make the orientation consistent across
/// each connected piece (breadth-first over shared edges) and outward (positive volume). A hole
/// is not filled: that would invent geometry.
RepairReport repair_mesh(TriMesh& mesh, double weld_fraction = 1e-7);

/// Writers used by make_meshes and the tests (coordinates written as stored, no unit change).
void write_stl_binary(const std::filesystem::path& path, const TriMesh& mesh,
                      const std::string& header = "seedsim");
void write_stl_ascii(const std::filesystem::path& path, const TriMesh& mesh);
void write_obj(const std::filesystem::path& path, const TriMesh& mesh);
void write_ply_ascii(const std::filesystem::path& path, const TriMesh& mesh);

}  // namespace seedsim::shapes
