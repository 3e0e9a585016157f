#include "shapes/mesh.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <map>
#include <numeric>
#include <queue>
#include <sstream>
#include <unordered_map>

#include "common/error.h"

namespace seedsim::shapes {

Eigen::Vector3d TriMesh::bbox_min() const {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY);
  for (const auto& v : vertices) lo = lo.cwiseMin(v);
  return lo;
}

Eigen::Vector3d TriMesh::bbox_max() const {
  Eigen::Vector3d hi = Eigen::Vector3d::Constant(-INFINITY);
  for (const auto& v : vertices) hi = hi.cwiseMax(v);
  return hi;
}

double TriMesh::surface_area() const {
  double a = 0;
  for (const auto& t : triangles) {
    a += 0.5 * (vertices[t[1]] - vertices[t[0]]).cross(vertices[t[2]] - vertices[t[0]]).norm();
  }
  return a;
}

Eigen::Vector3d TriMesh::face_normal(std::size_t f) const {
  const auto& t = triangles[f];
  const Eigen::Vector3d n =
      (vertices[t[1]] - vertices[t[0]]).cross(vertices[t[2]] - vertices[t[0]]);
  const double len = n.norm();
  return len > 0 ? Eigen::Vector3d(n / len) : Eigen::Vector3d::Zero();
}

void TriMesh::transform(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation) {
  for (auto& v : vertices) v = rotation * v + translation;
}

void TriMesh::scale(double factor) {
  for (auto& v : vertices) v *= factor;
}

namespace {

double signed_volume(const TriMesh& m) {
  double v = 0;
  for (const auto& t : m.triangles) {
    v += m.vertices[t[0]].dot(m.vertices[t[1]].cross(m.vertices[t[2]])) / 6.0;
  }
  return v;
}

std::uint64_t edge_key(int a, int b) {
  const auto lo = static_cast<std::uint32_t>(std::min(a, b));
  const auto hi = static_cast<std::uint32_t>(std::max(a, b));
  return (static_cast<std::uint64_t>(lo) << 32) | hi;
}

std::string where_mm(const Eigen::Vector3d& p) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%.4g, %.4g, %.4g) mm", p.x() * 1e3, p.y() * 1e3, p.z() * 1e3);
  return buf;
}

std::string face_text(const TriMesh& m, std::size_t f) {
  const auto& t = m.triangles[f];
  return "face " + std::to_string(f) + " (vertices " + std::to_string(t[0]) + ", " +
         std::to_string(t[1]) + ", " + std::to_string(t[2]) + ")";
}

std::string edge_text(const TriMesh& m, int a, int b) {
  return "edge (" + std::to_string(a) + ", " + std::to_string(b) + ") at " +
         where_mm(0.5 * (m.vertices[static_cast<std::size_t>(a)] +
                         m.vertices[static_cast<std::size_t>(b)]));
}

struct EdgeUse {
  int a, b;                        // as first seen
  std::vector<std::size_t> faces;  // faces using the edge
  int same_direction = 0;          // uses running a->b
};

std::unordered_map<std::uint64_t, EdgeUse> edge_table(const TriMesh& m) {
  std::unordered_map<std::uint64_t, EdgeUse> edges;
  edges.reserve(m.triangles.size() * 2);
  for (std::size_t f = 0; f < m.triangles.size(); ++f) {
    const auto& t = m.triangles[f];
    for (int k = 0; k < 3; ++k) {
      const int a = t[static_cast<std::size_t>(k)];
      const int b = t[static_cast<std::size_t>((k + 1) % 3)];
      if (a == b) continue;
      auto [it, inserted] = edges.try_emplace(edge_key(a, b), EdgeUse{a, b, {}, 0});
      it->second.faces.push_back(f);
      if (it->second.a == a) ++it->second.same_direction;
    }
  }
  return edges;
}

}  // namespace

std::vector<MeshProblem> find_mesh_problems(const TriMesh& m, const ValidationOptions& options) {
  std::vector<MeshProblem> problems;
  if (m.triangles.empty()) {
    problems.push_back({"the mesh has no triangles"});
    return problems;
  }
  for (std::size_t f = 0; f < m.triangles.size(); ++f) {
    for (int i : m.triangles[f]) {
      if (i < 0 || static_cast<std::size_t>(i) >= m.vertices.size()) {
        problems.push_back({face_text(m, f) + " refers to a vertex that does not exist"});
        return problems;
      }
    }
  }
  const double diag = (m.bbox_max() - m.bbox_min()).norm();
  const double min_area = options.degenerate_area_fraction * diag * diag;
  for (std::size_t f = 0; f < m.triangles.size(); ++f) {
    const auto& t = m.triangles[f];
    const double area =
        0.5 *
        (m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]).norm();
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || !(area > min_area)) {
      char buf[64];
      std::snprintf(buf, sizeof buf, " is degenerate (area %.3g mm^2)", area * 1e6);
      problems.push_back({face_text(m, f) + " at " + where_mm(m.vertices[t[0]]) + buf});
    }
  }
  auto edges = edge_table(m);
  // Report in a deterministic order (sorted by key), not hash order.
  std::vector<std::uint64_t> keys;
  keys.reserve(edges.size());
  for (const auto& [k, e] : edges) keys.push_back(k);
  std::sort(keys.begin(), keys.end());
  for (auto k : keys) {
    const auto& e = edges[k];
    if (e.faces.size() == 1) {
      problems.push_back({edge_text(m, e.a, e.b) + " is open: only " + face_text(m, e.faces[0]) +
                          " uses it (the surface has a hole)"});
    }
  }
  for (auto k : keys) {
    const auto& e = edges[k];
    if (e.faces.size() > 2) {
      std::string list;
      for (auto f : e.faces) list += (list.empty() ? "" : ", ") + std::to_string(f);
      problems.push_back({edge_text(m, e.a, e.b) + " is shared by " +
                          std::to_string(e.faces.size()) + " faces (" + list +
                          "): the surface is not manifold"});
    }
  }
  for (auto k : keys) {
    const auto& e = edges[k];
    if (e.faces.size() == 2 && e.same_direction != 1) {
      problems.push_back({edge_text(m, e.a, e.b) + " runs the same way in faces " +
                          std::to_string(e.faces[0]) + " and " + std::to_string(e.faces[1]) +
                          ": orientation is inconsistent (a flipped face)"});
    }
  }
  // Vertex manifoldness: the faces around a vertex must form one fan (no "bow-tie").
  if (problems.empty()) {
    std::vector<std::vector<std::size_t>> around(m.vertices.size());
    for (std::size_t f = 0; f < m.triangles.size(); ++f) {
      for (int i : m.triangles[f]) around[static_cast<std::size_t>(i)].push_back(f);
    }
    for (std::size_t v = 0; v < around.size(); ++v) {
      const auto& fs = around[v];
      if (fs.size() < 2) continue;
      std::vector<std::size_t> parent(fs.size());
      std::iota(parent.begin(), parent.end(), 0);
      auto find = [&](std::size_t x) {
        while (parent[x] != x) x = parent[x] = parent[parent[x]];
        return x;
      };
      for (std::size_t i = 0; i < fs.size(); ++i) {
        for (std::size_t j = i + 1; j < fs.size(); ++j) {
          int shared = 0;
          for (int a : m.triangles[fs[i]]) {
            for (int b : m.triangles[fs[j]]) shared += (a == b) ? 1 : 0;
          }
          if (shared >= 2) parent[find(i)] = find(j);
        }
      }
      std::size_t roots = 0;
      for (std::size_t i = 0; i < fs.size(); ++i) roots += (find(i) == i) ? 1 : 0;
      if (roots > 1) {
        problems.push_back({"vertex " + std::to_string(v) + " at " + where_mm(m.vertices[v]) +
                            " joins " + std::to_string(roots) +
                            " separate fans of faces: the surface is not manifold there"});
      }
    }
  }
  if (problems.empty()) {
    const double vol = signed_volume(m);
    const double scale = diag * diag * diag;
    if (std::abs(vol) <= 1e-12 * scale) {
      problems.push_back({"the mesh encloses zero volume (flat or collapsed surface)"});
    } else if (vol < 0) {
      problems.push_back({"the faces point inward (negative enclosed volume): reverse them"});
    }
  }
  return problems;
}

void validate_mesh(const TriMesh& mesh, const std::filesystem::path& source,
                   const ValidationOptions& options) {
  const auto problems = find_mesh_problems(mesh, options);
  if (problems.empty()) return;
  std::string msg = "mesh refused: " + problems[0].what;
  const std::size_t shown = std::min<std::size_t>(problems.size(), 5);
  for (std::size_t i = 1; i < shown; ++i) msg += "; " + problems[i].what;
  if (problems.size() > shown) {
    msg += "; and " + std::to_string(problems.size() - shown) + " more problems";
  }
  msg +=
      " (--repair merges duplicate vertices, drops degenerate faces and fixes orientation; "
      "it does not fill holes)";
  throw InputError(source, msg);
}

std::string RepairReport::summary() const {
  return "merged " + std::to_string(merged_vertices) + " vertices, removed " +
         std::to_string(removed_degenerate) + " degenerate and " +
         std::to_string(removed_duplicate) + " duplicate faces, flipped " +
         std::to_string(flipped_faces) + " faces";
}

namespace {

// Replaces triangle indices through `remap` and drops unreferenced vertices.
void compact(TriMesh& m, const std::vector<int>& remap) {
  for (auto& t : m.triangles) {
    for (auto& i : t) i = remap[static_cast<std::size_t>(i)];
  }
  std::vector<int> used(m.vertices.size(), -1);
  std::vector<Eigen::Vector3d> kept;
  for (auto& t : m.triangles) {
    for (auto& i : t) {
      auto& u = used[static_cast<std::size_t>(i)];
      if (u < 0) {
        u = static_cast<int>(kept.size());
        kept.push_back(m.vertices[static_cast<std::size_t>(i)]);
      }
      i = u;
    }
  }
  m.vertices = std::move(kept);
}

}  // namespace

std::size_t weld_identical_vertices(TriMesh& m) {
  std::map<std::array<double, 3>, int> first;
  std::vector<int> remap(m.vertices.size());
  std::size_t merged = 0;
  for (std::size_t i = 0; i < m.vertices.size(); ++i) {
    const auto& v = m.vertices[i];
    auto [it, inserted] = first.try_emplace({v.x(), v.y(), v.z()}, static_cast<int>(i));
    remap[i] = it->second;
    if (!inserted) ++merged;
  }
  compact(m, remap);
  return merged;
}

RepairReport repair_mesh(TriMesh& m, double weld_fraction) {
  RepairReport report;
  if (m.vertices.empty()) return report;
  const double tol = weld_fraction * (m.bbox_max() - m.bbox_min()).norm();
  // Weld through a hash grid of cell size tol: a vertex joins the first earlier vertex within
  // tol found in its own or the 26 neighbouring cells.
  std::unordered_map<std::uint64_t, std::vector<int>> grid;
  auto cell = [&](const Eigen::Vector3d& p, int dx, int dy, int dz) {
    const auto q = [&](double x, int d) {
      return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(x / tol)) + d +
                                        (1 << 20)) &
             0x1fffff;
    };
    return (q(p.x(), dx) << 42) | (q(p.y(), dy) << 21) | q(p.z(), dz);
  };
  std::vector<int> remap(m.vertices.size());
  for (std::size_t i = 0; i < m.vertices.size(); ++i) {
    const auto& p = m.vertices[i];
    int found = -1;
    if (tol > 0) {
      for (int dx = -1; dx <= 1 && found < 0; ++dx) {
        for (int dy = -1; dy <= 1 && found < 0; ++dy) {
          for (int dz = -1; dz <= 1 && found < 0; ++dz) {
            auto it = grid.find(cell(p, dx, dy, dz));
            if (it == grid.end()) continue;
            for (int j : it->second) {
              if ((m.vertices[static_cast<std::size_t>(j)] - p).norm() <= tol) {
                found = j;
                break;
              }
            }
          }
        }
      }
    }
    if (found >= 0) {
      remap[i] = found;
      ++report.merged_vertices;
    } else {
      remap[i] = static_cast<int>(i);
      grid[cell(p, 0, 0, 0)].push_back(static_cast<int>(i));
    }
  }
  compact(m, remap);
  // Degenerate and duplicate faces.
  const double diag = (m.bbox_max() - m.bbox_min()).norm();
  std::map<std::array<int, 3>, int> seen;
  std::vector<std::array<int, 3>> kept;
  for (const auto& t : m.triangles) {
    const double area =
        0.5 *
        (m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]).norm();
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || !(area > 1e-14 * diag * diag)) {
      ++report.removed_degenerate;
      continue;
    }
    std::array<int, 3> sorted = t;
    std::sort(sorted.begin(), sorted.end());
    if (!seen.try_emplace(sorted, 1).second) {
      ++report.removed_duplicate;
      continue;
    }
    kept.push_back(t);
  }
  m.triangles = std::move(kept);
  // Consistent orientation per connected piece, breadth-first over manifold edges.
  auto edges = edge_table(m);
  std::vector<int> piece(m.triangles.size(), -1);
  std::vector<char> flipped(m.triangles.size(), 0);
  int pieces = 0;
  for (std::size_t start = 0; start < m.triangles.size(); ++start) {
    if (piece[start] >= 0) continue;
    std::queue<std::size_t> todo;
    todo.push(start);
    piece[start] = pieces;
    std::vector<std::size_t> members;
    while (!todo.empty()) {
      const std::size_t f = todo.front();
      todo.pop();
      members.push_back(f);
      const auto& t = m.triangles[f];
      for (int k = 0; k < 3; ++k) {
        const int a = t[static_cast<std::size_t>(k)];
        const int b = t[static_cast<std::size_t>((k + 1) % 3)];
        const auto& e = edges[edge_key(a, b)];
        if (e.faces.size() != 2) continue;
        const std::size_t g = e.faces[0] == f ? e.faces[1] : e.faces[0];
        if (piece[g] >= 0) continue;
        // f (already final) runs a->b; g must run b->a.
        const auto& u = m.triangles[g];
        bool same = false;
        for (int j = 0; j < 3; ++j) {
          if (u[static_cast<std::size_t>(j)] == a && u[static_cast<std::size_t>((j + 1) % 3)] == b)
            same = true;
        }
        if (same) {
          std::swap(m.triangles[g][1], m.triangles[g][2]);
          flipped[g] ^= 1;
        }
        piece[g] = pieces;
        todo.push(g);
      }
    }
    // Outward: the piece must enclose a positive volume.
    double vol = 0;
    for (auto f : members) {
      const auto& t = m.triangles[f];
      vol += m.vertices[t[0]].dot(m.vertices[t[1]].cross(m.vertices[t[2]]));
    }
    if (vol < 0) {
      for (auto f : members) {
        std::swap(m.triangles[f][1], m.triangles[f][2]);
        flipped[f] ^= 1;
      }
    }
    ++pieces;
  }
  for (char c : flipped) report.flipped_faces += static_cast<std::size_t>(c);
  return report;
}

namespace {

std::ofstream open_out(const std::filesystem::path& path, bool binary) {
  std::ofstream out(path, binary ? std::ios::binary : std::ios::out);
  if (!out) throw InputError(path, "cannot open for writing");
  return out;
}

}  // namespace

void write_stl_binary(const std::filesystem::path& path, const TriMesh& m,
                      const std::string& header) {
  auto out = open_out(path, true);
  char head[80] = {};
  std::copy_n(header.begin(), std::min<std::size_t>(header.size(), 79), head);
  out.write(head, 80);
  const auto n = static_cast<std::uint32_t>(m.triangles.size());
  out.write(reinterpret_cast<const char*>(&n), 4);
  for (std::size_t f = 0; f < m.triangles.size(); ++f) {
    float data[12];
    const Eigen::Vector3d nrm = m.face_normal(f);
    for (int k = 0; k < 3; ++k) data[k] = static_cast<float>(nrm[k]);
    for (int c = 0; c < 3; ++c) {
      const auto& v =
          m.vertices[static_cast<std::size_t>(m.triangles[f][static_cast<std::size_t>(c)])];
      for (int k = 0; k < 3; ++k) data[3 + 3 * c + k] = static_cast<float>(v[k]);
    }
    out.write(reinterpret_cast<const char*>(data), sizeof data);
    const std::uint16_t attr = 0;
    out.write(reinterpret_cast<const char*>(&attr), 2);
  }
}

void write_stl_ascii(const std::filesystem::path& path, const TriMesh& m) {
  auto out = open_out(path, false);
  out.precision(10);
  out << "solid seedsim\n";
  for (std::size_t f = 0; f < m.triangles.size(); ++f) {
    const Eigen::Vector3d n = m.face_normal(f);
    out << "  facet normal " << n.x() << ' ' << n.y() << ' ' << n.z() << "\n    outer loop\n";
    for (int i : m.triangles[f]) {
      const auto& v = m.vertices[static_cast<std::size_t>(i)];
      out << "      vertex " << v.x() << ' ' << v.y() << ' ' << v.z() << '\n';
    }
    out << "    endloop\n  endfacet\n";
  }
  out << "endsolid seedsim\n";
}

void write_obj(const std::filesystem::path& path, const TriMesh& m) {
  auto out = open_out(path, false);
  out.precision(10);
  out << "# written by seedsim\n";
  for (const auto& v : m.vertices) out << "v " << v.x() << ' ' << v.y() << ' ' << v.z() << '\n';
  for (const auto& t : m.triangles) {
    out << "f " << t[0] + 1 << ' ' << t[1] + 1 << ' ' << t[2] + 1 << '\n';
  }
}

void write_ply_ascii(const std::filesystem::path& path, const TriMesh& m) {
  auto out = open_out(path, false);
  out.precision(10);
  out << "ply\nformat ascii 1.0\nelement vertex " << m.vertices.size()
      << "\nproperty float x\nproperty float y\nproperty float z\nelement face "
      << m.triangles.size() << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (const auto& v : m.vertices) out << v.x() << ' ' << v.y() << ' ' << v.z() << '\n';
  for (const auto& t : m.triangles) out << "3 " << t[0] << ' ' << t[1] << ' ' << t[2] << '\n';
}

}  // namespace seedsim::shapes
