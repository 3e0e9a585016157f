#include "shapes/mesh_query.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_map>

namespace seedsim::shapes {

namespace {

enum class Feature { face, edge0, edge1, edge2, vertex0, vertex1, vertex2 };

// Ericson 2005, sect. 5.1.5: closest point on triangle abc to p, with the Voronoi region.
Eigen::Vector3d closest_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                    const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                                    Feature& feature) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) {
    feature = Feature::vertex0;
    return a;
  }
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) {
    feature = Feature::vertex1;
    return b;
  }
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    feature = Feature::edge0;
    return a + d1 / (d1 - d3) * ab;
  }
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) {
    feature = Feature::vertex2;
    return c;
  }
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    feature = Feature::edge2;  // edge (c, a)
    return a + d2 / (d2 - d6) * ac;
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    feature = Feature::edge1;
    return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  }
  const double denom = 1.0 / (va + vb + vc);
  feature = Feature::face;
  return a + ab * (vb * denom) + ac * (vc * denom);
}

double box_distance2(const Eigen::Vector3d& p, const Eigen::Vector3d& lo,
                     const Eigen::Vector3d& hi) {
  const Eigen::Vector3d d = (lo - p).cwiseMax(Eigen::Vector3d::Zero()).cwiseMax(p - hi);
  return d.squaredNorm();
}

}  // namespace

MeshQuery::MeshQuery(const TriMesh& mesh) : mesh_(mesh) {
  const std::size_t nf = mesh.triangles.size();
  centroids_.resize(nf);
  face_normals_.resize(nf);
  order_.resize(nf);
  vertex_normals_.assign(mesh.vertices.size(), Eigen::Vector3d::Zero());
  edge_normals_.resize(nf);
  std::unordered_map<std::uint64_t, Eigen::Vector3d> edge_sum;
  auto key = [](int a, int b) {
    return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(std::min(a, b))) << 32) |
           static_cast<std::uint32_t>(std::max(a, b));
  };
  for (std::size_t f = 0; f < nf; ++f) {
    const auto& t = mesh.triangles[f];
    const Eigen::Vector3d& a = mesh.vertices[static_cast<std::size_t>(t[0])];
    const Eigen::Vector3d& b = mesh.vertices[static_cast<std::size_t>(t[1])];
    const Eigen::Vector3d& c = mesh.vertices[static_cast<std::size_t>(t[2])];
    centroids_[f] = (a + b + c) / 3.0;
    face_normals_[f] = mesh.face_normal(f);
    order_[f] = static_cast<int>(f);
    // Angle-weighted vertex pseudo-normal (Baerentzen & Aanaes 2005, eq. 3).
    const std::array<const Eigen::Vector3d*, 3> v = {&a, &b, &c};
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d e1 =
          (*v[static_cast<std::size_t>((k + 1) % 3)] - *v[static_cast<std::size_t>(k)])
              .normalized();
      const Eigen::Vector3d e2 =
          (*v[static_cast<std::size_t>((k + 2) % 3)] - *v[static_cast<std::size_t>(k)])
              .normalized();
      const double angle = std::acos(std::clamp(e1.dot(e2), -1.0, 1.0));
      vertex_normals_[static_cast<std::size_t>(t[static_cast<std::size_t>(k)])] +=
          angle * face_normals_[f];
      // try_emplace with an explicit zero: Eigen's default constructor leaves values unset.
      edge_sum
          .try_emplace(
              key(t[static_cast<std::size_t>(k)], t[static_cast<std::size_t>((k + 1) % 3)]),
              Eigen::Vector3d::Zero())
          .first->second += face_normals_[f];
    }
  }
  for (std::size_t f = 0; f < nf; ++f) {
    const auto& t = mesh.triangles[f];
    for (int k = 0; k < 3; ++k) {
      edge_normals_[f][static_cast<std::size_t>(k)] =
          edge_sum[key(t[static_cast<std::size_t>(k)], t[static_cast<std::size_t>((k + 1) % 3)])];
    }
  }
  nodes_.reserve(2 * nf / 2 + 1);
  if (nf > 0) build(0, static_cast<int>(nf));
}

int MeshQuery::build(int first, int count) {
  Node node;
  node.lo = Eigen::Vector3d::Constant(INFINITY);
  node.hi = Eigen::Vector3d::Constant(-INFINITY);
  Eigen::Vector3d clo = node.lo, chi = node.hi;
  for (int i = first; i < first + count; ++i) {
    const auto& t = mesh_.triangles[static_cast<std::size_t>(order_[static_cast<std::size_t>(i)])];
    for (int v : t) {
      node.lo = node.lo.cwiseMin(mesh_.vertices[static_cast<std::size_t>(v)]);
      node.hi = node.hi.cwiseMax(mesh_.vertices[static_cast<std::size_t>(v)]);
    }
    const auto& c = centroids_[static_cast<std::size_t>(order_[static_cast<std::size_t>(i)])];
    clo = clo.cwiseMin(c);
    chi = chi.cwiseMax(c);
  }
  const int index = static_cast<int>(nodes_.size());
  nodes_.push_back(node);
  if (count <= 4) {
    nodes_[static_cast<std::size_t>(index)].first = first;
    nodes_[static_cast<std::size_t>(index)].count = count;
    return index;
  }
  int axis = 0;
  (chi - clo).maxCoeff(&axis);
  const int mid = first + count / 2;
  std::nth_element(order_.begin() + first, order_.begin() + mid, order_.begin() + first + count,
                   [&](int x, int y) {
                     return centroids_[static_cast<std::size_t>(x)][axis] <
                            centroids_[static_cast<std::size_t>(y)][axis];
                   });
  const int left = build(first, mid - first);
  const int right = build(mid, first + count - mid);
  nodes_[static_cast<std::size_t>(index)].left = left;
  nodes_[static_cast<std::size_t>(index)].right = right;
  return index;
}

MeshQuery::Closest MeshQuery::closest(const Eigen::Vector3d& p) const {
  double best2 = INFINITY;
  Eigen::Vector3d best_point = p;
  Eigen::Vector3d best_normal = Eigen::Vector3d::UnitZ();
  int stack[128];
  int top = 0;
  if (!nodes_.empty()) stack[top++] = 0;
  while (top > 0) {
    const Node& node = nodes_[static_cast<std::size_t>(stack[--top])];
    if (box_distance2(p, node.lo, node.hi) >= best2) continue;
    if (node.left < 0) {
      for (int i = node.first; i < node.first + node.count; ++i) {
        const auto f = static_cast<std::size_t>(order_[static_cast<std::size_t>(i)]);
        const auto& t = mesh_.triangles[f];
        Feature feature;
        const Eigen::Vector3d q =
            closest_on_triangle(p, mesh_.vertices[static_cast<std::size_t>(t[0])],
                                mesh_.vertices[static_cast<std::size_t>(t[1])],
                                mesh_.vertices[static_cast<std::size_t>(t[2])], feature);
        const double d2 = (q - p).squaredNorm();
        if (d2 < best2) {
          best2 = d2;
          best_point = q;
          switch (feature) {
            case Feature::face:
              best_normal = face_normals_[f];
              break;
            case Feature::edge0:
              best_normal = edge_normals_[f][0];
              break;
            case Feature::edge1:
              best_normal = edge_normals_[f][1];
              break;
            case Feature::edge2:
              best_normal = edge_normals_[f][2];
              break;
            case Feature::vertex0:
              best_normal = vertex_normals_[static_cast<std::size_t>(t[0])];
              break;
            case Feature::vertex1:
              best_normal = vertex_normals_[static_cast<std::size_t>(t[1])];
              break;
            case Feature::vertex2:
              best_normal = vertex_normals_[static_cast<std::size_t>(t[2])];
              break;
          }
        }
      }
    } else {
      // Visit the nearer child first so the bound tightens early.
      const Node& l = nodes_[static_cast<std::size_t>(node.left)];
      const Node& r = nodes_[static_cast<std::size_t>(node.right)];
      const double dl = box_distance2(p, l.lo, l.hi), dr = box_distance2(p, r.lo, r.hi);
      if (dl < dr) {
        stack[top++] = node.right;
        stack[top++] = node.left;
      } else {
        stack[top++] = node.left;
        stack[top++] = node.right;
      }
    }
  }
  Closest c;
  c.point = best_point;
  const double dist = std::sqrt(best2);
  c.normal = best_normal.normalized();
  c.distance = (p - best_point).dot(best_normal) > 0 ? -dist : dist;
  return c;
}

}  // namespace seedsim::shapes
