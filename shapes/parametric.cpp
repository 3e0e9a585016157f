#include "shapes/parametric.h"

#include <cmath>
#include <functional>
#include <numbers>

namespace seedsim::shapes {

namespace {

constexpr double kPi = std::numbers::pi;

// A closed surface from a map of latitude eta in [-pi/2, pi/2] and longitude omega in
// [0, 2 pi): interior rings plus one vertex at each pole. `surface` must give a point
// counter-clockwise in omega seen from +y for the faces to point outward.
TriMesh lat_long(const std::function<Eigen::Vector3d(double, double)>& surface, int rings,
                 int segments) {
  TriMesh m;
  m.vertices.push_back(surface(-kPi / 2, 0));  // south pole, index 0
  for (int i = 1; i < rings; ++i) {
    const double eta = -kPi / 2 + kPi * i / rings;
    for (int j = 0; j < segments; ++j) m.vertices.push_back(surface(eta, 2 * kPi * j / segments));
  }
  m.vertices.push_back(surface(kPi / 2, 0));  // north pole
  const int north = static_cast<int>(m.vertices.size()) - 1;
  auto at = [&](int ring, int j) { return 1 + (ring - 1) * segments + (j % segments); };
  for (int j = 0; j < segments; ++j) m.triangles.push_back({0, at(1, j + 1), at(1, j)});
  for (int i = 1; i < rings - 1; ++i) {
    for (int j = 0; j < segments; ++j) {
      m.triangles.push_back({at(i, j), at(i, j + 1), at(i + 1, j + 1)});
      m.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i + 1, j)});
    }
  }
  for (int j = 0; j < segments; ++j) {
    m.triangles.push_back({at(rings - 1, j), at(rings - 1, j + 1), north});
  }
  return m;
}

// Signed power, as in Barr's superquadrics (Barr 1981, IEEE CG&A 1(1)): sgn(x) |x|^e.
double spow(double x, double e) {
  return std::copysign(std::pow(std::abs(x), e), x);
}

double volume_of(const TriMesh& m) {
  double v = 0;
  for (const auto& t : m.triangles) {
    v += m.vertices[static_cast<std::size_t>(t[0])].dot(
        m.vertices[static_cast<std::size_t>(t[1])].cross(
            m.vertices[static_cast<std::size_t>(t[2])]));
  }
  return v / 6;
}

void orient_outward(TriMesh& m) {
  if (volume_of(m) < 0) {
    for (auto& t : m.triangles) std::swap(t[1], t[2]);
  }
}

}  // namespace

TriMesh make_ellipsoid(double a, double b, double c, int rings, int segments) {
  // Longitude measured from +x towards -z so that faces point outward with y the pole axis.
  TriMesh m = lat_long(
      [&](double eta, double omega) {
        return Eigen::Vector3d(a * std::cos(eta) * std::cos(omega), b * std::sin(eta),
                               c * std::cos(eta) * std::sin(omega));
      },
      rings, segments);
  orient_outward(m);
  return m;
}

TriMesh make_sphere(double radius, int rings, int segments) {
  return make_ellipsoid(radius, radius, radius, rings, segments);
}

TriMesh make_box(const Eigen::Vector3d& size) {
  TriMesh m;
  const Eigen::Vector3d h = 0.5 * size;
  for (int i = 0; i < 8; ++i) {
    m.vertices.emplace_back((i & 1) ? h.x() : -h.x(), (i & 2) ? h.y() : -h.y(),
                            (i & 4) ? h.z() : -h.z());
  }
  // Two triangles per face, outward (checked by orient_outward below only for safety).
  const int faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : faces) {
    m.triangles.push_back({f[0], f[1], f[2]});
    m.triangles.push_back({f[0], f[2], f[3]});
  }
  orient_outward(m);
  return m;
}

TriMesh make_tetrahedron(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                         const Eigen::Vector3d& p2, const Eigen::Vector3d& p3) {
  TriMesh m;
  m.vertices = {p0, p1, p2, p3};
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}};
  orient_outward(m);
  return m;
}

TriMesh make_regular_tetrahedron(double edge) {
  // Corners of a regular tetrahedron as alternate cube corners, edge sqrt(2) * s.
  const double s = edge / std::sqrt(2.0) / 2.0;
  return make_tetrahedron({s, s, s}, {s, -s, -s}, {-s, s, -s}, {-s, -s, s});
}

TriMesh make_cylinder(double radius, double length, int segments) {
  TriMesh m;
  const double h = 0.5 * length;
  m.vertices.emplace_back(0, 0, -h);
  m.vertices.emplace_back(0, 0, h);
  for (int j = 0; j < segments; ++j) {
    const double w = 2 * kPi * j / segments;
    m.vertices.emplace_back(radius * std::cos(w), radius * std::sin(w), -h);
    m.vertices.emplace_back(radius * std::cos(w), radius * std::sin(w), h);
  }
  auto lo = [&](int j) { return 2 + 2 * (j % segments); };
  auto hi = [&](int j) { return 3 + 2 * (j % segments); };
  for (int j = 0; j < segments; ++j) {
    m.triangles.push_back({0, lo(j + 1), lo(j)});
    m.triangles.push_back({1, hi(j), hi(j + 1)});
    m.triangles.push_back({lo(j), lo(j + 1), hi(j + 1)});
    m.triangles.push_back({lo(j), hi(j + 1), hi(j)});
  }
  orient_outward(m);
  return m;
}

std::string to_string(SeedShape shape) {
  switch (shape) {
    case SeedShape::horse_tooth:
      return "horse_tooth";
    case SeedShape::truncated_pyramid:
      return "truncated_pyramid";
    case SeedShape::ellipsoid_cone:
      return "ellipsoid_cone";
    case SeedShape::spheroid:
      return "spheroid";
  }
  return "?";
}

std::vector<SeedShape> all_seed_shapes() {
  return {SeedShape::horse_tooth, SeedShape::truncated_pyramid, SeedShape::ellipsoid_cone,
          SeedShape::spheroid};
}

void fit_to_box(TriMesh& m, const Eigen::Vector3d& size) {
  const Eigen::Vector3d lo = m.bbox_min(), hi = m.bbox_max();
  const Eigen::Vector3d mid = 0.5 * (lo + hi);
  const Eigen::Vector3d factor = size.cwiseQuotient(hi - lo);
  for (auto& v : m.vertices) v = (v - mid).cwiseProduct(factor);
}

TriMesh make_seed(SeedShape shape, const SeedSize& size, int rings, int segments) {
  const Eigen::Vector3d box(size.width, size.height, size.thickness);
  TriMesh m;
  switch (shape) {
    case SeedShape::spheroid:
      // The paper's "spheroid" with the three measured dimensions is a triaxial ellipsoid.
      m = make_ellipsoid(0.5 * box.x(), 0.5 * box.y(), 0.5 * box.z(), rings, segments);
      break;
    case SeedShape::ellipsoid_cone: {
      // Crown: half-ellipsoid (superquadric exponent 1) over 40 % of the height; tip: elliptic
      // cone (exponent 2 makes the meridian straight) over the remaining 60 %.
      constexpr double crown = 0.4, tip = 0.6;
      m = lat_long(
          [&](double eta, double omega) {
            const double e = eta >= 0 ? 1.0 : 2.0;
            const double rho = spow(std::cos(eta), e);
            const double y =
                eta >= 0 ? crown * spow(std::sin(eta), e) : tip * spow(std::sin(eta), e);
            return Eigen::Vector3d(rho * std::cos(omega), y, rho * std::sin(omega));
          },
          rings, segments);
      break;
    }
    case SeedShape::horse_tooth: {
      // Dent corn: a wedge, wide and thick at the crown, thinning to a rounded tip, with a
      // dented crown. Barr superquadric with a boxy crown (exponent 0.35), a rounder tip (0.9)
      // and a rounded-rectangle cross-section (0.6); linear taper from crown to tip (width and
      // thickness to 25 %); the crown is depressed by D (1 - rho^2)^2, rho the in-plane radius
      // fraction, which keeps the crown a single-valued height field (no fold). The taper was
      // chosen so that 0.31 g gives 1410 kg/m^3, inside the true density of maize kernels
      // (1370-1450 kg/m^3); with 45 %/40 % the kernel was as full as the ellipsoid (1221).
      constexpr double e_crown = 0.35, e_tip = 0.9, e_section = 0.6;
      constexpr double taper_w = 0.25, taper_t = 0.25, dent = 0.06;
      m = lat_long(
          [&](double eta, double omega) {
            const double e = eta >= 0 ? e_crown : e_tip;
            const double rho = spow(std::cos(eta), e);
            double y = spow(std::sin(eta), e);
            const double t = 0.5 * (y + 1);  // 0 at the tip, 1 at the crown
            if (eta > 0) y -= dent * std::pow(1 - rho * rho, 2);
            const double sx = taper_w + (1 - taper_w) * t;
            const double sz = taper_t + (1 - taper_t) * t;
            return Eigen::Vector3d(sx * rho * spow(std::cos(omega), e_section), y,
                                   sz * rho * spow(std::sin(omega), e_section));
          },
          rings, segments);
      break;
    }
    case SeedShape::truncated_pyramid: {
      // Frustum of a triangular pyramid: the crown is the large triangle (base along x, apex
      // towards +z), the tip the same triangle scaled by 0.5 about its centroid.
      constexpr double top_scale = 0.5;
      const double w = 0.5 * box.x(), t = box.z(), h = 0.5 * box.y();
      const Eigen::Vector3d c(0, 0, -t / 2 + t / 3);  // triangle centroid in x-z
      const std::array<Eigen::Vector3d, 3> tri = {Eigen::Vector3d(-w, 0, -t / 2),
                                                  Eigen::Vector3d(w, 0, -t / 2),
                                                  Eigen::Vector3d(0, 0, t / 2)};
      for (const auto& p : tri) m.vertices.push_back(p + Eigen::Vector3d(0, h, 0));
      for (const auto& p : tri) {
        m.vertices.push_back(c + top_scale * (p - c) + Eigen::Vector3d(0, -h, 0));
      }
      m.triangles = {{0, 1, 2}, {3, 5, 4}, {0, 3, 4}, {0, 4, 1},
                     {1, 4, 5}, {1, 5, 2}, {2, 5, 3}, {2, 3, 0}};
      break;
    }
  }
  orient_outward(m);
  fit_to_box(m, box);
  return m;
}

}  // namespace seedsim::shapes
