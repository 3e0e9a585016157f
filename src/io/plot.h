#pragma once
// Line and scatter plots to PNG (cairo), for diagnosis and calibration reports: title, axis
// labels with units, "nice" ticks (1, 2, 5 x 10^k; decades on a log axis), a legend, several
// series, optional ranges, and a grid of panels in one PNG.
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace seedsim::io {

struct Series {
  enum class Style { Line, Points, LinePoints };
  std::string label;         ///< legend text; series with an empty label are left out of the legend
  std::vector<double> x, y;  ///< same length; a NaN breaks a line
  Style style = Style::Line;
};

/// A shaded x interval drawn behind the series (a phase of an experiment), its label at the top
/// of the plot box; `highlight` draws it in a warning colour (a located mismatch).
struct Band {
  double lo = 0, hi = 0;  ///< in x-axis units
  std::string label;
  bool highlight = false;
};

struct PlotSpec {
  std::string title, x_label, y_label;  ///< labels carry their units: "time (s)"
  std::vector<Series> series;
  std::vector<Band> bands;                                    ///< optional, drawn behind the grid
  std::optional<std::pair<double, double>> x_range, y_range;  ///< default: from the data
  bool log_x = false, log_y = false;  ///< non-positive values are skipped on a log axis
  int width = 1000, height = 700;     ///< (unit: px)
};

/// Throws seedsim::InputError naming the file when it cannot be written, std::invalid_argument
/// for a series whose x and y differ in length or a non-positive size.
void write_plot_png(const std::filesystem::path& path, const PlotSpec& spec);

/// Panels left to right, top to bottom, `columns` per row; each panel has the size of the
/// first spec.
void write_plots_png(const std::filesystem::path& path, const std::vector<PlotSpec>& specs,
                     int columns);

/// Tick positions for [lo, hi]: multiples of 1, 2 or 5 x 10^k, about `target` of them.
std::vector<double> nice_ticks(double lo, double hi, int target = 6);

}  // namespace seedsim::io
