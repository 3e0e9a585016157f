#pragma once
// PNG figures of a fit, drawn with cairo: a Pareto chart of standardised effects and
// response-surface contour plots. Self-contained on purpose (a general plotting library may
// come later in src/io). Sizes are in pixels; text is sized for reading at 100 %.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "calibration/model.h"
#include "calibration/optimise.h"

namespace seedsim::calibration {

/// Horizontal bars of |t| = |b / se(b)| for every term, largest first, with the two-sided
/// critical t at `alpha` drawn as a reference line; significant bars are filled darker.
void plot_pareto(const LinearModelFit& fit, const std::filesystem::path& png, double alpha = 0.05,
                 const std::string& title = "");

struct ContourOptions {
  std::size_t x_factor = 0;  ///< design factor index on the horizontal axis
  std::size_t y_factor = 1;  ///< design factor index on the vertical axis
  /// Coded values of the other factors (all design factors; entries for x and y ignored);
  /// empty = design centre.
  Eigen::VectorXd hold;
  std::optional<double> target;             ///< drawn as a thick labelled contour
  std::optional<Eigen::VectorXd> selected;  ///< a coded point to mark (e.g. the chosen set)
  std::string title;
  int width = 900;
  int height = 720;
};

/// Filled contours of the fitted response over the design region in actual units, with
/// contour lines, a colour bar, the design points projected onto the plane, the target level.
void plot_contour(const LinearModelFit& fit, const std::filesystem::path& png,
                  const ContourOptions& options);

}  // namespace seedsim::calibration
