// The figures are written, are PNG files, and are not blank.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "calibration/design.h"
#include "calibration/model.h"
#include "calibration/plots.h"

using namespace seedsim::calibration;

// fontconfig (under cairo's toy text API) keeps its font cache in process-global allocations
// that it never frees; LeakSanitizer reports them at exit in the sanitizer CI job. They are
// not ours and not growing, so they are suppressed here, for this test binary only.
extern "C" const char* __lsan_default_suppressions();
extern "C" const char* __lsan_default_suppressions() {
  return "leak:libfontconfig.so\n";
}

namespace {
bool is_png(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  char magic[8] = {};
  in.read(magic, 8);
  return in && std::string(magic + 1, 3) == "PNG";
}
}  // namespace

TEST(CalibrationPlots, ParetoAndContour) {
  Design d = central_composite({{"mu", "-", 0.05, 0.2}, {"gamma", "J/m^2", 1, 5}},
                               CompositeType::inscribed, 4);
  evaluate(d, "angle", "deg", [](const RunPoint& p) {
    return 30 + 20 * p.value("mu") + p.value("gamma") - 0.1 * p.value("gamma") * p.value("gamma") +
           0.01 * std::sin(13.0 * static_cast<double>(p.std_order));
  });
  const LinearModelFit fit(d, "angle", ModelSpec::make(2, {0, 1}, ModelSpec::Order::quadratic));
  const auto dir = std::filesystem::temp_directory_path() / "seedsim_calibration_plots";
  std::filesystem::create_directories(dir);
  plot_pareto(fit, dir / "pareto.png");
  ContourOptions o;
  o.target = 33.0;
  o.selected = Eigen::Vector2d(0.1, 0.2);
  plot_contour(fit, dir / "contour.png", o);
  for (const char* f : {"pareto.png", "contour.png"}) {
    EXPECT_TRUE(is_png(dir / f)) << f;
    EXPECT_GT(std::filesystem::file_size(dir / f), 5000u) << f;
  }
  o.x_factor = o.y_factor;
  EXPECT_THROW(plot_contour(fit, dir / "bad.png", o), std::invalid_argument);
  EXPECT_THROW(plot_pareto(fit, "/nonexistent/dir/p.png"), std::runtime_error);
}
