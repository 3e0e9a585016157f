#include "repose_measure.h"

#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
#include <numeric>
#include <stdexcept>

#include "common/error.h"

namespace seedsim::repose {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kDeg = 180.0 / M_PI;

struct SurfaceDeleter {
  void operator()(cairo_surface_t* s) const { cairo_surface_destroy(s); }
};
struct ContextDeleter {
  void operator()(cairo_t* c) const { cairo_destroy(c); }
};
using SurfacePtr = std::unique_ptr<cairo_surface_t, SurfaceDeleter>;
using ContextPtr = std::unique_ptr<cairo_t, ContextDeleter>;

std::uint8_t to_byte(double v) {
  return static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0, 1.0) * 255.0));
}

/// Copies a grey image into an RGB24 surface.
SurfacePtr to_surface(const GreyImage& img) {
  SurfacePtr s(cairo_image_surface_create(CAIRO_FORMAT_RGB24, img.width, img.height));
  if (cairo_surface_status(s.get()) != CAIRO_STATUS_SUCCESS)
    throw std::invalid_argument("cannot create a cairo surface of this size");
  cairo_surface_flush(s.get());
  unsigned char* data = cairo_image_surface_get_data(s.get());
  const int stride = cairo_image_surface_get_stride(s.get());
  for (int r = 0; r < img.height; ++r) {
    auto* row = reinterpret_cast<std::uint32_t*>(data + static_cast<std::ptrdiff_t>(r) * stride);
    for (int c = 0; c < img.width; ++c) {
      const std::uint32_t g = to_byte(img.at(c, r));
      row[c] = (0xFFu << 24) | (g << 16) | (g << 8) | g;
    }
  }
  cairo_surface_mark_dirty(s.get());
  return s;
}

/// Luminance of a cairo image surface (ARGB32/RGB24 premultiplied, or A8).
GreyImage from_surface(cairo_surface_t* s) {
  cairo_surface_flush(s);
  const int w = cairo_image_surface_get_width(s), h = cairo_image_surface_get_height(s);
  const int stride = cairo_image_surface_get_stride(s);
  const cairo_format_t fmt = cairo_image_surface_get_format(s);
  const unsigned char* data = cairo_image_surface_get_data(s);
  GreyImage img(w, h);
  for (int r = 0; r < h; ++r) {
    const unsigned char* row = data + static_cast<std::ptrdiff_t>(r) * stride;
    for (int c = 0; c < w; ++c) {
      double v = 1.0;
      if (fmt == CAIRO_FORMAT_A8) {
        v = 1.0 - row[c] / 255.0;  // opaque = ink
      } else if (fmt == CAIRO_FORMAT_ARGB32 || fmt == CAIRO_FORMAT_RGB24) {
        std::uint32_t p;
        std::memcpy(&p, row + 4 * c, 4);
        const double a = fmt == CAIRO_FORMAT_ARGB32 ? ((p >> 24) & 0xFF) / 255.0 : 1.0;
        const double red = ((p >> 16) & 0xFF) / 255.0, green = ((p >> 8) & 0xFF) / 255.0,
                     blue = (p & 0xFF) / 255.0;
        // Premultiplied: composite onto white.
        v = 0.299 * red + 0.587 * green + 0.114 * blue + (1.0 - a);
      } else {
        throw std::invalid_argument("unsupported cairo pixel format");
      }
      img.at(c, r) = std::clamp(v, 0.0, 1.0);
    }
  }
  return img;
}

GreyImage blur(const GreyImage& in, double sigma) {
  if (sigma <= 0.0) return in;
  const int rad = std::max(1, static_cast<int>(std::ceil(3.0 * sigma)));
  std::vector<double> k(static_cast<std::size_t>(2 * rad + 1));
  double sum = 0.0;
  for (int i = -rad; i <= rad; ++i) {
    k[static_cast<std::size_t>(i + rad)] = std::exp(-0.5 * i * i / (sigma * sigma));
    sum += k[static_cast<std::size_t>(i + rad)];
  }
  for (double& v : k) v /= sum;
  GreyImage tmp(in.width, in.height), out(in.width, in.height);
  for (int r = 0; r < in.height; ++r)
    for (int c = 0; c < in.width; ++c) {
      double a = 0.0;
      for (int i = -rad; i <= rad; ++i)
        a += k[static_cast<std::size_t>(i + rad)] * in.at(std::clamp(c + i, 0, in.width - 1), r);
      tmp.at(c, r) = a;
    }
  for (int r = 0; r < in.height; ++r)
    for (int c = 0; c < in.width; ++c) {
      double a = 0.0;
      for (int i = -rad; i <= rad; ++i)
        a += k[static_cast<std::size_t>(i + rad)] * tmp.at(c, std::clamp(r + i, 0, in.height - 1));
      out.at(c, r) = a;
    }
  return out;
}

/// Otsu (1979): the level that maximises the between-class variance of a 256-bin histogram.
double otsu(const GreyImage& img) {
  std::vector<double> hist(256, 0.0);
  for (double v : img.value) hist[to_byte(v)] += 1.0;
  const double n = static_cast<double>(img.value.size());
  double total = 0.0;
  for (int i = 0; i < 256; ++i) total += i * hist[static_cast<std::size_t>(i)];
  double w0 = 0.0, sum0 = 0.0, best = -1.0;
  int best_i = 127;
  for (int i = 0; i < 255; ++i) {
    w0 += hist[static_cast<std::size_t>(i)];
    sum0 += i * hist[static_cast<std::size_t>(i)];
    const double w1 = n - w0;
    if (w0 <= 0.0 || w1 <= 0.0) continue;
    const double m0 = sum0 / w0, m1 = (total - sum0) / w1;
    const double between = w0 * w1 * (m0 - m1) * (m0 - m1);
    if (between > best) {
      best = between;
      best_i = i;
    }
  }
  return (best_i + 0.5) / 255.0;
}

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto i = static_cast<std::size_t>(pos);
  const double f = pos - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

/// The outer envelope of one flank: for every level between `toe` and `top` (one per pixel
/// for an image), walk from index `start` (the apex) in direction `dir` while the surface
/// still reaches the level, and keep the last abscissa reached. Fitting these points measures
/// the pile's outer slope and is blind to a dip in the top or a boulder on it; a particle lying
/// apart on the bed is not reached (empty entries, NaN, are crossed up to `max_gap` of them).
void collect_flank(const std::vector<double>& xs, const std::vector<double>& h, int start, int dir,
                   double toe, double top, double level_step, int max_gap,
                   std::vector<double>& out_x, std::vector<double>& out_h) {
  const int n = static_cast<int>(h.size());
  for (double level = toe; level <= top; level += level_step) {
    double best = std::numeric_limits<double>::quiet_NaN();
    int gap = 0;
    for (int k = start; k >= 0 && k < n; k += dir) {
      const double v = h[static_cast<std::size_t>(k)];
      if (std::isnan(v)) {
        if (++gap > max_gap) break;
        continue;
      }
      gap = 0;
      if (v < level) break;
      best = xs[static_cast<std::size_t>(k)];
    }
    if (!std::isnan(best)) {
      out_x.push_back(best);
      out_h.push_back(level);
    }
  }
}

}  // namespace

GreyImage::GreyImage(int w, int h, double fill)
    : width(w),
      height(h),
      value(static_cast<std::size_t>(std::max(w, 0)) * static_cast<std::size_t>(std::max(h, 0)),
            fill) {}

GreyImage read_png_grey(const std::filesystem::path& path) {
  SurfacePtr s(cairo_image_surface_create_from_png(path.c_str()));
  const cairo_status_t st = cairo_surface_status(s.get());
  if (st != CAIRO_STATUS_SUCCESS)
    throw InputError(path, std::string("cannot read the PNG: ") + cairo_status_to_string(st));
  return from_surface(s.get());
}

void write_png_grey(const std::filesystem::path& path, const GreyImage& image) {
  SurfacePtr s = to_surface(image);
  const cairo_status_t st = cairo_surface_write_to_png(s.get(), path.c_str());
  if (st != CAIRO_STATUS_SUCCESS)
    throw InputError(path, std::string("cannot write the PNG: ") + cairo_status_to_string(st));
}

LineFit fit_line(const std::vector<double>& x, const std::vector<double>& h) {
  LineFit f;
  f.points = static_cast<int>(x.size());
  if (x.size() < 3 || x.size() != h.size()) return f;
  const double n = static_cast<double>(x.size());
  const double mx = std::accumulate(x.begin(), x.end(), 0.0) / n;
  const double mh = std::accumulate(h.begin(), h.end(), 0.0) / n;
  double sxx = 0.0, sxh = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxx += (x[i] - mx) * (x[i] - mx);
    sxh += (x[i] - mx) * (h[i] - mh);
  }
  if (sxx <= 0.0) return f;
  f.slope = sxh / sxx;
  f.intercept = mh - f.slope * mx;
  double ss = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double e = h[i] - (f.intercept + f.slope * x[i]);
    ss += e * e;
  }
  f.rms = std::sqrt(ss / n);
  f.angle_deg = std::atan(std::abs(f.slope)) * kDeg;
  f.x_min = *std::min_element(x.begin(), x.end());
  f.x_max = *std::max_element(x.begin(), x.end());
  return f;
}

ImageAngle measure_image(const GreyImage& image, const ImageFitOptions& o) {
  if (image.width < 16 || image.height < 16)
    throw std::invalid_argument("repose image: smaller than 16 x 16 pixels");
  ImageAngle out;
  const GreyImage b = blur(image, o.blur_sigma_px);
  out.threshold = otsu(b);
  // Background: the majority class of the top 3 % of rows (at least 2).
  if (o.polarity == Polarity::automatic) {
    const int rows = std::max(2, image.height * 3 / 100);
    long dark = 0, total = 0;
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < image.width; ++c, ++total) dark += b.at(c, r) < out.threshold ? 1 : 0;
    out.dark_pile = 2 * dark < total;  // background bright: the pile is the dark class
  } else {
    out.dark_pile = o.polarity == Polarity::dark_pile;
  }
  auto pile = [&](int c, int r) { return (b.at(c, r) < out.threshold) == out.dark_pile; };
  // Top-most pile pixel per column that has min_run_px pile pixels under it.
  out.profile.assign(static_cast<std::size_t>(image.width), kNaN);
  std::vector<double> valid;
  for (int c = 0; c < image.width; ++c) {
    int run = 0;
    for (int r = 0; r < image.height; ++r) {
      run = pile(c, r) ? run + 1 : 0;
      if (run >= std::max(1, o.min_run_px)) {
        const int top = r - run + 1;
        out.profile[static_cast<std::size_t>(c)] = image.height - 1 - top;
        valid.push_back(out.profile[static_cast<std::size_t>(c)]);
        break;
      }
    }
  }
  if (valid.size() < 16) throw std::invalid_argument("repose image: no pile found");
  // Apex: the highest point of a 5-column median-filtered profile; its column is the middle of
  // the columns within one pixel of it (a flat or rounded top).
  const int n = image.width;
  std::vector<double> smooth(out.profile.size(), kNaN);
  for (int c = 0; c < n; ++c) {
    std::vector<double> w;
    for (int d = -2; d <= 2; ++d) {
      const int k = c + d;
      if (k >= 0 && k < n && !std::isnan(out.profile[static_cast<std::size_t>(k)]))
        w.push_back(out.profile[static_cast<std::size_t>(k)]);
    }
    if (w.size() >= 3) smooth[static_cast<std::size_t>(c)] = percentile(w, 0.5);
  }
  double apex = -1.0;
  for (double v : smooth)
    if (!std::isnan(v)) apex = std::max(apex, v);
  double csum = 0.0;
  int ccount = 0;
  for (int c = 0; c < n; ++c)
    if (!std::isnan(smooth[static_cast<std::size_t>(c)]) &&
        smooth[static_cast<std::size_t>(c)] >= apex - 1.0) {
      csum += c;
      ++ccount;
    }
  out.apex_h = apex;
  out.apex_col = csum / ccount;
  out.base_h = percentile(valid, 0.02);
  const double height = out.apex_h - out.base_h;
  if (height < 8.0) throw std::invalid_argument("repose image: pile lower than 8 pixels");
  const double toe = out.base_h + o.toe_trim * height;
  const double top = out.apex_h - o.apex_trim * height;
  std::vector<double> xl, hl, xr, hr, cols(out.profile.size());
  std::iota(cols.begin(), cols.end(), 0.0);
  // Start at the highest column of the profile (the apex column is the middle of a flat top).
  int peak = -1;
  for (int c = 0; c < n; ++c) {
    const double v = smooth[static_cast<std::size_t>(c)];
    if (std::isnan(v) || v < apex - 1.0 || std::isnan(out.profile[static_cast<std::size_t>(c)]))
      continue;
    if (peak < 0 || std::abs(c - out.apex_col) < std::abs(peak - out.apex_col)) peak = c;
  }
  collect_flank(cols, out.profile, peak, -1, toe, top, 1.0, 3, xl, hl);
  collect_flank(cols, out.profile, peak, +1, toe, top, 1.0, 3, xr, hr);
  out.left = fit_line(xl, hl);
  out.right = fit_line(xr, hr);
  if (std::isnan(out.left.angle_deg) || std::isnan(out.right.angle_deg))
    throw std::invalid_argument("repose image: a flank has fewer than 3 points");
  out.angle_deg = 0.5 * (out.left.angle_deg + out.right.angle_deg);
  out.spread_deg = 0.5 * std::abs(out.left.angle_deg - out.right.angle_deg);
  return out;
}

void write_annotated_png(const std::filesystem::path& path, const GreyImage& image,
                         const ImageAngle& fit, const std::string& caption) {
  SurfacePtr s = to_surface(image);
  ContextPtr cr(cairo_create(s.get()));
  cairo_t* c = cr.get();
  const double hgt = image.height;
  auto row = [&](double h) { return hgt - 1.0 - h + 0.5; };
  // The surface profile.
  cairo_set_source_rgb(c, 0.1, 0.75, 0.1);
  for (std::size_t k = 0; k < fit.profile.size(); ++k)
    if (!std::isnan(fit.profile[k]))
      cairo_rectangle(c, static_cast<double>(k), row(fit.profile[k]), 1, 1);
  cairo_fill(c);
  // Cut levels.
  const double dashes[] = {6.0, 4.0};
  cairo_set_dash(c, dashes, 2, 0);
  cairo_set_line_width(c, 1.0);
  cairo_set_source_rgb(c, 0.2, 0.3, 1.0);
  const double h_range = fit.apex_h - fit.base_h;
  for (double h : {fit.base_h, fit.apex_h}) {
    cairo_move_to(c, 0, row(h));
    cairo_line_to(c, image.width, row(h));
  }
  cairo_stroke(c);
  cairo_set_dash(c, nullptr, 0, 0);
  // Fitted lines, extended over the whole pile height.
  cairo_set_source_rgb(c, 0.9, 0.1, 0.1);
  cairo_set_line_width(c, 2.0);
  for (const LineFit* f : {&fit.left, &fit.right}) {
    if (std::abs(f->slope) < 1e-12) continue;
    const double x0 = (fit.base_h - f->intercept) / f->slope;
    const double x1 = (fit.apex_h - f->intercept) / f->slope;
    cairo_move_to(c, x0 + 0.5, row(fit.base_h));
    cairo_line_to(c, x1 + 0.5, row(fit.apex_h));
  }
  cairo_stroke(c);
  (void)h_range;
  // Text.
  char text[256];
  std::snprintf(text, sizeof text, "left %.2f deg, right %.2f deg, mean %.2f deg",
                fit.left.angle_deg, fit.right.angle_deg, fit.angle_deg);
  cairo_select_font_face(c, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  const double size = std::clamp(image.height / 25.0, 10.0, 28.0);
  cairo_set_font_size(c, size);
  cairo_set_source_rgb(c, 0.8, 0.0, 0.0);
  cairo_move_to(c, 8, 8 + size);
  cairo_show_text(c, text);
  if (!caption.empty()) {
    cairo_move_to(c, 8, 14 + 2 * size);
    cairo_show_text(c, caption.c_str());
  }
  cr.reset();
  const cairo_status_t st = cairo_surface_write_to_png(s.get(), path.c_str());
  if (st != CAIRO_STATUS_SUCCESS)
    throw InputError(path, std::string("cannot write the PNG: ") + cairo_status_to_string(st));
}

ParticleAngle measure_particles(const std::vector<Particle>& particles,
                                const ParticleFitOptions& o) {
  if (particles.size() < 10) throw std::invalid_argument("repose particles: fewer than 10");
  ParticleAngle out;
  std::vector<double> radii;
  double zlow = std::numeric_limits<double>::infinity();
  for (const Particle& p : particles) {
    radii.push_back(p.r);
    zlow = std::min(zlow, p.x.z() + p.r);
  }
  const double bin = o.bin_width > 0.0 ? o.bin_width : 2.0 * percentile(radii, 0.5);
  const double base_guess = std::isnan(o.base_z) ? zlow : o.base_z;
  // Axis: centroid of everything standing above the base by more than one bin.
  out.axis = o.axis;
  if (std::isnan(out.axis.x()) || std::isnan(out.axis.y())) {
    Eigen::Vector2d s(0, 0);
    double wsum = 0.0;
    for (const Particle& p : particles) {
      const double w = p.x.z() + p.r - base_guess - bin;
      if (w <= 0.0) continue;
      s += w * p.x.head<2>();
      wsum += w;
    }
    if (wsum <= 0.0) throw std::invalid_argument("repose particles: nothing above the base");
    out.axis = s / wsum;
  }
  double rmax = 0.0;
  for (const Particle& p : particles) {
    const double rr = (p.x.head<2>() - out.axis).norm();
    if (rr <= o.max_radius) rmax = std::max(rmax, rr);
  }
  const int nb = static_cast<int>(rmax / bin) + 1;
  // Surface per bin and per sector: the highest particle top. Sectors: `sectors_per_quadrant`
  // narrow ones in each quadrant centred on +x, +y, -x, -y (the flanks of the side views along
  // y and along x); index 0 of top/at_r is all of them together.
  // The abscissa of a bin is the radius of its highest particle, not the bin's middle: near the
  // axis a bin holds few particles, and the middle would bias the slope low.
  const int per_q = std::max(1, o.sectors_per_quadrant);
  const int ns = 4 * per_q;
  const auto nsz = static_cast<std::size_t>(ns);
  std::vector<std::vector<double>> top(nsz + 1,
                                       std::vector<double>(static_cast<std::size_t>(nb), kNaN));
  std::vector<std::vector<double>> at_r(nsz + 1,
                                        std::vector<double>(static_cast<std::size_t>(nb), kNaN));
  // Members of each sector's bins (radius from the axis, centre height, sphere radius).
  struct Member {
    double r, z, a;
  };
  std::vector<std::vector<std::vector<Member>>> members(
      nsz, std::vector<std::vector<Member>>(static_cast<std::size_t>(nb)));
  for (const Particle& p : particles) {
    const Eigen::Vector2d d = p.x.head<2>() - out.axis;
    const double rr = d.norm();
    if (rr > o.max_radius) continue;
    const auto k = static_cast<std::size_t>(rr / bin);
    const double z = p.x.z() + p.r;
    double ang = std::atan2(d.y(), d.x()) + 0.25 * M_PI;  // quadrant 0 centred on +x
    if (ang < 0) ang += 2 * M_PI;
    const auto sec =
        static_cast<std::size_t>(std::min(ns - 1.0, std::floor(ang / (2 * M_PI / ns)))) + 1;
    members[sec - 1][k].push_back({rr, p.x.z(), p.r});
    for (std::size_t sc : {std::size_t{0}, sec})
      if (std::isnan(top[sc][k]) || z > top[sc][k]) {
        top[sc][k] = z;
        at_r[sc][k] = rr;
      }
  }
  out.bin_r.resize(static_cast<std::size_t>(nb));
  for (int k = 0; k < nb; ++k) out.bin_r[static_cast<std::size_t>(k)] = (k + 0.5) * bin;
  out.bin_h = top[0];
  double apex = -std::numeric_limits<double>::infinity(), low = -apex;
  for (double v : top[0])
    if (!std::isnan(v)) {
      apex = std::max(apex, v);
      low = std::min(low, v);
    }
  out.apex_z = apex;
  out.base_z = std::isnan(o.base_z) ? low : o.base_z;
  const double height = out.apex_z - out.base_z;
  if (height <= 2.0 * bin) throw std::invalid_argument("repose particles: pile too low");
  const double toe = out.base_z + o.toe_trim * height;
  const double cut = out.apex_z - o.apex_trim * height;
  // Per narrow sector, the outer outline between the cuts, from the sector's highest bin
  // outwards (a flat or cratered top inside it is left out), one level at a time as the image
  // method reads each flank of its silhouette, so that both sample a flank evenly in height.
  // At each level: the farthest bin still reaching it (walking out from the sector's top, one
  // empty bin crossed), and in it and the two bins inside it the farthest point of any sphere
  // cut by the level (its centre's radius plus the half chord at that height): the radial
  // outline of the spheres, not the bin's quantised radius.
  const double step = 0.05 * bin;
  const int levels = cut > toe ? static_cast<int>((cut - toe) / step) + 1 : 0;
  std::vector<std::vector<double>> outline(nsz,
                                           std::vector<double>(static_cast<std::size_t>(levels)));
  for (int sct = 0; sct < ns; ++sct) {
    const auto& th = top[static_cast<std::size_t>(sct + 1)];
    int k0 = 0;  // the sector's highest bin
    for (int k = 0; k < nb; ++k)
      if (!std::isnan(th[static_cast<std::size_t>(k)]) &&
          (std::isnan(th[static_cast<std::size_t>(k0)]) ||
           th[static_cast<std::size_t>(k)] > th[static_cast<std::size_t>(k0)]))
        k0 = k;
    const auto& mem = members[static_cast<std::size_t>(sct)];
    for (int i = 0; i < levels; ++i) {
      const double level = toe + i * step;
      double& best = outline[static_cast<std::size_t>(sct)][static_cast<std::size_t>(i)];
      best = kNaN;
      int reach = -1, gap = 0;
      for (int k = k0; k < nb; ++k) {
        const double v = th[static_cast<std::size_t>(k)];
        if (std::isnan(v)) {
          if (++gap > 1) break;
          continue;
        }
        gap = 0;
        if (v < level) break;
        reach = k;
      }
      if (reach < 0) continue;
      for (int k = std::max(k0, reach - 2); k <= reach; ++k)
        for (const Member& m : mem[static_cast<std::size_t>(k)]) {
          const double dz = level - m.z;
          if (std::abs(dz) > m.a) continue;
          const double x = m.r + std::sqrt(m.a * m.a - dz * dz);
          if (std::isnan(best) || x > best) best = x;
        }
    }
  }
  // Per quadrant and level, the median of its sectors' outlines (at least half of them must
  // reach the level): the farthest sphere over a wide sector is an extreme value, largest at
  // the toe where the pile is most ragged (one seed rolled out), which flattened the fit by
  // 3-4 degrees against the image on a medium pile; the median over narrow sectors is the
  // pile's typical outline, and on a cone it is the cone's. A line per quadrant; the pile's
  // angle is the mean of the quadrants, the overall `fit` pools their points.
  std::vector<double> all_x, all_h;
  double lo = 90.0, hi = 0.0, sum = 0.0;
  int n_ok = 0;
  for (int q = 0; q < 4; ++q) {
    std::vector<double> qx, qh, vals;
    for (int i = 0; i < levels; ++i) {
      vals.clear();
      for (int j = 0; j < per_q; ++j) {
        const double v =
            outline[static_cast<std::size_t>(q * per_q + j)][static_cast<std::size_t>(i)];
        if (!std::isnan(v)) vals.push_back(v);
      }
      if (2 * static_cast<int>(vals.size()) < per_q || vals.empty()) continue;
      qx.push_back(percentile(vals, 0.5));
      qh.push_back(toe + i * step);
    }
    out.sector_deg[q] = fit_line(qx, qh).angle_deg;
    all_x.insert(all_x.end(), qx.begin(), qx.end());
    all_h.insert(all_h.end(), qh.begin(), qh.end());
    if (!std::isnan(out.sector_deg[q])) {
      lo = std::min(lo, out.sector_deg[q]);
      hi = std::max(hi, out.sector_deg[q]);
      sum += out.sector_deg[q];
      ++n_ok;
    }
  }
  out.fit = fit_line(all_x, all_h);
  out.outline_r = all_x;
  out.outline_h = all_h;
  if (n_ok == 0)
    throw std::invalid_argument("repose particles: fewer than 3 levels on the straight part");
  out.angle_deg = sum / n_ok;
  out.spread_deg = hi >= lo ? 0.5 * (hi - lo) : kNaN;
  return out;
}

GreyImage render_side_view(const std::vector<Particle>& particles, const RenderOptions& o) {
  if (particles.empty()) throw std::invalid_argument("render_side_view: no particles");
  double x0 = o.x_min, x1 = o.x_max, z0 = o.z_min, z1 = o.z_max;
  double px0 = 1e300, px1 = -1e300, pz0 = 1e300, pz1 = -1e300;
  for (const Particle& p : particles) {
    px0 = std::min(px0, p.x.x() - p.r);
    px1 = std::max(px1, p.x.x() + p.r);
    pz0 = std::min(pz0, p.x.z() - p.r);
    pz1 = std::max(pz1, p.x.z() + p.r);
  }
  if (std::isnan(x0)) x0 = px0 - o.margin;
  if (std::isnan(x1)) x1 = px1 + o.margin;
  if (std::isnan(z0)) z0 = pz0;
  if (std::isnan(z1)) z1 = pz1 + o.margin;
  const int w = static_cast<int>(std::ceil((x1 - x0) * o.px_per_m));
  const int h = static_cast<int>(std::ceil((z1 - z0) * o.px_per_m));
  if (w < 16 || h < 16 || w > 20000 || h > 20000)
    throw std::invalid_argument("render_side_view: image size out of range");
  SurfacePtr s(cairo_image_surface_create(CAIRO_FORMAT_RGB24, w, h));
  ContextPtr cr(cairo_create(s.get()));
  cairo_t* c = cr.get();
  cairo_set_source_rgb(c, 1, 1, 1);
  cairo_paint(c);
  cairo_set_source_rgb(c, 0.15, 0.12, 0.1);
  for (const Particle& p : particles) {
    const double u = (p.x.x() - x0) * o.px_per_m, v = (z1 - p.x.z()) * o.px_per_m;
    cairo_new_sub_path(c);
    cairo_arc(c, u, v, p.r * o.px_per_m, 0, 2 * M_PI);
  }
  cairo_set_fill_rule(c, CAIRO_FILL_RULE_WINDING);
  cairo_fill(c);
  cr.reset();
  return from_surface(s.get());
}

}  // namespace seedsim::repose
