// Mass properties from the closed mesh against closed forms: ellipsoid (the seed's measured
// dimensions), box, regular tetrahedron; invariance under rotation and translation.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "shapes/mass_properties.h"
#include "shapes/parametric.h"

using namespace seedsim::shapes;

namespace {

Eigen::Vector3d sorted(Eigen::Vector3d v) {
  std::sort(v.data(), v.data() + 3);
  return v;
}

double rel(double a, double b) {
  return std::abs(a - b) / std::abs(b);
}

}  // namespace

TEST(ShapesMassProperties, FineEllipsoidMatchesClosedFormWithinHalfPercent) {
  const double a = 4.11e-3, b = 6.105e-3, c = 2.415e-3;  // 8.22 x 12.21 x 4.83 mm
  const TriMesh m = make_ellipsoid(a, b, c, 128, 256);
  const MassProperties mp = compute_mass_properties(m);
  const double v = 4.0 / 3.0 * std::numbers::pi * a * b * c;
  EXPECT_LT(rel(mp.volume, v), 5e-3);
  // Per unit density: I_x = V (b^2 + c^2) / 5, etc.
  const Eigen::Vector3d expected(v * (b * b + c * c) / 5, v * (a * a + c * c) / 5,
                                 v * (a * a + b * b) / 5);
  for (int k = 0; k < 3; ++k) EXPECT_LT(rel(mp.principal_unit_density[k], expected[k]), 5e-3);
  EXPECT_LT(mp.centroid.norm(), 1e-9);
  // Modelled along its axes, the body frame is the mesh frame.
  EXPECT_LT((mp.rotation_mesh_to_body - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-9);
  // And the check would fail if the figure were wrong: a 1 % larger ellipsoid is caught.
  const MassProperties big = compute_mass_properties(make_ellipsoid(1.01 * a, b, c, 128, 256));
  EXPECT_GT(rel(big.volume, v), 5e-3);
}

TEST(ShapesMassProperties, BoxIsExact) {
  const Eigen::Vector3d s(3e-3, 5e-3, 2e-3);
  const MassProperties mp = compute_mass_properties(make_box(s));
  const double v = s.prod();
  EXPECT_NEAR(mp.volume, v, 1e-12 * v);
  const Eigen::Vector3d expected(v * (s.y() * s.y() + s.z() * s.z()) / 12,
                                 v * (s.x() * s.x() + s.z() * s.z()) / 12,
                                 v * (s.x() * s.x() + s.y() * s.y()) / 12);
  for (int k = 0; k < 3; ++k) EXPECT_LT(rel(mp.principal_unit_density[k], expected[k]), 1e-9);
}

TEST(ShapesMassProperties, RegularTetrahedronIsExact) {
  const double edge = 3.29e-3;
  const MassProperties mp = compute_mass_properties(make_regular_tetrahedron(edge));
  const double v = edge * edge * edge / (6 * std::sqrt(2.0));
  EXPECT_LT(rel(mp.volume, v), 1e-9);
  // Regular tetrahedron: isotropic, I = m a^2 / 20 about any axis through the centroid.
  for (int k = 0; k < 3; ++k) {
    EXPECT_LT(rel(mp.principal_unit_density[k], v * edge * edge / 20), 1e-9);
  }
  EXPECT_LT(mp.centroid.norm(), 1e-15);
}

TEST(ShapesMassProperties, GeneralTetrahedronMatchesTonon) {
  // Tonon 2004, J. Math. Stat. 1(1), example: corners (8.33220, -11.86875, 0.93355),
  // (0.75523, 5.00000, 16.37072), (52.61236, 5.00000, -5.38580), (2.00000, 5.00000, 3.00000);
  // volume 1873.23, centroid (15.92492, 0.78281, 3.72962), a = 43520.33257 (I_xx, unit density).
  const TriMesh m = make_tetrahedron({8.33220, -11.86875, 0.93355}, {0.75523, 5.00000, 16.37072},
                                     {52.61236, 5.00000, -5.38580}, {2.00000, 5.00000, 3.00000});
  const MassProperties mp = compute_mass_properties(m);
  EXPECT_NEAR(mp.volume, 1873.23, 0.01);
  EXPECT_NEAR(mp.centroid.x(), 15.92492, 1e-4);
  EXPECT_NEAR(mp.centroid.y(), 0.78281, 1e-4);
  EXPECT_NEAR(mp.centroid.z(), 3.72962, 1e-4);
  EXPECT_NEAR(mp.inertia_unit_density(0, 0), 43520.33257, 0.05);
  EXPECT_NEAR(mp.inertia_unit_density(1, 1), 194711.28938, 0.05);
  EXPECT_NEAR(mp.inertia_unit_density(2, 2), 191168.76173, 0.05);
  // Products of inertia: Tonon's a' = -int yz = 4417.66150, b' = 46343.16662, c' = -11996.20119;
  // the tensor holds -int (x_i x_j), so I_yz = -a'... in Tonon's sign convention a' = I_yz.
  EXPECT_NEAR(std::abs(mp.inertia_unit_density(1, 2)), 4417.66150, 0.05);
  EXPECT_NEAR(std::abs(mp.inertia_unit_density(0, 2)), 46343.16662, 0.05);
  EXPECT_NEAR(std::abs(mp.inertia_unit_density(0, 1)), 11996.20119, 0.05);
}

TEST(ShapesMassProperties, RotatedAndTranslatedMeshHasTheSamePrincipalMoments) {
  const TriMesh base = make_seed(SeedShape::horse_tooth, {}, 48, 64);
  const MassProperties mp0 = compute_mass_properties(base);
  TriMesh moved = base;
  const Eigen::Matrix3d rot = (Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()) *
                               Eigen::AngleAxisd(-1.9, Eigen::Vector3d::UnitZ()))
                                  .toRotationMatrix();
  const Eigen::Vector3d shift(12.5, -3.0, 40.0);
  moved.transform(rot, shift);
  const MassProperties mp1 = compute_mass_properties(moved);
  EXPECT_LT(rel(mp1.volume, mp0.volume), 1e-9);
  const Eigen::Vector3d s0 = sorted(mp0.principal_unit_density);
  const Eigen::Vector3d s1 = sorted(mp1.principal_unit_density);
  for (int k = 0; k < 3; ++k) EXPECT_LT(rel(s1[k], s0[k]), 1e-8);
  EXPECT_LT((mp1.centroid - (rot * mp0.centroid + shift)).norm(), 1e-9);
  // The inertia tensor is diagonal in the body frame.
  const Eigen::Matrix3d body =
      mp1.rotation_mesh_to_body * mp1.inertia_unit_density * mp1.rotation_mesh_to_body.transpose();
  EXPECT_LT((body - Eigen::Matrix3d(body.diagonal().asDiagonal())).cwiseAbs().maxCoeff(),
            1e-9 * body.diagonal().maxCoeff());
  EXPECT_NEAR(mp1.rotation_mesh_to_body.determinant(), 1.0, 1e-12);
}
