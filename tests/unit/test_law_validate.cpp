// validate(): every impossible parameter is refused with a message that names its key, and
// all problems are reported at once.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "law_fixtures.h"
#include "laws/parameters.h"

namespace seedsim::law {
namespace {

std::vector<std::string> problems_of(const Material& m) {
  std::vector<std::string> out;
  validate(m, "seed", out);
  return out;
}
std::vector<std::string> problems_of(const Interaction& p) {
  std::vector<std::string> out;
  validate(p, "seed_soil", out);
  return out;
}
bool names(const std::vector<std::string>& msgs, const std::string& key) {
  for (const auto& m : msgs) {
    if (m.find(key) != std::string::npos) return true;
  }
  return false;
}

TEST(Validate, GoodParametersPass) {
  EXPECT_TRUE(problems_of(test::glass()).empty());
  EXPECT_TRUE(problems_of(test::rigid_wall()).empty());
  EXPECT_TRUE(problems_of(Interaction{}).empty());
  Interaction e;
  e.normal = NormalModel::eepa;
  e.plasticity_ratio = 0.9;
  e.surface_energy = 5.0;
  e.pull_off_force = -1e-3;
  e.restitution = 1.0;  // the closed end of (0, 1]
  EXPECT_TRUE(problems_of(e).empty());
}

TEST(Validate, MaterialProblemsNameTheKey) {
  Material m = test::glass();
  m.shear_modulus = -2e10;
  auto p = problems_of(m);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_TRUE(names(p, "seed.shear_modulus")) << p[0];
  EXPECT_TRUE(names(p, "-2e+10")) << p[0];
  for (double nu : {-1.0, 0.5, 0.7, -3.0, std::nan("")}) {
    m = test::glass();
    m.poisson_ratio = nu;
    p = problems_of(m);
    ASSERT_EQ(p.size(), 1u) << nu;
    EXPECT_TRUE(names(p, "seed.poisson_ratio")) << p[0];
  }
  m = test::glass();
  m.density = 0.0;
  EXPECT_TRUE(names(problems_of(m), "seed.density"));
}

TEST(Validate, InteractionRangesNameTheKey) {
  for (double e : {0.0, -0.2, 1.1, std::numeric_limits<double>::infinity()}) {
    Interaction p;
    p.restitution = e;
    const auto msgs = problems_of(p);
    ASSERT_EQ(msgs.size(), 1u) << e;
    EXPECT_TRUE(names(msgs, "seed_soil.restitution")) << msgs[0];
  }
  for (double lam : {1.0, 1.5, -0.1}) {
    Interaction p;
    p.normal = NormalModel::eepa;
    p.plasticity_ratio = lam;
    const auto msgs = problems_of(p);
    ASSERT_EQ(msgs.size(), 1u) << lam;
    EXPECT_TRUE(names(msgs, "seed_soil.plasticity_ratio")) << msgs[0];
  }
  Interaction p;
  p.normal = NormalModel::eepa;
  p.pull_off_force = 1e-3;  // signed: must be <= 0
  EXPECT_TRUE(names(problems_of(p), "seed_soil.pull_off_force"));
  p = Interaction{};
  p.static_friction = -0.1;
  EXPECT_TRUE(names(problems_of(p), "seed_soil.static_friction"));
}

TEST(Validate, EepaOnlyKeysAreRefusedWithHertzMindlinOneMessageEach) {
  const char* keys[] = {"pull_off_force", "surface_energy", "plasticity_ratio",     "k1",
                        "k_adh",          "slope_exponent", "tangential_multiplier"};
  for (const char* key : keys) {
    Interaction p;  // hertz-mindlin
    const std::string k = key;
    if (k == "pull_off_force") p.pull_off_force = -1e-3;
    if (k == "surface_energy") p.surface_energy = 5.0;
    if (k == "plasticity_ratio") p.plasticity_ratio = 0.5;
    if (k == "k1") p.k1_direct = 1e3;
    if (k == "k_adh") p.k_adh_direct = 1e3;
    if (k == "slope_exponent") p.slope_exponent = 1.0;
    if (k == "tangential_multiplier") p.tangential_multiplier = 0.5;
    const auto msgs = problems_of(p);
    ASSERT_EQ(msgs.size(), 1u) << key;
    EXPECT_TRUE(names(msgs, "seed_soil." + k)) << msgs[0];
    EXPECT_TRUE(names(msgs, "hertz-mindlin")) << msgs[0];
  }
}

TEST(Validate, AllProblemsAreReportedAtOnce) {
  Interaction p;
  p.normal = NormalModel::eepa;
  p.restitution = 2.0;
  p.plasticity_ratio = 1.0;
  p.surface_energy = -1.0;
  p.slope_exponent = 0.0;
  const auto msgs = problems_of(p);
  EXPECT_EQ(msgs.size(), 4u);
  for (const char* k : {"restitution", "plasticity_ratio", "surface_energy", "slope_exponent"}) {
    EXPECT_TRUE(names(msgs, std::string("seed_soil.") + k)) << k;
  }
  Material m;
  m.density = -1.0;
  m.shear_modulus = 0.0;
  m.poisson_ratio = 0.5;
  EXPECT_EQ(problems_of(m).size(), 3u);
}

TEST(Validate, KAdhAndSurfaceEnergyAreAlternatives) {
  Interaction p;
  p.normal = NormalModel::eepa;
  p.surface_energy = 5.0;
  p.k_adh_direct = 1e3;
  const auto msgs = problems_of(p);
  ASSERT_EQ(msgs.size(), 1u);
  EXPECT_TRUE(names(msgs, "seed_soil.k_adh"));
  EXPECT_TRUE(names(msgs, "seed_soil.surface_energy"));
}

}  // namespace
}  // namespace seedsim::law
