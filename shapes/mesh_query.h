#pragma once
// Nearest-point and signed-distance queries on a closed mesh: an axis-aligned bounding-volume
// hierarchy over the triangles (median split on the longest axis), Ericson's closest point on
// a triangle ("Real-Time Collision Detection", 2005, sect. 5.1.5), and the sign from the
// angle-weighted pseudo-normal of the nearest feature (face, edge or vertex), which is exact
// for a closed manifold (Baerentzen & Aanaes 2005, IEEE TVCG 11(3)).
#include <Eigen/Core>
#include <vector>

#include "shapes/mesh.h"

namespace seedsim::shapes {

class MeshQuery {
 public:
  explicit MeshQuery(const TriMesh& mesh);

  struct Closest {
    Eigen::Vector3d point;   ///< nearest point of the surface
    double distance = 0;     ///< signed: positive inside the solid, negative outside (m)
    Eigen::Vector3d normal;  ///< outward pseudo-normal of the nearest feature
  };
  Closest closest(const Eigen::Vector3d& p) const;
  double signed_distance(const Eigen::Vector3d& p) const { return closest(p).distance; }
  bool inside(const Eigen::Vector3d& p) const { return closest(p).distance > 0; }
  const TriMesh& mesh() const { return mesh_; }

 private:
  struct Node {
    Eigen::Vector3d lo, hi;
    int left = -1, right = -1;  // children; -1 for a leaf
    int first = 0, count = 0;   // leaf range in order_
  };
  int build(int first, int count);

  const TriMesh& mesh_;
  std::vector<Node> nodes_;
  std::vector<int> order_;
  std::vector<Eigen::Vector3d> centroids_;
  std::vector<Eigen::Vector3d> face_normals_;
  std::vector<Eigen::Vector3d> vertex_normals_;
  std::vector<std::array<Eigen::Vector3d, 3>> edge_normals_;  // per face, edge k = (k, k+1)
};

}  // namespace seedsim::shapes
