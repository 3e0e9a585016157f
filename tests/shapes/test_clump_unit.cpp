// Fast clump checks: the one-sphere case, body frame and mass bookkeeping, signed distance.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

#include "shapes/clump_fit.h"
#include "shapes/parametric.h"

using namespace seedsim::shapes;

TEST(ShapesClumpUnit, SphereMeshGivesOneSphereAtTheCentreWithTheRightRadius) {
  const double radius = 1e-3;
  TriMesh m = make_sphere(radius, 24, 48);
  const Eigen::Vector3d centre(0.02, -0.01, 0.005);
  m.transform(Eigen::Matrix3d::Identity(), centre);  // off the origin, to be found
  ClumpRequest req;
  req.name = "sphere";
  req.density = 2650;
  req.fit.spheres = 1;
  req.fit.fit_samples = 300;  // small: this test also runs under the sanitizers
  req.fidelity.surface_samples = 2000;
  req.fidelity.voxels_along_longest = 100;
  const Clump c = make_clump(m, req);
  ASSERT_EQ(c.spheres.size(), 1u);
  // Body frame origin is the mesh's centre of mass: the sphere sits there.
  EXPECT_LT(c.spheres[0].center.norm(), 1e-3 * radius);
  EXPECT_LT((c.com_in_mesh_frame - centre).norm(), 1e-3 * radius);
  EXPECT_NEAR(c.spheres[0].radius, radius, 5e-3 * radius);
  // Mass from density and the mesh volume (4/3 pi r^3 less the faceting of a 24 x 48 mesh,
  // which is 0.7 % here).
  const double v = 4.0 / 3.0 * std::numbers::pi * radius * radius * radius;
  EXPECT_NEAR(c.mass, 2650 * c.volume, 1e-12);
  EXPECT_NEAR(c.volume, v, 1e-2 * v);
  EXPECT_NEAR(c.fidelity.volume_error, 0, 0.01);
  EXPECT_LT(c.fidelity.mean_surface_deviation, 5e-3 * radius);
}

TEST(ShapesClumpUnit, DensityFromMassAndBodyFrameOfARotatedSeed) {
  TriMesh m = make_seed(SeedShape::spheroid, {}, 20, 32);
  m.scale(1e-3);  // mm -> m
  const Eigen::Matrix3d rot =
      Eigen::AngleAxisd(0.6, Eigen::Vector3d(0.3, -1, 0.5).normalized()).toRotationMatrix();
  m.transform(rot, Eigen::Vector3d(0.1, 0.2, 0.3));
  ClumpRequest req;
  req.name = "spheroid";
  req.mass = 0.31e-3;
  req.fit.spheres = 4;
  req.fit.fit_samples = 300;
  req.fit.max_iterations = 100;
  req.fit.reseed_rounds = 1;
  req.fidelity.surface_samples = 1000;
  req.fidelity.voxels_along_longest = 50;
  const Clump c = make_clump(m, req);
  EXPECT_NEAR(c.density * c.volume, 0.31e-3, 1e-12);
  EXPECT_GT(c.density, 1150);  // ~1222 kg/m^3 for the 253.8 mm^3 ellipsoid
  EXPECT_LT(c.density, 1300);
  EXPECT_EQ(c.spheres.size(), 4u);
  // The body axes are the ellipsoid's: body x, y, z are the rotated mesh x, y, z (up to sign),
  // with moments ordered accordingly (smallest about the 12.21 mm axis).
  const Eigen::Matrix3d r = c.rotation_mesh_to_body * rot;
  EXPECT_LT((r.cwiseAbs() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT(c.principal_moments.y(), c.principal_moments.x());
  EXPECT_LT(c.principal_moments.x(), c.principal_moments.z());
  // Spheres stay within the protrusion allowance of the mesh.
  EXPECT_LE(c.fidelity.max_protrusion, 1.5 * req.fit.protrusion_fraction * 4.83e-3);
}

TEST(ShapesClumpUnit, SignedDistanceToABox) {
  const TriMesh m = make_box({2, 4, 6});
  const MeshQuery q(m);
  EXPECT_NEAR(q.signed_distance({0, 0, 0}), 1.0, 1e-12);
  EXPECT_NEAR(q.signed_distance({0.5, 1.5, 0}), 0.5, 1e-12);
  EXPECT_NEAR(q.signed_distance({3, 0, 0}), -2.0, 1e-12);
  // Outside near a corner: distance to the corner, negative.
  EXPECT_NEAR(q.signed_distance({2, 3, 4}), -std::sqrt(3.0), 1e-12);
  EXPECT_NEAR(q.signed_distance({1, 2, 3}), 0.0, 1e-12);
}

TEST(ShapesClumpUnit, UnionDistanceAndMethodNames) {
  const std::vector<ClumpSphere> s = {{{0, 0, 0}, 1}, {{3, 0, 0}, 1}};
  EXPECT_NEAR(union_distance(s, {1.5, 0, 0}), 0.5, 1e-12);
  EXPECT_NEAR(union_distance(s, {0, 0, 0}), -1, 1e-12);
  for (auto m : {ClumpMethod::optimized, ClumpMethod::edt_greedy, ClumpMethod::favier,
                 ClumpMethod::ferellec_mcdowell}) {
    EXPECT_EQ(parse_clump_method(to_string(m)), m);
  }
  EXPECT_THROW(parse_clump_method("magic"), std::invalid_argument);
}

TEST(ShapesClumpUnit, UnionVolumeAndMomentsOfTwoDisjointSpheres) {
  // Fidelity's voxel integration against the closed form for two separate spheres.
  const TriMesh m = make_box({0.01, 0.004, 0.004});
  const MeshQuery q(m);
  const double r = 1.5e-3;
  const std::vector<ClumpSphere> s = {{{-3e-3, 0, 0}, r}, {{3e-3, 0, 0}, r}};
  FidelityOptions fo;
  fo.surface_samples = 100;
  fo.voxels_along_longest = 200;
  const Fidelity f = evaluate_fidelity(q, s, 1000, Eigen::Vector3d::Ones(), fo);
  const double v1 = 4.0 / 3.0 * std::numbers::pi * r * r * r;
  EXPECT_NEAR(f.union_volume, 2 * v1, 0.01 * 2 * v1);
  const double m1 = 1000 * v1;
  const double i_own = 0.4 * m1 * r * r;
  EXPECT_NEAR(f.union_principal_moments.x(), 2 * i_own, 0.02 * 2 * i_own);
  const double i_yz = 2 * (i_own + m1 * 9e-6);
  EXPECT_NEAR(f.union_principal_moments.y(), i_yz, 0.01 * i_yz);
  EXPECT_NEAR(f.union_bbox.x(), 6e-3 + 2 * r, 1e-12);
}
