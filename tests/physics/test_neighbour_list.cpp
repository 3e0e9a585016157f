// The skin (neighbour-list) path against the per-step Bullet path and against the naive use of
// Bullet (its narrowphase and manifolds every step), and thread-count independence: the same
// contacts and forces step for step, so the same state bit for bit.
#include <gtest/gtest.h>

#include <functional>
#include <random>

#include "common/error.h"
#include "engine/settle_case.h"
#include "fixtures.h"

namespace seedsim::test {
namespace {

/// Spheres and 6-sphere clumps falling into a box with a mesh ramp and a lifting cylinder.
std::unique_ptr<World> mixed_world(double skin, int threads, bool bullet_narrowphase = false,
                                   bool partial_rebuild = true, bool tree_refit = true,
                                   bool drift_staleness = true) {
  WorldConfig cfg;
  cfg.dt = 1e-5;
  cfg.skin = skin;
  cfg.threads = threads;
  cfg.bullet_narrowphase = bullet_narrowphase;
  cfg.partial_rebuild = partial_rebuild;
  cfg.tree_refit = tree_refit;
  cfg.drift_staleness = drift_staleness;
  auto w = std::make_unique<World>(cfg);
  const int soil = w->add_type("soil", material(1e7, 0.3, 2600));
  const int seed = w->add_type("seed", material(2e7, 0.3, 1400));
  const int wall = w->add_type("wall", material(1e8, 0.3, 7800));
  law::Interaction p;
  p.restitution = 0.5;
  p.static_friction = 0.5;
  p.rolling_friction = 0.05;
  p.rolling = law::RollingModel::constant_torque;
  law::Interaction e = p;
  e.normal = law::NormalModel::eepa;
  e.plasticity_ratio = 0.4;
  e.surface_energy = 1.0;
  e.tensile_exponent = 3.0;
  e.rolling = law::RollingModel::epsd;
  w->set_interaction(soil, soil, p);
  w->set_interaction(seed, seed, p);
  w->set_interaction(soil, seed, e);
  w->set_interaction(soil, wall, p);
  w->set_interaction(seed, wall, p);
  w->add_wall(make_plane("floor", wall, Vec3::Zero(), Vec3::UnitZ()));
  w->add_wall(make_rectangle_mesh("ramp", wall, Vec3(0.01, 0.01, 0.002),
                                  Vec3(0.3, 0.1, 1).normalized(), 0.006));
  WallDef tube = make_cylinder("tube", wall, Vec3(0.01, 0.01, 0), 0.011, 0.03);
  tube.motion.segments.push_back({0.005, 1.0, Vec3(0, 0, 0.05), Vec3::Zero(), Vec3::Zero()});
  w->add_wall(tube);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 150; ++i) {
    const Vec3 x(0.01 + 0.007 * u(rng), 0.01 + 0.007 * u(rng),
                 0.004 + 0.003 * (i / 30) + 0.0005 * u(rng));
    if (i % 5 == 0) {
      BodyDef c;
      const double r = 0.7e-3;
      for (int k = 0; k < 6; ++k)
        c.spheres.push_back({Vec3((k % 3 - 1) * r, (k / 3 - 0.5) * r, 0), r});
      c.mass = 6 * 1400 * 4.0 / 3.0 * M_PI * r * r * r;
      c.inertia =
          Eigen::Vector3d(c.mass * r * r, 1.5 * c.mass * r * r, 2 * c.mass * r * r).asDiagonal();
      c.type = seed;
      c.position = x;
      c.orientation = Quat(Eigen::AngleAxisd(u(rng) * 3, Vec3(u(rng), u(rng), 1).normalized()));
      w->add_body(c);
    } else {
      w->add_body(sphere_body(0.5e-3 + 0.2e-3 * std::abs(u(rng)), 2600, soil, x));
    }
  }
  w->initialize();
  return w;
}

TEST(NeighbourList, SameContactsAndStateAsThePerStepPath) {
  auto per_step = mixed_world(0.0, 1);
  auto skin = mixed_world(0.4, 1);
  std::size_t max_contacts = 0;
  for (int k = 0; k < 4000; ++k) {
    per_step->step();
    skin->step();
    ASSERT_EQ(per_step->contact_count(), skin->contact_count()) << "step " << k;
    max_contacts = std::max(max_contacts, skin->contact_count());
    if (k % 200 == 199) {
      ASSERT_EQ(per_step->state_hash(), skin->state_hash()) << "step " << k;
    }
  }
  EXPECT_EQ(per_step->energy().balance(), skin->energy().balance());
  std::printf(
      "4000 steps: up to %zu contacts; per-step path asked Bullet %lld times, skin path %lld\n",
      max_contacts, static_cast<long long>(per_step->candidate_rebuilds()),
      static_cast<long long>(skin->candidate_rebuilds()));
  EXPECT_GT(max_contacts, 150u);
  // A violent start (overlapping spawn): the list is still reused for about half the steps.
  EXPECT_LT(skin->candidate_rebuilds(), per_step->candidate_rebuilds() * 3 / 5);
}

TEST(NeighbourList, SameContactsAndStateAsBulletsOwnNarrowphase) {
  // Bullet's compound algorithms give each touching child-sphere pair a manifold point of its
  // own; the child pairs read from them are exactly the pairs the skin path finds, step for
  // step, among clumps, spheres, a plane, a mesh ramp and a moving cylinder.
  auto naive = mixed_world(0.0, 1, true);
  auto skin = mixed_world(0.4, 1);
  std::size_t max_contacts = 0, clump_clump = 0, clump_sphere = 0;
  for (int k = 0; k < 3000; ++k) {
    naive->step();
    skin->step();
    ASSERT_EQ(naive->contact_count(), skin->contact_count()) << "step " << k;
    max_contacts = std::max(max_contacts, skin->contact_count());
    for (const ContactRecord& r : naive->contacts()) {
      if (r.key.is_wall()) continue;
      const bool ca = naive->sphere_count(static_cast<int>(r.key.body_a)) > 1;
      const bool cb = naive->sphere_count(static_cast<int>(r.key.body_b)) > 1;
      clump_clump += ca && cb;
      clump_sphere += ca != cb;
    }
    if (k % 200 == 199) {
      ASSERT_EQ(naive->state_hash(), skin->state_hash()) << "step " << k;
    }
  }
  EXPECT_EQ(naive->state_hash(), skin->state_hash());
  std::printf(
      "naive Bullet path: up to %zu contacts; contact-steps of clump-clump child pairs %zu, "
      "clump-sphere %zu\n",
      max_contacts, clump_clump, clump_sphere);
  EXPECT_GT(max_contacts, 150u);
  // Both of Bullet's compound algorithms took part (compound-compound, compound-convex).
  EXPECT_GT(clump_clump, 100u);
  EXPECT_GT(clump_sphere, 1000u);
}

TEST(NeighbourList, PartialRebuildGivesTheSameContactsAndState) {
  // Asking Bullet again only for the bodies that moved (each pair kept as long as neither of
  // its bodies has moved half the skin since it was asked for) against rebuilding the whole
  // list: the same contacts step for step, the same state bit for bit, on one thread and two.
  auto whole = mixed_world(0.4, 1, false, false);
  auto partial = mixed_world(0.4, 1, false, true);
  auto partial2 = mixed_world(0.4, 2, false, true);
  for (int k = 0; k < 6000; ++k) {
    whole->step();
    partial->step();
    partial2->step();
    ASSERT_EQ(whole->contact_count(), partial->contact_count()) << "step " << k;
    ASSERT_EQ(whole->contact_count(), partial2->contact_count()) << "step " << k;
    if (k % 200 == 199) {
      ASSERT_EQ(whole->state_hash(), partial->state_hash()) << "step " << k;
      ASSERT_EQ(whole->state_hash(), partial2->state_hash()) << "step " << k;
    }
  }
  EXPECT_EQ(whole->energy().balance(), partial->energy().balance());
  const std::int64_t n = partial->partial_rebuilds();
  const auto bodies = static_cast<std::int64_t>(partial->body_count());
  std::printf(
      "6000 steps: whole rebuilds %lld; with partial ones %lld rebuilds, %lld partial, "
      "%.1f of %lld bodies refreshed by each\n",
      static_cast<long long>(whole->candidate_rebuilds()),
      static_cast<long long>(partial->candidate_rebuilds()), static_cast<long long>(n),
      n > 0 ? static_cast<double>(partial->refreshed_bodies()) / static_cast<double>(n) : 0.0,
      static_cast<long long>(bodies));
  EXPECT_EQ(whole->partial_rebuilds(), 0);
  EXPECT_EQ(partial->partial_rebuilds(), partial2->partial_rebuilds());
  // Both kinds ran: partial rebuilds for the bodies that moved, whole ones for the lifting
  // cylinder; a partial one refreshes at most a quarter of the bodies.
  EXPECT_GT(n, 20);
  EXPECT_LT(n, partial->candidate_rebuilds());
  EXPECT_LE(partial->refreshed_bodies(), n * bodies / 4);
}

TEST(NeighbourList, TreeRefitGivesTheSameContactsAndState) {
  // A whole rebuild that refits Bullet's AABB tree (and builds it anew once refits have
  // doubled its cost) against one that moves each leaf as btDbvtBroadphase does: the same
  // contacts step for step, the same state bit for bit, on the skin path (whole and partial
  // rebuilds) and on the per-step path, which refits every step. (The candidate lists may
  // differ by pairs that cannot touch before the next rebuild: a static wall's leaf is padded
  // by the broadphase padding alone, and a moved leaf by Bullet's margin as well, so a sphere
  // just outside half the skin of a mesh wall can be a candidate on one path and not the other.)
  for (const double skin : {0.4, 0.0}) {
    auto moved = mixed_world(skin, 1, false, true, false);
    auto refit = mixed_world(skin, 1, false, true, true);
    const int steps = skin > 0 ? 6000 : 1500;
    for (int k = 0; k < steps; ++k) {
      moved->step();
      refit->step();
      ASSERT_EQ(moved->contact_count(), refit->contact_count()) << "skin " << skin << " step " << k;
      if (k % 200 == 199) {
        ASSERT_EQ(moved->state_hash(), refit->state_hash()) << "skin " << skin << " step " << k;
      }
    }
    EXPECT_EQ(moved->state_hash(), refit->state_hash());
    EXPECT_EQ(moved->energy().balance(), refit->energy().balance());
    std::printf("skin %.1f, %d steps: %lld rebuilds, the tree built anew %d times\n", skin, steps,
                static_cast<long long>(refit->candidate_rebuilds()), refit->tree_builds());
    EXPECT_EQ(moved->tree_builds(), 0);
    EXPECT_GE(refit->tree_builds(), 1);  // at least once, when the world was built
  }
}

TEST(NeighbourList, DriftCriterionGivesTheSameContactsAndState) {
  // Keeping the list while the spheres' relative displacements allow it, against asking
  // Bullet again once any sphere has moved half the skin: the same contacts step for step and
  // the same state bit for bit, among clumps, spheres, a plane, a mesh ramp and a lifting
  // cylinder, on one thread and two.
  auto fastest = mixed_world(0.4, 1, false, true, true, false);
  auto drift = mixed_world(0.4, 1);
  auto drift2 = mixed_world(0.4, 2);
  for (int k = 0; k < 6000; ++k) {
    fastest->step();
    drift->step();
    drift2->step();
    ASSERT_EQ(fastest->contact_count(), drift->contact_count()) << "step " << k;
    ASSERT_EQ(fastest->contact_count(), drift2->contact_count()) << "step " << k;
    if (k % 200 == 199) {
      ASSERT_EQ(fastest->state_hash(), drift->state_hash()) << "step " << k;
      ASSERT_EQ(fastest->state_hash(), drift2->state_hash()) << "step " << k;
    }
  }
  EXPECT_EQ(fastest->energy().balance(), drift->energy().balance());
  std::printf("6000 steps: %lld rebuilds by the fastest sphere, %lld with the drift criterion\n",
              static_cast<long long>(fastest->candidate_rebuilds()),
              static_cast<long long>(drift->candidate_rebuilds()));
  EXPECT_EQ(drift->candidate_rebuilds(), drift2->candidate_rebuilds());
  EXPECT_LE(drift->candidate_rebuilds(), fastest->candidate_rebuilds());
}

/// A world without gravity for spheres in flight: types soil (0) and wall (1).
std::unique_ptr<World> weightless_world(double skin, bool drift) {
  WorldConfig cfg;
  cfg.dt = 1e-5;
  cfg.gravity = Vec3::Zero();
  cfg.skin = skin;
  cfg.drift_staleness = drift;
  auto w = std::make_unique<World>(cfg);
  const int soil = w->add_type("soil", material(1e7, 0.3, 2600));
  const int wall = w->add_type("wall", material(1e8, 0.3, 7800));
  law::Interaction p;
  p.restitution = 0.5;
  p.static_friction = 0.5;
  w->set_interaction(soil, soil, p);
  w->set_interaction(soil, wall, p);
  return w;
}

struct FirstTouch {
  int step = -1;
  std::int64_t fastest_lists = 0, drift_lists = 0;  ///< asked for until then
};

/// Steps the per-step path, the fastest-sphere rule and the drift criterion side by side with
/// the same contacts every step: the first step `touched` holds and the lists asked for by then.
FirstTouch side_by_side(World& per_step, World& fastest, World& drift, int steps,
                        const std::function<bool(const World&)>& touched) {
  FirstTouch t;
  for (int k = 0; k < steps; ++k) {
    per_step.step();
    fastest.step();
    drift.step();
    EXPECT_EQ(per_step.contact_count(), drift.contact_count()) << "step " << k;
    EXPECT_EQ(per_step.contact_count(), fastest.contact_count()) << "step " << k;
    if (per_step.contact_count() != drift.contact_count()) break;
    if (t.step < 0 && touched(drift)) {
      t = {k, fastest.candidate_rebuilds(), drift.candidate_rebuilds()};
    }
  }
  EXPECT_EQ(per_step.state_hash(), drift.state_hash());
  std::printf("first touch at step %d; lists until then %lld (fastest sphere), %lld (drift)\n",
              t.step, static_cast<long long>(t.fastest_lists),
              static_cast<long long>(t.drift_lists));
  return t;
}

TEST(NeighbourList, ABlockMovingAsAWholeKeepsItsListUntilItMeetsTheFloor) {
  // A 5 x 5 x 5 block of spheres 0.15 mm apart (within the skin, 0.2 mm) flies without
  // gravity at 0.5 m/s down and 0.1 m/s across onto a plane 2.5 mm below it: 5 um a step,
  // so the fastest sphere passes half the skin every 20 steps. Moving as a whole, no unlisted
  // pair closes and the list is kept until the first sphere touches the floor; from there on
  // the same contacts, step for step, as the per-step path.
  auto block = [](double skin, bool drift) {
    auto w = weightless_world(skin, drift);
    w->add_wall(make_plane("floor", 1, Vec3::Zero(), Vec3::UnitZ()));
    const double r = 0.5e-3, pitch = 2 * r + 0.15e-3;
    for (int i = 0; i < 125; ++i) {
      BodyDef b = sphere_body(r, 2600, 0,
                              Vec3((i % 5) * pitch, (i / 5 % 5) * pitch, 3e-3 + (i / 25) * pitch));
      b.velocity = Vec3(0.1, 0, -0.5);
      w->add_body(b);
    }
    w->initialize();
    return w;
  };
  const FirstTouch t = side_by_side(*block(0.0, false), *block(0.4, false), *block(0.4, true), 800,
                                    [](const World& w) {
                                      for (std::size_t i = 0; i < w.contact_count(); ++i)
                                        if (w.contact_key(i).is_wall()) return true;
                                      return false;
                                    });
  EXPECT_NEAR(t.step, 500, 2);  // 2.5 mm at 5 um a step
  // The list of the start, and the one that finds the floor.
  EXPECT_EQ(t.drift_lists, 2);
  EXPECT_GE(t.fastest_lists, 24);
}

TEST(NeighbourList, TwoBlocksFlyingHeadOnAreFoundAtTheirFirstTouch) {
  // Two 4 x 4 x 4 blocks, 20 mm apart along x, fly at each other at 0.5 m/s each, without
  // gravity or walls. Each keeps its list as a whole, and the pairs between them are many
  // cells apart: what finds their first touch is the check that the layers of cells two or
  // more apart still lie a diameter apart along x. The same contacts as the per-step path,
  // step for step.
  auto blocks = [](double skin, bool drift) {
    auto w = weightless_world(skin, drift);
    const double r = 0.5e-3, pitch = 2 * r + 0.15e-3, span = 3 * pitch + 2 * r;
    for (int side = 0; side < 2; ++side)
      for (int i = 0; i < 64; ++i) {
        const Vec3 x((i % 4) * pitch + side * (span + 20e-3), (i / 4 % 4) * pitch,
                     (i / 16) * pitch);
        BodyDef b = sphere_body(r, 2600, 0, x);
        b.velocity = Vec3(side == 0 ? 0.5 : -0.5, 0, 0);
        w->add_body(b);
      }
    w->initialize();
    return w;
  };
  // The blocks' own spheres do not touch: the first contact is between the blocks.
  const FirstTouch t = side_by_side(*blocks(0.0, false), *blocks(0.4, false), *blocks(0.4, true),
                                    2300, [](const World& w) { return w.contact_count() > 0; });
  EXPECT_NEAR(t.step, 2000, 2);  // 20 mm closed at 10 um a step
  EXPECT_EQ(t.drift_lists, 2);
  EXPECT_GE(t.fastest_lists, 90);
}

TEST(NeighbourList, DriftCriterionAsksLessOftenOnASettlingBed) {
  // settle-1k: the same state, fewer lists.
  SettleCase c;
  auto run = [&](bool drift) {
    WorldConfig cfg = settle_config(c, ContactMode::dem);
    cfg.drift_staleness = drift;
    auto w = std::make_unique<World>(cfg);
    build_settle_case(*w, c);
    w->initialize();
    w->run(6000);
    return std::make_pair(w->state_hash(), w->candidate_rebuilds());
  };
  const auto fastest = run(false), drift = run(true);
  std::printf("settle-1k, 6000 steps: %lld rebuilds by the fastest sphere, %lld with drift\n",
              static_cast<long long>(fastest.second), static_cast<long long>(drift.second));
  EXPECT_EQ(fastest.first, drift.first);
  EXPECT_LT(drift.second, fastest.second);
}

TEST(NeighbourList, BulletNarrowphaseNeedsZeroSkin) {
  WorldConfig cfg;
  cfg.dt = 1e-5;
  cfg.bullet_narrowphase = true;  // skin stays 0.4
  World w(cfg);
  const int soil = w.add_type("soil", material(1e7, 0.3, 2600));
  w.set_interaction(soil, soil, law::Interaction{});
  w.add_body(sphere_body(1e-3, 2600, soil, Vec3::Zero()));
  try {
    w.initialize();
    FAIL() << "a skin with bullet_narrowphase was accepted";
  } catch (const ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("bullet_narrowphase"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("skin"), std::string::npos) << e.what();
  }
}

TEST(NeighbourList, ResultsDoNotDependOnTheThreadCount) {
  auto one = mixed_world(0.4, 1);
  auto two = mixed_world(0.4, 2);
  one->run(3000);
  two->run(3000);
  EXPECT_EQ(one->state_hash(), two->state_hash());
}

TEST(NeighbourList, SettleCaseIsThreadIndependentAndMatchesThePerStepPath) {
  // settle-1k: enough candidates for the blocked parallel narrowphase.
  SettleCase c;
  auto run = [&](double skin, int threads) {
    WorldConfig cfg = settle_config(c, ContactMode::dem);
    cfg.skin = skin;
    cfg.threads = threads;
    auto w = std::make_unique<World>(cfg);
    build_settle_case(*w, c);
    w->initialize();
    w->run(1500);
    EXPECT_GT(w->candidate_count(), 512u);  // several 256-candidate blocks
    return std::make_pair(w->state_hash(), w->contact_count());
  };
  const auto per_step = run(0.0, 1);
  const auto one = run(0.4, 1);
  const auto two = run(0.4, 2);
  EXPECT_EQ(one, two);
  EXPECT_EQ(one, per_step);
  EXPECT_GT(one.second, 500u);
}

}  // namespace
}  // namespace seedsim::test
