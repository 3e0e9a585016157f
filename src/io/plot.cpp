#include "io/plot.h"

#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <stdexcept>

#include "common/error.h"

namespace seedsim::io {

namespace {

constexpr double kPi = 3.14159265358979323846;

// Tableau 10: distinguishable, and readable by most colour-blind viewers.
constexpr double kPalette[][3] = {
    {0.122, 0.467, 0.706}, {1.000, 0.498, 0.055}, {0.173, 0.627, 0.173}, {0.839, 0.153, 0.157},
    {0.580, 0.404, 0.741}, {0.549, 0.337, 0.294}, {0.890, 0.467, 0.761}, {0.498, 0.498, 0.498},
    {0.737, 0.741, 0.133}, {0.090, 0.745, 0.812}};

struct Axis {
  double lo = 0, hi = 1;  // in data units (log10 of them on a log axis)
  bool log = false;
  double to_axis(double v) const { return log ? std::log10(v) : v; }
  bool usable(double v) const { return std::isfinite(v) && (!log || v > 0); }
};

// Data range of one coordinate over all series, padded; a flat range is widened.
Axis make_axis(const PlotSpec& spec, bool x, bool log, std::optional<std::pair<double, double>> r) {
  Axis a;
  a.log = log;
  if (r) {
    a.lo = a.to_axis(r->first);
    a.hi = a.to_axis(r->second);
  } else {
    double lo = std::numeric_limits<double>::infinity();
    double hi = -lo;
    for (const auto& s : spec.series)
      for (std::size_t i = 0; i < s.x.size(); ++i) {
        const double v = x ? s.x[i] : s.y[i];
        const double other = x ? s.y[i] : s.x[i];
        if (!a.usable(v) || !std::isfinite(other)) continue;
        lo = std::min(lo, a.to_axis(v));
        hi = std::max(hi, a.to_axis(v));
      }
    if (!std::isfinite(lo)) {
      lo = 0;
      hi = 1;
    }
    const double pad = (hi - lo) * 0.05;
    a.lo = lo - pad;
    a.hi = hi + pad;
  }
  if (!(a.hi > a.lo)) {  // flat or inverted: centre a unit-ish window on the value
    const double c = 0.5 * (a.lo + a.hi);
    const double w = a.log ? 0.5 : std::max(std::abs(c) * 0.1, 1e-12);
    a.lo = c - w;
    a.hi = c + w;
  }
  return a;
}

std::string tick_label(double v, double step) {
  char buffer[64];
  if (v == 0 || std::abs(v) < step * 1e-9) return "0";
  const double mag = std::abs(v);
  if (mag >= 1e5 || mag < 1e-3) {
    std::snprintf(buffer, sizeof buffer, "%.3g", v);
  } else {
    const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
    std::snprintf(buffer, sizeof buffer, "%.*f", decimals, v);
  }
  return buffer;
}

std::string decade_label(double exponent) {
  const int e = static_cast<int>(std::lround(exponent));
  if (e >= -2 && e <= 3) {
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%g", std::pow(10.0, e));
    return buffer;
  }
  return "1e" + std::to_string(e);
}

struct Tick {
  double at;  // axis units
  std::string label;
};

std::vector<Tick> ticks_for(const Axis& a) {
  std::vector<Tick> out;
  if (a.log && a.hi - a.lo >= 1.0) {
    const double span = a.hi - a.lo;
    const double every = std::max(1.0, std::ceil(span / 8));  // at most ~8 decades labelled
    for (double e = std::ceil(a.lo - 1e-9); e <= a.hi + 1e-9; e += every)
      out.push_back({e, decade_label(e)});
    return out;
  }
  if (a.log) {  // less than a decade: nice ticks in data units
    for (const double v : nice_ticks(std::pow(10.0, a.lo), std::pow(10.0, a.hi)))
      if (v > 0) {
        const auto t = nice_ticks(std::pow(10.0, a.lo), std::pow(10.0, a.hi));
        out.push_back({std::log10(v), tick_label(v, t.size() > 1 ? t[1] - t[0] : v)});
      }
    return out;
  }
  const auto t = nice_ticks(a.lo, a.hi);
  const double step = t.size() > 1 ? t[1] - t[0] : 1.0;
  for (const double v : t) out.push_back({v, tick_label(v, step)});
  return out;
}

struct Box {
  double x0, y0, x1, y1;  // pixels, y down
};

class Painter {
 public:
  explicit Painter(cairo_t* cr) : cr_(cr) {
    cairo_select_font_face(cr_, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  }
  void font(double size, bool bold = false) {
    cairo_select_font_face(cr_, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL,
                           bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr_, size);
  }
  double text_width(const std::string& s) {
    cairo_text_extents_t e;
    cairo_text_extents(cr_, s.c_str(), &e);
    return e.x_advance;
  }
  // Draws text anchored at (x, y): ax, ay in {0, 0.5, 1} = left/centre/right, top/middle/bottom.
  void text(const std::string& s, double x, double y, double ax, double ay, double angle = 0) {
    cairo_font_extents_t fe;
    cairo_font_extents(cr_, &fe);
    const double w = text_width(s);
    const double h = fe.ascent * 0.8;  // cap height, roughly: centres digits visually
    cairo_save(cr_);
    cairo_translate(cr_, x, y);
    cairo_rotate(cr_, angle);
    cairo_move_to(cr_, -ax * w, (1 - ay) * h);
    cairo_show_text(cr_, s.c_str());
    cairo_restore(cr_);
  }
  cairo_t* cr() { return cr_; }

 private:
  cairo_t* cr_;
};

void draw_plot(cairo_t* cr, const PlotSpec& spec, double width, double height) {
  for (const auto& s : spec.series)
    if (s.x.size() != s.y.size())
      throw std::invalid_argument("plot '" + spec.title + "': series '" + s.label + "' has " +
                                  std::to_string(s.x.size()) + " x and " +
                                  std::to_string(s.y.size()) + " y values");
  const double u = std::min(width / 1000.0, height / 700.0) * 1.0;  // scale of fonts and lines
  const double f_title = 22 * std::max(u, 0.6);
  const double f_label = 17 * std::max(u, 0.6);
  const double f_tick = 14 * std::max(u, 0.6);
  Painter p(cr);

  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_rectangle(cr, 0, 0, width, height);
  cairo_fill(cr);

  const Axis ax = make_axis(spec, true, spec.log_x, spec.x_range);
  const Axis ay = make_axis(spec, false, spec.log_y, spec.y_range);
  const auto xt = ticks_for(ax);
  const auto yt = ticks_for(ay);

  p.font(f_tick);
  double y_tick_width = 0;
  for (const auto& t : yt) y_tick_width = std::max(y_tick_width, p.text_width(t.label));
  const double margin = 14 * u + 6;
  const Box b{margin + (spec.y_label.empty() ? 0 : f_label * 1.6) + y_tick_width + 10 * u,
              margin + (spec.title.empty() ? 0 : f_title * 1.8), width - margin - 16 * u,
              height - margin - f_tick * 1.8 - (spec.x_label.empty() ? 0 : f_label * 1.8)};
  auto px = [&](double v) { return b.x0 + (v - ax.lo) / (ax.hi - ax.lo) * (b.x1 - b.x0); };
  auto py = [&](double v) { return b.y1 - (v - ay.lo) / (ay.hi - ay.lo) * (b.y1 - b.y0); };

  // Bands (phases) behind the grid: alternating pale greys, a highlighted one in pale red.
  for (std::size_t k = 0; k < spec.bands.size(); ++k) {
    const Band& band = spec.bands[k];
    if (!ax.usable(band.lo) || !ax.usable(band.hi)) continue;
    const double x0 = std::clamp(px(ax.to_axis(std::min(band.lo, band.hi))), b.x0, b.x1);
    const double x1 = std::clamp(px(ax.to_axis(std::max(band.lo, band.hi))), b.x0, b.x1);
    if (band.highlight)
      cairo_set_source_rgb(cr, 1.0, 0.85, 0.85);
    else if (k % 2 == 0)
      cairo_set_source_rgb(cr, 0.93, 0.95, 0.98);
    else
      cairo_set_source_rgb(cr, 0.97, 0.96, 0.92);
    cairo_rectangle(cr, x0, b.y0, x1 - x0, b.y1 - b.y0);
    cairo_fill(cr);
    cairo_set_source_rgb(cr, 0.35, 0.35, 0.35);
    p.font(f_tick * 0.85);
    if (!band.label.empty() && x1 - x0 > p.text_width(band.label) * 0.5)
      p.text(band.label, 0.5 * (x0 + x1), b.y0 + 4 * u + (k % 2) * f_tick, 0.5, 0);
  }
  p.font(f_tick);

  // Grid and ticks.
  cairo_set_line_width(cr, std::max(1.0, u));
  for (const auto& t : xt) {
    const double x = std::round(px(t.at)) + 0.5;
    if (x < b.x0 - 1.5 || x > b.x1 + 1.5) continue;
    cairo_set_source_rgb(cr, 0.9, 0.9, 0.9);
    cairo_move_to(cr, x, b.y0);
    cairo_line_to(cr, x, b.y1);
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.15, 0.15, 0.15);
    cairo_move_to(cr, x, b.y1);
    cairo_line_to(cr, x, b.y1 + 6 * u);
    cairo_stroke(cr);
    p.text(t.label, x, b.y1 + 9 * u, 0.5, 0);
  }
  for (const auto& t : yt) {
    const double y = std::round(py(t.at)) + 0.5;
    if (y < b.y0 - 1.5 || y > b.y1 + 1.5) continue;
    cairo_set_source_rgb(cr, 0.9, 0.9, 0.9);
    cairo_move_to(cr, b.x0, y);
    cairo_line_to(cr, b.x1, y);
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.15, 0.15, 0.15);
    cairo_move_to(cr, b.x0 - 6 * u, y);
    cairo_line_to(cr, b.x0, y);
    cairo_stroke(cr);
    p.text(t.label, b.x0 - 9 * u, y, 1, 0.5);
  }

  // Series, clipped to the plot box.
  cairo_save(cr);
  cairo_rectangle(cr, b.x0, b.y0, b.x1 - b.x0, b.y1 - b.y0);
  cairo_clip(cr);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  for (std::size_t k = 0; k < spec.series.size(); ++k) {
    const Series& s = spec.series[k];
    const double* c = kPalette[k % std::size(kPalette)];
    cairo_set_source_rgb(cr, c[0], c[1], c[2]);
    const bool line = s.style != Series::Style::Points;
    const bool points = s.style != Series::Style::Line;
    if (line) {
      cairo_set_line_width(cr, 2.2 * std::max(u, 0.6));
      bool pen_down = false;
      for (std::size_t i = 0; i < s.x.size(); ++i) {
        if (!ax.usable(s.x[i]) || !ay.usable(s.y[i])) {
          pen_down = false;
          continue;
        }
        const double x = px(ax.to_axis(s.x[i]));
        const double y = py(ay.to_axis(s.y[i]));
        if (pen_down)
          cairo_line_to(cr, x, y);
        else
          cairo_move_to(cr, x, y);
        pen_down = true;
      }
      cairo_stroke(cr);
    }
    if (points) {
      const double r = 4 * std::max(u, 0.6);
      for (std::size_t i = 0; i < s.x.size(); ++i) {
        if (!ax.usable(s.x[i]) || !ay.usable(s.y[i])) continue;
        cairo_new_sub_path(cr);
        cairo_arc(cr, px(ax.to_axis(s.x[i])), py(ay.to_axis(s.y[i])), r, 0, 2 * kPi);
      }
      cairo_fill(cr);
    }
  }
  cairo_restore(cr);

  // Frame.
  cairo_set_source_rgb(cr, 0.15, 0.15, 0.15);
  cairo_set_line_width(cr, std::max(1.0, 1.2 * u));
  cairo_rectangle(cr, std::round(b.x0) + 0.5, std::round(b.y0) + 0.5, std::round(b.x1 - b.x0),
                  std::round(b.y1 - b.y0));
  cairo_stroke(cr);

  // Title and axis labels.
  if (!spec.title.empty()) {
    p.font(f_title, true);
    p.text(spec.title, 0.5 * (b.x0 + b.x1), margin + f_title * 0.5, 0.5, 0.5);
  }
  p.font(f_label);
  if (!spec.x_label.empty())
    p.text(spec.x_label, 0.5 * (b.x0 + b.x1), height - margin - f_label * 0.4, 0.5, 1);
  if (!spec.y_label.empty())
    p.text(spec.y_label, margin + f_label * 0.5, 0.5 * (b.y0 + b.y1), 0.5, 0.5, -kPi / 2);

  // Legend, top right inside the box, on white so it stays readable over data.
  std::vector<std::size_t> shown;
  for (std::size_t k = 0; k < spec.series.size(); ++k)
    if (!spec.series[k].label.empty()) shown.push_back(k);
  if (!shown.empty()) {
    p.font(f_tick);
    double text_w = 0;
    for (const std::size_t k : shown) text_w = std::max(text_w, p.text_width(spec.series[k].label));
    const double row = f_tick * 1.5;
    const double sample = 28 * u;
    const double pad = 8 * u;
    const double w = pad * 3 + sample + text_w;
    const double h = pad * 2 + row * static_cast<double>(shown.size());
    // The inside corner that hides the fewest data points (top right on a tie).
    double x0 = b.x1 - w - 10 * u;
    double y0 = b.y0 + 10 * u;
    std::size_t fewest = std::numeric_limits<std::size_t>::max();
    for (const auto& [cx, cy] :
         {std::pair{b.x1 - w - 10 * u, b.y0 + 10 * u}, std::pair{b.x0 + 10 * u, b.y0 + 10 * u},
          std::pair{b.x1 - w - 10 * u, b.y1 - h - 10 * u},
          std::pair{b.x0 + 10 * u, b.y1 - h - 10 * u}}) {
      std::size_t hidden = 0;
      for (const auto& s : spec.series)
        for (std::size_t i = 0; i < s.x.size(); ++i) {
          if (!ax.usable(s.x[i]) || !ay.usable(s.y[i])) continue;
          const double x = px(ax.to_axis(s.x[i]));
          const double y = py(ay.to_axis(s.y[i]));
          hidden += x >= cx - 5 && x <= cx + w + 5 && y >= cy - 5 && y <= cy + h + 5;
        }
      if (hidden < fewest) {
        fewest = hidden;
        x0 = cx;
        y0 = cy;
      }
    }
    cairo_set_source_rgba(cr, 1, 1, 1, 0.9);
    cairo_rectangle(cr, x0, y0, w, h);
    cairo_fill_preserve(cr);
    cairo_set_source_rgb(cr, 0.7, 0.7, 0.7);
    cairo_set_line_width(cr, 1);
    cairo_stroke(cr);
    for (std::size_t i = 0; i < shown.size(); ++i) {
      const Series& s = spec.series[shown[i]];
      const double* c = kPalette[shown[i] % std::size(kPalette)];
      const double y = y0 + pad + row * (static_cast<double>(i) + 0.5);
      cairo_set_source_rgb(cr, c[0], c[1], c[2]);
      if (s.style != Series::Style::Points) {
        cairo_set_line_width(cr, 2.2 * std::max(u, 0.6));
        cairo_move_to(cr, x0 + pad, y);
        cairo_line_to(cr, x0 + pad + sample, y);
        cairo_stroke(cr);
      }
      if (s.style != Series::Style::Line) {
        cairo_arc(cr, x0 + pad + sample / 2, y, 4 * std::max(u, 0.6), 0, 2 * kPi);
        cairo_fill(cr);
      }
      cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
      p.text(s.label, x0 + pad * 2 + sample, y, 0, 0.5);
    }
  }
}

using Surface = std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)>;
using Context = std::unique_ptr<cairo_t, decltype(&cairo_destroy)>;

void save(cairo_surface_t* surface, const std::filesystem::path& path) {
  cairo_surface_flush(surface);
  const cairo_status_t status = cairo_surface_write_to_png(surface, path.c_str());
  if (status != CAIRO_STATUS_SUCCESS)
    throw InputError(path, std::string("cannot write the PNG file (cairo: ") +
                               cairo_status_to_string(status) + ")");
}

}  // namespace

std::vector<double> nice_ticks(double lo, double hi, int target) {
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi) || target < 1) return {lo};
  // The step among 1, 2, 5, 10 x 10^k whose tick count is closest to the target.
  const double raw = (hi - lo) / target;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  double best = std::numeric_limits<double>::infinity();
  for (const double m : {1.0, 2.0, 5.0, 10.0}) {
    const double miss = std::abs((hi - lo) / (m * mag) - target);
    if (miss < best - 1e-9) {
      best = miss;
      step = m * mag;
    }
  }
  std::vector<double> out;
  const double first = std::ceil(lo / step - 1e-9);
  for (double k = first; k * step <= hi + step * 1e-9; k += 1) {
    double v = k * step;
    if (std::abs(v) < step * 1e-9) v = 0;  // no "-0" or 1e-17 at zero
    out.push_back(v);
  }
  return out;
}

void write_plot_png(const std::filesystem::path& path, const PlotSpec& spec) {
  write_plots_png(path, {spec}, 1);
}

void write_plots_png(const std::filesystem::path& path, const std::vector<PlotSpec>& specs,
                     int columns) {
  if (specs.empty()) throw std::invalid_argument(path.string() + ": no plots to write");
  if (columns < 1) throw std::invalid_argument(path.string() + ": columns must be >= 1");
  const int w = specs[0].width;
  const int h = specs[0].height;
  if (w <= 0 || h <= 0 || w > 20000 || h > 20000)
    throw std::invalid_argument(path.string() + ": plot size must be 1..20000 px");
  const int cols = std::min<int>(columns, static_cast<int>(specs.size()));
  const int rows = (static_cast<int>(specs.size()) + cols - 1) / cols;
  Surface surface(cairo_image_surface_create(CAIRO_FORMAT_RGB24, w * cols, h * rows),
                  cairo_surface_destroy);
  if (cairo_surface_status(surface.get()) != CAIRO_STATUS_SUCCESS)
    throw std::runtime_error(path.string() + ": cannot create a " + std::to_string(w * cols) +
                             " x " + std::to_string(h * rows) + " image");
  Context cr(cairo_create(surface.get()), cairo_destroy);
  cairo_set_source_rgb(cr.get(), 1, 1, 1);
  cairo_paint(cr.get());
  for (std::size_t i = 0; i < specs.size(); ++i) {
    cairo_save(cr.get());
    cairo_translate(cr.get(), static_cast<double>(static_cast<int>(i) % cols * w),
                    static_cast<double>(static_cast<int>(i) / cols * h));
    cairo_rectangle(cr.get(), 0, 0, w, h);
    cairo_clip(cr.get());
    draw_plot(cr.get(), specs[i], w, h);
    cairo_restore(cr.get());
  }
  save(surface.get(), path);
}

}  // namespace seedsim::io
