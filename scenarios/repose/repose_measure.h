#pragma once
// Angle of repose of a pile, measured two ways (../shared/reference/validation.md section 5):
//
//  (a) from an image seen from the side, as the paper's image recognition does: grey scale,
//      Gaussian blur, Otsu threshold, the top-most pile pixel of each column (a pixel counts
//      only with a short run of pile pixels under it, which removes speckle and is our
//      "morphological close"), the rounded apex and the toe trimmed, a least-squares line per
//      flank, phi = atan|slope|, left and right averaged. The same routine reads a photograph
//      of a real pile (PNG): the pixel scale cancels in the angle as long as pixels are square.
//  (b) from particle positions: the highest particle surface (z + r) in radial bins about the
//      pile axis, a linear regression over the straight part.
//  (c) a side view of simulated particles (spheres as discs, cairo), so (a) runs on a DEM pile.
//
// Conventions: image rows count from the top; heights in the profile count pixels up from the
// bottom row. The pile is the class (of the two Otsu classes) that is NOT the background, and
// the background is the majority class of the top rows: a pile never touches the top edge.
#include <Eigen/Core>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

namespace seedsim::repose {

/// Grey image, row-major, row 0 at the top; values 0 (black) .. 1 (white).
struct GreyImage {
  int width = 0, height = 0;
  std::vector<double> value;
  GreyImage() = default;
  GreyImage(int w, int h, double fill = 1.0);
  double& at(int col, int row) { return value[index(col, row)]; }
  double at(int col, int row) const { return value[index(col, row)]; }

 private:
  std::size_t index(int col, int row) const {
    return static_cast<std::size_t>(row) * static_cast<std::size_t>(width) +
           static_cast<std::size_t>(col);
  }
};

/// Reads a PNG (any format cairo reads: RGB, RGBA, grey) as luminance 0.299 R + 0.587 G +
/// 0.114 B; transparent pixels count as white. Throws seedsim::InputError naming the file.
GreyImage read_png_grey(const std::filesystem::path& path);
/// Writes the image as an 8-bit PNG. Throws seedsim::InputError when it cannot be written.
void write_png_grey(const std::filesystem::path& path, const GreyImage& image);

/// A straight line h = intercept + slope * x fitted to one flank.
struct LineFit {
  double slope = 0.0;
  double intercept = 0.0;
  double angle_deg = std::numeric_limits<double>::quiet_NaN();  ///< atan|slope| (unit: deg)
  int points = 0;
  double rms = 0.0;  ///< residual, in the units of h
  double x_min = 0.0, x_max = 0.0;
};

/// Least squares h = a + b x; angle_deg = atan|b|. Fewer than 3 points leave angle_deg NaN.
LineFit fit_line(const std::vector<double>& x, const std::vector<double>& h);

enum class Polarity { automatic, dark_pile, bright_pile };

struct ImageFitOptions {
  double blur_sigma_px = 1.5;  ///< Gaussian blur before thresholding (unit: px); 0: none
  double apex_trim = 0.15;     ///< top fraction of the pile height left out (rounded apex)
  double toe_trim = 0.10;      ///< bottom fraction left out (the toe on the bed)
  int min_run_px = 3;          ///< a surface pixel needs this many pile pixels under it
  Polarity polarity = Polarity::automatic;
};

struct ImageAngle {
  LineFit left, right;  ///< x = column, h = pixels above the bottom row
  double angle_deg = std::numeric_limits<double>::quiet_NaN();  ///< mean of the two flanks
  double spread_deg = 0.0;  ///< half the difference of the flanks (unit: deg)
  double threshold = 0.0;   ///< Otsu level on the blurred image (0..1)
  bool dark_pile = true;
  double apex_col = 0.0, apex_h = 0.0, base_h = 0.0;  ///< (unit: px)
  std::vector<double> profile;  ///< per column: surface height (px), NaN where no pile
};

/// Throws std::invalid_argument when no pile is found or a flank has too few points.
ImageAngle measure_image(const GreyImage& image, const ImageFitOptions& options = {});
/// The image in grey with the surface profile (green), the points used (yellow), the fitted
/// lines (red), the apex and toe cut levels (blue) and the angles written on it.
void write_annotated_png(const std::filesystem::path& path, const GreyImage& image,
                         const ImageAngle& fit, const std::string& caption = "");

/// One sphere of a pile (a child sphere of a clump, or a soil particle).
struct Particle {
  Eigen::Vector3d x{0, 0, 0};  ///< centre (unit: m)
  double r = 0.0;              ///< (unit: m)
};

struct ParticleFitOptions {
  double bin_width = 0.0;  ///< radial bin (unit: m); 0: twice the median particle radius
  double apex_trim = 0.15;
  double toe_trim = 0.10;
  /// Base of the pile (the bed's surface, unit: m); NaN: the lowest bin's surface.
  double base_z = std::numeric_limits<double>::quiet_NaN();
  /// Pile axis (x, y) (unit: m); NaN: the centroid of the particles above the base.
  Eigen::Vector2d axis{std::numeric_limits<double>::quiet_NaN(),
                       std::numeric_limits<double>::quiet_NaN()};
  double max_radius = std::numeric_limits<double>::infinity();  ///< ignore particles beyond
  /// Narrow sectors per quadrant; at each level a quadrant's outline is the median of its
  /// sectors' outlines. Two biases pull opposite ways: over a wide sector the farthest sphere
  /// is an extreme value, largest at the ragged toe, which flattens the fit (1 per quadrant:
  /// 23.6 degrees on the medium pile whose image reads 27.1); in a narrow sector near the apex
  /// few spheres sample the surface, the outline falls inside it there, which also flattens the
  /// fit (4 per quadrant: cones of 25 and 35 degrees read 1.1 degrees low). 2 per quadrant
  /// (45-degree sectors): cones within 0.7 degrees, the medium pile 26.2 degrees.
  int sectors_per_quadrant = 2;
};

struct ParticleAngle {
  LineFit fit;  ///< x = radius from the axis (m), h = surface height (m)
  double angle_deg = std::numeric_limits<double>::quiet_NaN();
  /// The mean of the sector fits in each 90-degree quadrant about the axis (centred on +x, +y,
  /// -x, -y): their spread says how round the pile is (unit: deg; NaN: no sector fitted).
  double sector_deg[4] = {0, 0, 0, 0};
  double spread_deg = 0.0;  ///< half the range of the sector angles
  Eigen::Vector2d axis{0, 0};
  double base_z = 0.0, apex_z = 0.0;
  std::vector<double> bin_r, bin_h;  ///< all bins (NaN height: empty)
  /// The outline points the sector fits used, pooled (radius, height; unit: m).
  std::vector<double> outline_r, outline_h;
};

/// Throws std::invalid_argument when there are too few bins on the straight part.
ParticleAngle measure_particles(const std::vector<Particle>& particles,
                                const ParticleFitOptions& options = {});

struct RenderOptions {
  double px_per_m = 20000.0;  ///< (unit: px/m); pixels are square
  /// View window in world x (horizontal) and z (up), looking along +y (unit: m). NaN: from the
  /// particles with `margin` around them (z_min then at the lowest particle's bottom).
  double x_min = std::numeric_limits<double>::quiet_NaN();
  double x_max = std::numeric_limits<double>::quiet_NaN();
  double z_min = std::numeric_limits<double>::quiet_NaN();
  double z_max = std::numeric_limits<double>::quiet_NaN();
  double margin = 0.005;  ///< (unit: m)
};

/// Side view of the particles along +y: dark discs on white, antialiased.
GreyImage render_side_view(const std::vector<Particle>& particles,
                           const RenderOptions& options = {});

}  // namespace seedsim::repose
