#include "calibration/plots.h"

#include <cairo.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>

#include "calibration/stats.h"

namespace seedsim::calibration {

namespace {

struct Rgb {
  double r, g, b;
};

// Viridis, sampled at 7 stops (perceptually uniform, readable in grey and by colour-blind eyes).
Rgb viridis(double t) {
  static const std::array<Rgb, 7> stops = {{{0.267, 0.005, 0.329},
                                            {0.267, 0.230, 0.513},
                                            {0.191, 0.407, 0.556},
                                            {0.128, 0.567, 0.551},
                                            {0.208, 0.718, 0.473},
                                            {0.565, 0.843, 0.262},
                                            {0.993, 0.906, 0.144}}};
  t = std::clamp(t, 0.0, 1.0) * static_cast<double>(stops.size() - 1);
  const auto i = std::min(static_cast<std::size_t>(t), stops.size() - 2);
  const double f = t - static_cast<double>(i);
  return {stops[i].r + f * (stops[i + 1].r - stops[i].r),
          stops[i].g + f * (stops[i + 1].g - stops[i].g),
          stops[i].b + f * (stops[i + 1].b - stops[i].b)};
}

double nice_step(double range, int count) {
  if (!(range > 0.0)) return 1.0;
  const double raw = range / count;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0}) {
    if (m * mag >= raw) return m * mag;
  }
  return 10.0 * mag;
}

std::string fmt(double v, double step) {
  const int decimals = std::clamp(static_cast<int>(-std::floor(std::log10(step) + 1e-9)), 0, 6);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, std::abs(v) < 1e-12 * step ? 0.0 : v);
  return buf;
}

using SurfacePtr = std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)>;
using ContextPtr = std::unique_ptr<cairo_t, decltype(&cairo_destroy)>;

struct Canvas {
  SurfacePtr surface;
  ContextPtr cr;
  Canvas(int w, int h)
      : surface(cairo_image_surface_create(CAIRO_FORMAT_ARGB32, w, h), cairo_surface_destroy),
        cr(cairo_create(surface.get()), cairo_destroy) {
    cairo_set_source_rgb(cr.get(), 1, 1, 1);
    cairo_paint(cr.get());
    cairo_select_font_face(cr.get(), "sans-serif", CAIRO_FONT_SLANT_NORMAL,
                           CAIRO_FONT_WEIGHT_NORMAL);
  }
  void save(const std::filesystem::path& png) {
    cairo_surface_flush(surface.get());
    const cairo_status_t st = cairo_surface_write_to_png(surface.get(), png.string().c_str());
    if (st != CAIRO_STATUS_SUCCESS) {
      throw std::runtime_error(png.string() + ": cannot write PNG (" + cairo_status_to_string(st) +
                               ")");
    }
  }
};

// Text anchored at (x, y): ax, ay in {0, 0.5, 1} pick left/centre/right and top/middle/bottom.
void text(cairo_t* cr, const std::string& s, double x, double y, double size, double ax, double ay,
          bool bold = false, double angle = 0.0) {
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
  cairo_text_extents_t e;
  cairo_text_extents(cr, s.c_str(), &e);
  cairo_save(cr);
  cairo_translate(cr, x, y);
  cairo_rotate(cr, angle);
  cairo_move_to(cr, -e.x_bearing - ax * e.width, -e.y_bearing - ay * e.height);
  cairo_show_text(cr, s.c_str());
  cairo_restore(cr);
}

std::string axis_label(const Factor& f) {
  return f.name + " [" + f.unit + "]";
}

}  // namespace

void plot_pareto(const LinearModelFit& fit, const std::filesystem::path& png, double alpha,
                 const std::string& title) {
  struct Bar {
    std::string term;
    double t;
    double effect;
  };
  std::vector<Bar> bars;
  for (std::size_t j = 1; j < fit.coefficients().size(); ++j) {
    const Coefficient& c = fit.coefficients()[j];
    bars.push_back({c.term, std::abs(c.t), c.estimate});
  }
  std::sort(bars.begin(), bars.end(), [](const Bar& a, const Bar& b) { return a.t > b.t; });
  const double t_crit = t_quantile(1.0 - 0.5 * alpha, fit.residual_df());

  const int bar_h = 30;
  // The left margin fits the longest term label.
  double label_w = 60.0;
  {
    Canvas probe(10, 10);
    cairo_set_font_size(probe.cr.get(), 14);
    for (const Bar& b : bars) {
      cairo_text_extents_t e;
      cairo_text_extents(probe.cr.get(), b.term.c_str(), &e);
      label_w = std::max(label_w, e.x_advance);
    }
  }
  const int left = static_cast<int>(label_w) + 30, right = 70, top = 80, bottom = 70;
  const int width = std::max(900, left + 600);
  const int height = top + bottom + bar_h * static_cast<int>(std::max<std::size_t>(bars.size(), 1));
  Canvas cv(width, height);
  cairo_t* cr = cv.cr.get();
  cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
  const double plot_w = width - left - right;
  double tmax = t_crit;
  for (const Bar& b : bars) {
    if (std::isfinite(b.t)) tmax = std::max(tmax, b.t);
  }
  const double step = nice_step(tmax * 1.05, 6);
  const double xmax = std::ceil(tmax * 1.05 / step) * step;
  auto xpix = [&](double v) { return left + plot_w * v / xmax; };

  text(cr, title.empty() ? "Pareto chart of standardised effects: " + fit.response_name() : title,
       width / 2.0, 22, 18, 0.5, 0.0, true);
  // Grid and ticks.
  cairo_set_line_width(cr, 1.0);
  for (double v = 0.0; v <= xmax + 1e-9 * xmax; v += step) {
    cairo_set_source_rgb(cr, 0.88, 0.88, 0.88);
    cairo_move_to(cr, xpix(v), top);
    cairo_line_to(cr, xpix(v), height - bottom);
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.15, 0.15, 0.15);
    text(cr, fmt(v, step), xpix(v), height - bottom + 8, 13, 0.5, 0.0);
  }
  text(cr, "standardised effect |t| = |coefficient / standard error|", left + plot_w / 2,
       height - bottom + 32, 14, 0.5, 0.0);
  for (std::size_t i = 0; i < bars.size(); ++i) {
    const double y = top + bar_h * static_cast<double>(i);
    const bool sig = bars[i].t > t_crit;
    if (sig) {
      cairo_set_source_rgb(cr, 0.13, 0.40, 0.67);
    } else {
      cairo_set_source_rgb(cr, 0.65, 0.76, 0.87);
    }
    const double w = xpix(std::min(bars[i].t, xmax)) - left;
    cairo_rectangle(cr, left, y + 4, w, bar_h - 8);
    cairo_fill(cr);
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    text(cr, bars[i].term, left - 10, y + bar_h / 2.0, 14, 1.0, 0.5);
    char buf[48];
    std::snprintf(buf, sizeof buf, "%.2f (%s)", bars[i].t, bars[i].effect >= 0 ? "+" : "-");
    text(cr, buf, left + w + 6, y + bar_h / 2.0, 12, 0.0, 0.5);
  }
  // Critical value.
  cairo_set_source_rgb(cr, 0.80, 0.10, 0.10);
  cairo_set_line_width(cr, 2.0);
  const double dash[] = {8.0, 5.0};
  cairo_set_dash(cr, dash, 2, 0);
  cairo_move_to(cr, xpix(t_crit), top - 6);
  cairo_line_to(cr, xpix(t_crit), height - bottom);
  cairo_stroke(cr);
  cairo_set_dash(cr, nullptr, 0, 0);
  char buf[96];
  std::snprintf(buf, sizeof buf, "t(%.3g, %g df) = %.3f", 1.0 - 0.5 * alpha, fit.residual_df(),
                t_crit);
  text(cr, buf, xpix(t_crit) + 6, top - 10, 13, 0.0, 1.0);
  cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
  cairo_set_line_width(cr, 1.0);
  cairo_move_to(cr, left, top);
  cairo_line_to(cr, left, height - bottom);
  cairo_stroke(cr);
  cv.save(png);
}

void plot_contour(const LinearModelFit& fit, const std::filesystem::path& png,
                  const ContourOptions& o) {
  const auto k = static_cast<Eigen::Index>(fit.factors().size());
  if (o.x_factor >= fit.factors().size() || o.y_factor >= fit.factors().size() ||
      o.x_factor == o.y_factor) {
    throw std::invalid_argument("contour: x and y must be two different factors of the design");
  }
  Eigen::VectorXd base = o.hold.size() == k ? o.hold : Eigen::VectorXd::Zero(k);
  const auto xf = static_cast<Eigen::Index>(o.x_factor);
  const auto yf = static_cast<Eigen::Index>(o.y_factor);
  const double lim = fit.coded_limit();
  // Plot over the user's range; for a circumscribed design that is +-1 coded, for the axial
  // points beyond it widen to the largest coded distance used.
  double cmax = lim;
  for (Eigen::Index i = 0; i < fit.coded_points().rows(); ++i) {
    cmax =
        std::max({cmax, std::abs(fit.coded_points()(i, xf)), std::abs(fit.coded_points()(i, yf))});
  }
  const double x0 = fit.to_actual(o.x_factor, -cmax), x1 = fit.to_actual(o.x_factor, cmax);
  const double y0 = fit.to_actual(o.y_factor, -cmax), y1 = fit.to_actual(o.y_factor, cmax);

  const int W = o.width, H = o.height;
  const int left = 100, right = 150, top = 60, bottom = 80;
  const int pw = W - left - right, ph = H - top - bottom;
  auto eval = [&](double ax, double ay) {
    Eigen::VectorXd x = base;
    x(xf) = fit.to_coded(o.x_factor, ax);
    x(yf) = fit.to_coded(o.y_factor, ay);
    return fit.predict_coded(x);
  };
  // Sample grid for levels and contour lines.
  const int n = 161;
  Eigen::MatrixXd z(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      z(i, j) = eval(x0 + (x1 - x0) * i / (n - 1.0), y0 + (y1 - y0) * j / (n - 1.0));
    }
  }
  const double zmin = z.minCoeff(), zmax = z.maxCoeff();
  const double step = nice_step(zmax - zmin, 10);
  const double lev0 = std::floor(zmin / step) * step;
  const double lev1 = std::ceil(zmax / step) * step;

  Canvas cv(W, H);
  cairo_t* cr = cv.cr.get();
  // Filled bands, pixel by pixel.
  {
    SurfacePtr img(cairo_image_surface_create(CAIRO_FORMAT_RGB24, pw, ph), cairo_surface_destroy);
    cairo_surface_flush(img.get());
    unsigned char* data = cairo_image_surface_get_data(img.get());
    const int stride = cairo_image_surface_get_stride(img.get());
    for (int py = 0; py < ph; ++py) {
      for (int px = 0; px < pw; ++px) {
        const double v = eval(x0 + (x1 - x0) * (px + 0.5) / pw, y1 - (y1 - y0) * (py + 0.5) / ph);
        const double band = std::floor((v - lev0) / step);
        const double nb = std::max(1.0, (lev1 - lev0) / step - 1.0);
        const Rgb c = viridis(band / nb);
        auto* p = reinterpret_cast<std::uint32_t*>(data + py * stride) + px;
        *p = (static_cast<std::uint32_t>(c.r * 255) << 16) |
             (static_cast<std::uint32_t>(c.g * 255) << 8) | static_cast<std::uint32_t>(c.b * 255);
      }
    }
    cairo_surface_mark_dirty(img.get());
    cairo_set_source_surface(cr, img.get(), left, top);
    cairo_paint(cr);
  }
  auto px_of = [&](double ax) { return left + pw * (ax - x0) / (x1 - x0); };
  auto py_of = [&](double ay) { return top + ph * (y1 - ay) / (y1 - y0); };
  // Marching squares: one segment per cell edge pair crossing the level.
  auto draw_level = [&](double level) {
    for (int i = 0; i + 1 < n; ++i) {
      for (int j = 0; j + 1 < n; ++j) {
        const double v[4] = {z(i, j), z(i + 1, j), z(i + 1, j + 1), z(i, j + 1)};
        const double gx[4] = {0, 1, 1, 0}, gy[4] = {0, 0, 1, 1};
        std::vector<std::pair<double, double>> pts;
        for (int e = 0; e < 4; ++e) {
          const int a = e, b = (e + 1) % 4;
          if ((v[a] < level) != (v[b] < level)) {
            const double t = (level - v[a]) / (v[b] - v[a]);
            const double cx = i + gx[a] + t * (gx[b] - gx[a]);
            const double cy = j + gy[a] + t * (gy[b] - gy[a]);
            pts.emplace_back(px_of(x0 + (x1 - x0) * cx / (n - 1.0)),
                             py_of(y0 + (y1 - y0) * cy / (n - 1.0)));
          }
        }
        for (std::size_t s = 0; s + 1 < pts.size(); s += 2) {
          cairo_move_to(cr, pts[s].first, pts[s].second);
          cairo_line_to(cr, pts[s + 1].first, pts[s + 1].second);
        }
      }
    }
    cairo_stroke(cr);
  };
  cairo_set_source_rgba(cr, 0, 0, 0, 0.45);
  cairo_set_line_width(cr, 0.8);
  for (double lv = lev0 + step; lv < lev1 - 0.5 * step; lv += step) draw_level(lv);
  if (o.target) {
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_set_line_width(cr, 4.5);
    draw_level(*o.target);
    cairo_set_source_rgb(cr, 0.85, 0.1, 0.1);
    cairo_set_line_width(cr, 2.5);
    draw_level(*o.target);
  }
  // Design limits (the user's ranges) when the plotted square is wider.
  if (cmax > lim + 1e-9) {
    cairo_set_source_rgba(cr, 1, 1, 1, 0.8);
    const double dash[] = {6.0, 4.0};
    cairo_set_dash(cr, dash, 2, 0);
    cairo_set_line_width(cr, 1.2);
    const double ax0 = fit.to_actual(o.x_factor, -lim), ax1 = fit.to_actual(o.x_factor, lim);
    const double ay0 = fit.to_actual(o.y_factor, -lim), ay1 = fit.to_actual(o.y_factor, lim);
    cairo_rectangle(cr, px_of(ax0), py_of(ay1), px_of(ax1) - px_of(ax0), py_of(ay0) - py_of(ay1));
    cairo_stroke(cr);
    cairo_set_dash(cr, nullptr, 0, 0);
  }
  // Design points projected onto the plane.
  for (Eigen::Index i = 0; i < fit.coded_points().rows(); ++i) {
    const double ax = fit.to_actual(o.x_factor, fit.coded_points()(i, xf));
    const double ay = fit.to_actual(o.y_factor, fit.coded_points()(i, yf));
    cairo_arc(cr, px_of(ax), py_of(ay), 4.5, 0, 2 * M_PI);
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_fill_preserve(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_line_width(cr, 1.2);
    cairo_stroke(cr);
  }
  if (o.selected && o.selected->size() == k) {
    const double ax = fit.to_actual(o.x_factor, (*o.selected)(xf));
    const double ay = fit.to_actual(o.y_factor, (*o.selected)(yf));
    cairo_set_source_rgb(cr, 0.85, 0.1, 0.1);
    cairo_set_line_width(cr, 3);
    cairo_move_to(cr, px_of(ax) - 8, py_of(ay) - 8);
    cairo_line_to(cr, px_of(ax) + 8, py_of(ay) + 8);
    cairo_move_to(cr, px_of(ax) - 8, py_of(ay) + 8);
    cairo_line_to(cr, px_of(ax) + 8, py_of(ay) - 8);
    cairo_stroke(cr);
  }
  // Frame, ticks, labels.
  cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
  cairo_set_line_width(cr, 1.2);
  cairo_rectangle(cr, left, top, pw, ph);
  cairo_stroke(cr);
  const double sx = nice_step(x1 - x0, 6), sy = nice_step(y1 - y0, 6);
  for (double v = std::ceil(x0 / sx) * sx; v <= x1 + 1e-9 * sx; v += sx) {
    cairo_move_to(cr, px_of(v), top + ph);
    cairo_line_to(cr, px_of(v), top + ph + 6);
    cairo_stroke(cr);
    text(cr, fmt(v, sx), px_of(v), top + ph + 10, 13, 0.5, 0.0);
  }
  for (double v = std::ceil(y0 / sy) * sy; v <= y1 + 1e-9 * sy; v += sy) {
    cairo_move_to(cr, left - 6, py_of(v));
    cairo_line_to(cr, left, py_of(v));
    cairo_stroke(cr);
    text(cr, fmt(v, sy), left - 10, py_of(v), 13, 1.0, 0.5);
  }
  text(cr, axis_label(fit.factors()[o.x_factor]), left + pw / 2.0, H - 35, 15, 0.5, 0.0);
  text(cr, axis_label(fit.factors()[o.y_factor]), 28, top + ph / 2.0, 15, 0.5, 0.5, false,
       -M_PI / 2);
  std::string title = o.title;
  if (title.empty()) {
    title = fit.response_name() + " over " + fit.factors()[o.x_factor].name + " and " +
            fit.factors()[o.y_factor].name;
  }
  text(cr, title, W / 2.0, 18, 17, 0.5, 0.0, true);
  // The held factors, so a reader knows which slice this is.
  std::string held;
  for (std::size_t f : fit.model_factors()) {
    if (f == o.x_factor || f == o.y_factor) continue;
    char buf[96];
    std::snprintf(buf, sizeof buf, "%s%s = %.4g", held.empty() ? "held: " : ", ",
                  fit.factors()[f].name.c_str(),
                  fit.to_actual(f, base(static_cast<Eigen::Index>(f))));
    held += buf;
  }
  if (o.target) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%sred line: target %.4g", held.empty() ? "" : "; ", *o.target);
    held += buf;
  }
  if (!held.empty()) text(cr, held, W / 2.0, 42, 13, 0.5, 0.0);
  // Colour bar.
  const double cb_x = left + pw + 30, cb_w = 22;
  const int bands = std::max(1, static_cast<int>(std::lround((lev1 - lev0) / step)));
  for (int b = 0; b < bands; ++b) {
    const Rgb c = viridis(bands > 1 ? b / (bands - 1.0) : 0.0);
    cairo_set_source_rgb(cr, c.r, c.g, c.b);
    const double yb = top + ph - ph * (b + 1.0) / bands;
    cairo_rectangle(cr, cb_x, yb, cb_w, ph / static_cast<double>(bands) + 0.5);
    cairo_fill(cr);
  }
  cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
  cairo_rectangle(cr, cb_x, top, cb_w, ph);
  cairo_stroke(cr);
  const int label_every = bands > 12 ? 2 : 1;
  for (int b = 0; b <= bands; b += label_every) {
    text(cr, fmt(lev0 + b * step, step), cb_x + cb_w + 6,
         top + ph - ph * b / static_cast<double>(bands), 12, 0.0, 0.5);
  }
  text(cr, fit.response_name(), cb_x + cb_w / 2, top - 10, 13, 0.5, 1.0);
  cv.save(png);
}

}  // namespace seedsim::calibration
