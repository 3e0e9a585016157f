#include "shapes/render.h"

#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numbers>
#include <unordered_map>

#include "common/error.h"

namespace seedsim::shapes {

namespace {

struct View {
  int u, v, w;  // body axes drawn right, up, and the viewing axis
  const char* title;
};

}  // namespace

void render_clump_png(const std::filesystem::path& png, const TriMesh& mesh, const Clump& clump) {
  constexpr int kPanel = 420, kHeader = 70, kMargin = 30;
  const View views[3] = {{0, 1, 2, "front (x right, y up)"},
                         {2, 1, 0, "side (z right, y up)"},
                         {0, 2, 1, "top (x right, z up)"}};
  Eigen::Vector3d lo = mesh.bbox_min(), hi = mesh.bbox_max();
  for (const auto& s : clump.spheres) {
    lo = lo.cwiseMin(s.center - Eigen::Vector3d::Constant(s.radius));
    hi = hi.cwiseMax(s.center + Eigen::Vector3d::Constant(s.radius));
  }
  const Eigen::Vector3d mid = 0.5 * (lo + hi);
  const double scale = (kPanel - 2.0 * kMargin) / (hi - lo).maxCoeff();  // px per metre
  cairo_surface_t* surface =
      cairo_image_surface_create(CAIRO_FORMAT_ARGB32, 3 * kPanel, kPanel + kHeader);
  cairo_t* cr = cairo_create(surface);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);

  // Edge adjacency, for the contour (silhouette) edges of each view.
  std::unordered_map<std::uint64_t, std::array<int, 2>> edge_faces;
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    const auto& t = mesh.triangles[f];
    for (int k = 0; k < 3; ++k) {
      const int a = t[static_cast<std::size_t>(k)], b = t[static_cast<std::size_t>((k + 1) % 3)];
      const std::uint64_t key =
          (static_cast<std::uint64_t>(static_cast<std::uint32_t>(std::min(a, b))) << 32) |
          static_cast<std::uint32_t>(std::max(a, b));
      auto [it, inserted] =
          edge_faces.try_emplace(key, std::array<int, 2>{static_cast<int>(f), -1});
      if (!inserted) it->second[1] = static_cast<int>(f);
    }
  }
  std::vector<Eigen::Vector3d> normals(mesh.triangles.size());
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) normals[f] = mesh.face_normal(f);

  for (int p = 0; p < 3; ++p) {
    const View& vw = views[p];
    const double ox = p * kPanel + 0.5 * kPanel, oy = kHeader + 0.5 * kPanel;
    auto px = [&](const Eigen::Vector3d& x) {
      return std::array<double, 2>{ox + scale * (x[vw.u] - mid[vw.u]),
                                   oy - scale * (x[vw.v] - mid[vw.v])};
    };
    // Silhouette: every projected triangle, each wound the same way, filled as one path
    // (non-zero rule = their union; opposite windings would cancel).
    cairo_new_path(cr);
    for (const auto& t : mesh.triangles) {
      auto a = px(mesh.vertices[static_cast<std::size_t>(t[0])]);
      auto b = px(mesh.vertices[static_cast<std::size_t>(t[1])]);
      auto c = px(mesh.vertices[static_cast<std::size_t>(t[2])]);
      const double area = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
      if (area < 0) std::swap(b, c);
      cairo_move_to(cr, a[0], a[1]);
      cairo_line_to(cr, b[0], b[1]);
      cairo_line_to(cr, c[0], c[1]);
      cairo_close_path(cr);
    }
    cairo_set_fill_rule(cr, CAIRO_FILL_RULE_WINDING);
    cairo_set_source_rgb(cr, 0.86, 0.86, 0.84);
    cairo_fill(cr);
    // Spheres: translucent discs with outlines.
    for (const auto& s : clump.spheres) {
      const auto c = px(s.center);
      cairo_new_path(cr);
      cairo_arc(cr, c[0], c[1], scale * s.radius, 0, 2 * std::numbers::pi);
      cairo_set_source_rgba(cr, 0.15, 0.35, 0.85, 0.18);
      cairo_fill_preserve(cr);
      cairo_set_source_rgba(cr, 0.1, 0.25, 0.7, 0.8);
      cairo_set_line_width(cr, 1.0);
      cairo_stroke(cr);
    }
    // Mesh outline on top: edges between a face turned towards and one turned away.
    cairo_new_path(cr);
    for (const auto& [key, faces] : edge_faces) {
      if (faces[1] < 0) continue;
      const double n0 = normals[static_cast<std::size_t>(faces[0])][vw.w];
      const double n1 = normals[static_cast<std::size_t>(faces[1])][vw.w];
      if (n0 * n1 > 0) continue;
      const auto a = px(mesh.vertices[static_cast<std::size_t>(key >> 32)]);
      const auto b = px(mesh.vertices[static_cast<std::size_t>(key & 0xffffffffULL)]);
      cairo_move_to(cr, a[0], a[1]);
      cairo_line_to(cr, b[0], b[1]);
    }
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    cairo_set_line_width(cr, 1.6);
    cairo_stroke(cr);
    // Panel title and a 1 mm scale bar.
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, 13);
    cairo_move_to(cr, p * kPanel + 10, kHeader + 18);
    cairo_show_text(cr, vw.title);
    const double bar = scale * 1e-3;
    cairo_move_to(cr, p * kPanel + 10, kHeader + kPanel - 12);
    cairo_line_to(cr, p * kPanel + 10 + bar, kHeader + kPanel - 12);
    cairo_set_line_width(cr, 3);
    cairo_stroke(cr);
    cairo_move_to(cr, p * kPanel + 14 + bar, kHeader + kPanel - 8);
    cairo_show_text(cr, "1 mm");
  }
  const Fidelity& f = clump.fidelity;
  char line1[256], line2[256];
  std::snprintf(line1, sizeof line1, "%s: %d spheres (%s), mass %.4g g, density %.4g kg/m^3",
                clump.name.c_str(), f.sphere_count, clump.method.c_str(), clump.mass * 1e3,
                clump.density);
  std::snprintf(line2, sizeof line2,
                "union volume %+.2f %%, surface deviation mean %.3f mm max %.3f mm, bbox error "
                "%.3f mm, max protrusion %.3f mm",
                100 * f.volume_error, f.mean_surface_deviation * 1e3, f.max_surface_deviation * 1e3,
                f.max_bbox_error() * 1e3, f.max_protrusion * 1e3);
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_font_size(cr, 16);
  cairo_move_to(cr, 10, 26);
  cairo_show_text(cr, line1);
  cairo_set_font_size(cr, 13);
  cairo_move_to(cr, 10, 50);
  cairo_show_text(cr, line2);
  cairo_destroy(cr);
  const cairo_status_t status = cairo_surface_write_to_png(surface, png.string().c_str());
  cairo_surface_destroy(surface);
  if (status != CAIRO_STATUS_SUCCESS) {
    throw InputError(png, std::string("cannot write PNG: ") + cairo_status_to_string(status));
  }
}

}  // namespace seedsim::shapes
