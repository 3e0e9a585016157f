#include "rig_plot.h"

#include <array>
#include <cmath>
#include <limits>

namespace seedsim::rig {

io::PlotSpec loop_plot(const RigResult& r, const std::string& title) {
  // Axis units that keep the tick labels short: um or mm, uN, mN or N.
  double d_top = 0.0, f_top = 0.0;
  for (const RigRow& row : r.rows) {
    d_top = std::max(d_top, std::abs(row.overlap));
    f_top = std::max(f_top, std::abs(row.force));
  }
  const bool um = d_top < 0.1e-3;
  const double xs = um ? 1e6 : 1e3;
  const double ys = f_top < 1e-3 ? 1e6 : (f_top < 1.0 ? 1e3 : 1.0);
  const char* yu = f_top < 1e-3 ? "\u00b5N" : (f_top < 1.0 ? "mN" : "N");

  const std::array<law::Branch, 4> order = {law::Branch::hertz, law::Branch::loading,
                                            law::Branch::unloading, law::Branch::adhesive};
  const std::array<const char*, 4> labels = {
      "Hertz: (4/3) E* \u221aR* \u03b4^1.5", "virgin loading: f\u2080 + k\u2081 \u03b4\u207f",
      "unloading / reloading: f\u2080 + k\u2082 (\u03b4\u207f \u2212 \u03b4\u209a\u207f)",
      "adhesive: f\u2080 \u2212 k_adh \u03b4^\u03c7"};
  std::array<io::Series, 4> series;
  std::array<long, 4> last{-2, -2, -2, -2};
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (long k = 0; k < static_cast<long>(r.rows.size()); ++k) {
    const RigRow& row = r.rows[static_cast<std::size_t>(k)];
    for (std::size_t b = 0; b < order.size(); ++b) {
      if (row.branch != order[b]) continue;
      io::Series& s = series[b];
      if (last[b] != k - 1) {
        if (!s.x.empty()) {
          s.x.push_back(nan);
          s.y.push_back(nan);
        }
        if (k > 0) {
          const RigRow& prev = r.rows[static_cast<std::size_t>(k - 1)];
          if (prev.branch != law::Branch::none) {  // connect to the branch we came from
            s.x.push_back(prev.overlap * xs);
            s.y.push_back(prev.force * ys);
          }
        }
      }
      s.x.push_back(row.overlap * xs);
      s.y.push_back(row.force * ys);
      last[b] = k;
    }
  }
  io::PlotSpec spec;
  spec.title = title;
  spec.width = 1100;
  spec.x_label = um ? "overlap \u03b4 (\u00b5m)" : "overlap \u03b4 (mm)";
  spec.y_label = std::string("normal force (") + yu + ", + repulsive)";
  for (std::size_t b = 0; b < order.size(); ++b) {
    if (series[b].x.empty()) continue;
    series[b].label = labels[b];
    series[b].style = io::Series::Style::Line;
    spec.series.push_back(series[b]);
  }
  return spec;
}

void write_loop_png(const std::filesystem::path& file, const RigResult& r,
                    const std::string& title) {
  io::write_plot_png(file, loop_plot(r, title));
}

}  // namespace seedsim::rig
