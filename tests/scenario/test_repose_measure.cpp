// Angle-of-repose measurement (scenarios/repose/repose_measure.h) on piles of known angle: a
// rasterised triangle with a rounded apex, grain noise and speckle (30 and 35 degrees, both
// polarities, through a PNG file as a photograph would come), and a cone of spheres measured
// from the positions and from its rendered side view.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

#include "repose_measure.h"

namespace seedsim::repose {
namespace {

constexpr double kDeg = M_PI / 180.0;

/// Height of a pile of slope angle `phi` with a parabolic (C1) rounded apex of half-width `a`.
double pile_height(double x, double xc, double top, double phi, double a) {
  const double d = std::abs(x - xc), t = std::tan(phi);
  return d > a ? top - t * d : top - t * (0.5 * a + d * d / (2.0 * a));
}

/// A side image 900 x 450: bed strip at the bottom, the pile on it, 4x4 supersampled
/// coverage, Gaussian grain noise of sigma `noise` and 0.3 % salt-and-pepper pixels.
GreyImage synthetic_pile(double phi, bool dark_pile, double noise, std::uint64_t seed) {
  const int w = 900, h = 450;
  const double bed = 40.0, top = 330.0, xc = 455.3;
  const double a = 0.1 * (top - bed) / std::tan(phi);
  const double ink = dark_pile ? 0.2 : 0.85, paper = dark_pile ? 0.85 : 0.2;
  GreyImage img(w, h, paper);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> grain(0.0, noise);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c) {
      int inside = 0;
      for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) {
          const double x = c + (i + 0.5) / 4.0, y = h - (r + (j + 0.5) / 4.0);  // y up
          const double surf = std::max(bed, pile_height(x, xc, top, phi, a));
          inside += y < surf ? 1 : 0;
        }
      double v = paper + (ink - paper) * inside / 16.0 + grain(rng);
      const double s = u(rng);
      if (s < 0.0015) v = 0.0;
      if (s > 0.9985) v = 1.0;
      img.at(c, r) = std::clamp(v, 0.0, 1.0);
    }
  return img;
}

class TriangleImage : public ::testing::TestWithParam<std::tuple<double, bool>> {};

TEST_P(TriangleImage, GivesItsAngleWithinHalfADegree) {
  const auto [deg, dark] = GetParam();
  const GreyImage img = synthetic_pile(deg * kDeg, dark, 0.12, 7);
  // Through a PNG file, as a photograph of a real pile would arrive.
  const auto dir = std::filesystem::temp_directory_path() / "seedsim_repose_test";
  std::filesystem::create_directories(dir);
  char name[64];
  std::snprintf(name, sizeof name, "triangle_%02.0f_%s.png", deg, dark ? "dark" : "bright");
  write_png_grey(dir / name, img);
  const GreyImage back = read_png_grey(dir / name);
  ASSERT_EQ(back.width, img.width);
  const ImageAngle fit = measure_image(back);
  write_annotated_png(dir / (std::string("fit_") + name), back, fit, "synthetic");
  std::printf("triangle %.0f deg (%s pile): left %.3f right %.3f mean %.3f deg\n", deg,
              dark ? "dark" : "bright", fit.left.angle_deg, fit.right.angle_deg, fit.angle_deg);
  EXPECT_EQ(fit.dark_pile, dark);
  EXPECT_NEAR(fit.angle_deg, deg, 0.5);
  EXPECT_NEAR(fit.left.angle_deg, deg, 0.5);
  EXPECT_NEAR(fit.right.angle_deg, deg, 0.5);
  EXPECT_NEAR(fit.apex_col, 455.3, 3.0);
}

INSTANTIATE_TEST_SUITE_P(Angles, TriangleImage,
                         ::testing::Values(std::tuple{30.0, true}, std::tuple{35.0, true},
                                           std::tuple{30.0, false}, std::tuple{35.0, false}));

TEST(ReposeImage, RefusesAnImageWithoutAPile) {
  GreyImage flat(200, 100, 0.9);
  EXPECT_THROW(measure_image(flat), std::invalid_argument);
  EXPECT_THROW(read_png_grey("/nonexistent/pile.png"), std::exception);
}

TEST(ReposeImage, LineFitRecoversAKnownLine) {
  std::vector<double> x, h;
  for (int i = 0; i < 20; ++i) {
    x.push_back(i);
    h.push_back(3.0 - 0.5 * i);
  }
  const LineFit f = fit_line(x, h);
  EXPECT_NEAR(f.slope, -0.5, 1e-12);
  EXPECT_NEAR(f.intercept, 3.0, 1e-12);
  EXPECT_NEAR(f.angle_deg, std::atan(0.5) / kDeg, 1e-10);
}

/// A cone of slope `phi` filled with spheres of radius r on a jittered hexagonal lattice, on a
/// flat bed of the same spheres; the surface spheres touch the cone from below.
std::vector<Particle> particle_cone(double phi, double r, std::uint64_t seed, double* base) {
  std::vector<Particle> out;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> j(-0.15 * r, 0.15 * r);
  const double height = 0.02, t = std::tan(phi), bed_top = 0.0;
  const double foot = height / t;  // cone radius at the bed
  const double dx = 2.0 * r, dy = std::sqrt(3.0) * r, dz = 2.0 * r;
  for (double z = r - dz; z < height; z += dz)  // one bed layer below the base
    for (double y = -foot - 4 * r; y <= foot + 4 * r; y += dy)
      for (double x = -foot - 4 * r; x <= foot + 4 * r; x += dx) {
        const double shift = std::fmod(std::abs(y / dy), 2.0) > 0.5 ? r : 0.0;
        Particle p;
        p.x = Eigen::Vector3d(x + shift + j(rng), y + j(rng), z + j(rng));
        p.r = r;
        const double rho = p.x.head<2>().norm();
        const double surf = z < bed_top ? bed_top : height - t * rho;
        if (p.x.z() + r <= std::max(surf, bed_top) + 0.3 * r) out.push_back(p);
      }
  *base = bed_top;
  return out;
}

class ParticleCone : public ::testing::TestWithParam<double> {};

TEST_P(ParticleCone, GivesItsAngleFromPositionsWithinOneDegree) {
  const double deg = GetParam();
  double base = 0.0;
  const auto cone = particle_cone(deg * kDeg, 1e-3, 11, &base);
  ParticleFitOptions o;
  o.base_z = base;
  const ParticleAngle a = measure_particles(cone, o);
  std::printf("cone %.0f deg, %zu spheres: from positions %.3f deg (sectors %.2f %.2f %.2f %.2f)\n",
              deg, cone.size(), a.angle_deg, a.sector_deg[0], a.sector_deg[1], a.sector_deg[2],
              a.sector_deg[3]);
  EXPECT_NEAR(a.angle_deg, deg, 1.0);
  EXPECT_LT(a.axis.norm(), 2e-3);  // found the axis from the centroid
  // Its rendered side view, measured as an image, agrees with the positions.
  const GreyImage view = render_side_view(cone);
  const ImageAngle img = measure_image(view);
  std::printf("cone %.0f deg: rendered side view %dx%d px, image angle %.3f deg\n", deg, view.width,
              view.height, img.angle_deg);
  EXPECT_NEAR(img.angle_deg, deg, 1.0);
  EXPECT_NEAR(img.angle_deg, a.angle_deg, 2.0);
}

INSTANTIATE_TEST_SUITE_P(Angles, ParticleCone, ::testing::Values(25.0, 35.0));

}  // namespace
}  // namespace seedsim::repose
