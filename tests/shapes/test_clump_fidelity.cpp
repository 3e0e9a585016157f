// Clump fitting on the shipped seed meshes: fidelity improves with N, the horse-tooth target at
// N = 20, and the optimised method beats the public baselines at the same N.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "shapes/clump_fit.h"
#include "shapes/mesh_io.h"

using namespace seedsim::shapes;

namespace {

TriMesh shipped(const std::string& name) {
  return read_mesh(std::filesystem::path(SEEDSIM_SOURCE_DIR) / "meshes" / (name + ".stl"),
                   {LengthUnit::millimetre, false})
      .mesh;
}

Clump fit(const TriMesh& m, int n, ClumpMethod method = ClumpMethod::optimized) {
  ClumpRequest req;
  req.name = "test";
  req.mass = 0.31e-3;
  req.fit.spheres = n;
  req.fit.method = method;
  return make_clump(m, req);
}

}  // namespace

TEST(ShapesClumpFidelity, ImprovesAsNGrowsOnEveryShippedSeedShape) {
  for (const char* name : {"horse_tooth", "truncated_pyramid", "ellipsoid_cone", "spheroid"}) {
    SCOPED_TRACE(name);
    const TriMesh m = shipped(name);
    double last_mean = INFINITY, last_max = INFINITY, last_vol = INFINITY;
    for (int n : {5, 10, 20, 40}) {
      const Fidelity f = fit(m, n).fidelity;
      std::printf("%s N=%d: volume %+.2f %%, mean %.3f mm, max %.3f mm, bbox %.3f mm\n", name, n,
                  100 * f.volume_error, 1e3 * f.mean_surface_deviation,
                  1e3 * f.max_surface_deviation, 1e3 * f.max_bbox_error());
      EXPECT_EQ(f.sphere_count, n);
      EXPECT_LT(f.mean_surface_deviation, last_mean);
      EXPECT_LT(f.max_surface_deviation, last_max * 1.05);  // max is noisier: 5 % slack
      // Volume error shrinks in size, 0.5 % slack for shapes already near zero.
      EXPECT_LT(std::abs(f.volume_error), last_vol + 0.005);
      last_mean = f.mean_surface_deviation;
      last_max = f.max_surface_deviation;
      last_vol = std::abs(f.volume_error);
    }
  }
}

TEST(ShapesClumpFidelity, HorseToothMeetsTheTargetAtTwentySpheres) {
  const Fidelity f = fit(shipped("horse_tooth"), 20).fidelity;
  EXPECT_LT(std::abs(f.volume_error), 0.05);
  EXPECT_LT(f.mean_surface_deviation, 0.15e-3);
  for (int k = 0; k < 3; ++k) EXPECT_LT(std::abs(f.union_bbox[k] - f.mesh_bbox[k]), 0.3e-3);
}

TEST(ShapesClumpFidelity, OptimisedBeatsTheBaselinesAtTheSameN) {
  const TriMesh m = shipped("horse_tooth");
  const Fidelity ours = fit(m, 20).fidelity;
  for (auto base : {ClumpMethod::favier, ClumpMethod::edt_greedy, ClumpMethod::ferellec_mcdowell}) {
    SCOPED_TRACE(to_string(base));
    const Fidelity b = fit(m, 20, base).fidelity;
    EXPECT_LT(ours.mean_surface_deviation, b.mean_surface_deviation);
    EXPECT_LT(std::abs(ours.volume_error), std::abs(b.volume_error));
    EXPECT_LT(ours.max_moment_error(), b.max_moment_error());
  }
}

TEST(ShapesClumpFidelity, SmallestNMeetingATargetIsFound) {
  const TriMesh m = shipped("spheroid");
  ClumpRequest req;
  req.name = "spheroid";
  req.mass = 0.31e-3;
  FidelityTarget target;  // 5 % volume, 0.15 mm mean deviation, 0.3 mm bbox
  std::vector<Fidelity> tried;
  const Clump c = make_clump_to_target(m, req, target, 30, &tried);
  ASSERT_FALSE(tried.empty());
  EXPECT_TRUE(target.met(c.fidelity));
  for (std::size_t i = 0; i + 1 < tried.size(); ++i) EXPECT_FALSE(target.met(tried[i]));
  EXPECT_EQ(c.fidelity.sphere_count, static_cast<int>(tried.size()));
}
