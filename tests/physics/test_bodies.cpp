// Clumps at rest, the incline, rolling resistance, the broadphase neighbour count, and
// objectivity of whole-world results (body order, rigid rotation).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "fixtures.h"

namespace seedsim::test {
namespace {

/// A flat clump: a 5 x 2 grid of spheres of radius r, spacing 1.5 r, in the body x-y plane.
BodyDef flat_clump(double r, double density, int type, const Vec3& pos) {
  BodyDef b;
  double m = 0.0;
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
  const double ms = density * 4.0 / 3.0 * M_PI * r * r * r;  // lumped per sphere (the test
  // only needs a consistent mass and inertia, not the union's exact volume)
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 2; ++j) {
      const Vec3 c((i - 2) * 1.5 * r, (j - 0.5) * 1.5 * r, 0.0);
      b.spheres.push_back({c, r});
      m += ms;
      inertia += ms * (c.squaredNorm() * Eigen::Matrix3d::Identity() - c * c.transpose()) +
                 Eigen::Matrix3d::Identity() * 0.4 * ms * r * r;
    }
  }
  b.mass = m;
  b.inertia = inertia;
  b.type = type;
  b.position = pos;
  return b;
}

struct Common {
  WorldConfig cfg;
  law::Interaction p;
  Common() {
    p.restitution = 0.3;
    p.static_friction = 0.5;
    p.rolling = law::RollingModel::none;
  }
};

TEST(Clump, RestsOnPlateWithEveryChildContact) {
  Common s;
  World w(s.cfg);
  const int seed = w.add_type("seed", material(5e7, 0.3, 1400));
  const int plate = w.add_type("plate", material(2e11, 0.3, 7800));
  w.set_interaction(seed, plate, s.p);
  const double r = 1e-3;
  w.add_body(flat_clump(r, 1400, seed, Vec3(0, 0, r + 2e-6)));
  w.add_wall(make_plane("plate", plate, Vec3::Zero(), Vec3::UnitZ()));
  w.initialize();
  w.run(static_cast<long>(0.05 / w.dt()));
  const double weight = w.mass(0) * 9.81;
  EXPECT_EQ(w.contact_count(), 10u) << "every child sphere touches the plate";
  double fn = 0.0;
  for (const ContactRecord& c : w.contacts()) fn += c.normal_force;
  std::printf(
      "clump on plate: %zu contacts, sum of normal forces / weight - 1 = %.3e, |v| = %.3e\n",
      w.contact_count(), fn / weight - 1, w.velocity(0).norm());
  EXPECT_NEAR(fn / weight, 1.0, 0.005);
}

TEST(Clump, RestsOnSoilBedWithEveryChildContact) {
  Common s;
  World w(s.cfg);
  const int seed = w.add_type("seed", material(5e7, 0.3, 1400));
  const int soil = w.add_type("soil", material(1e7, 0.3, 2600));
  w.set_interaction(seed, soil, s.p);
  const double r = 1e-3;
  // A bed of fixed soil spheres, one under each child, touching nothing else.
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 2; ++j) {
      BodyDef g = sphere_body(r, 2600, soil, Vec3((i - 2) * 1.5 * r, (j - 0.5) * 1.5 * r, -r));
      g.motion = BodyMotion::fixed;
      w.add_body(g);
    }
  }
  const int clump = w.add_body(flat_clump(r, 1400, seed, Vec3(0, 0, r + 2e-6)));
  w.initialize();
  w.run(static_cast<long>(0.05 / w.dt()));
  EXPECT_EQ(w.contact_count(), 10u);
  double fn = 0.0;
  for (const ContactRecord& c : w.contacts()) fn += c.normal_force;
  const double weight = w.mass(clump) * 9.81;
  std::printf("clump on soil bed: %zu contacts, sum/weight - 1 = %.3e\n", w.contact_count(),
              fn / weight - 1);
  EXPECT_NEAR(fn / weight, 1.0, 0.005);
}

/// Flat clump on a plane tilted by theta about y; returns the displacement along the slope
/// after t_end and the fitted acceleration.
struct SlideResult {
  double distance, acceleration;
};
SlideResult slide(double theta, double mu, double t_end) {
  Common s;
  s.p.static_friction = mu;
  World w(s.cfg);
  const int seed = w.add_type("seed", material(5e7, 0.3, 1400));
  const int tray = w.add_type("tray", material(2e11, 0.3, 7800));
  w.set_interaction(seed, tray, s.p);
  const double r = 1e-3;
  const Vec3 n(std::sin(theta), 0, std::cos(theta));
  const Vec3 down_slope(std::cos(theta), 0, -std::sin(theta));
  BodyDef c = flat_clump(r, 1400, seed, n * (r - 2.2e-6));  // near its equilibrium overlap
  c.orientation = Quat::FromTwoVectors(Vec3::UnitZ(), n);
  w.add_body(c);
  w.add_wall(make_plane("tray", tray, Vec3::Zero(), n));
  w.initialize();
  const Vec3 x0 = w.position(0);
  // Fit s(t) = s0 + v0 t + a t^2 / 2 over the second half (after the first impact settles).
  std::vector<double> ts, ss;
  const long steps = static_cast<long>(t_end / w.dt());
  for (long k = 0; k < steps; ++k) {
    w.step();
    if (k > steps / 2 && k % 50 == 0) {
      ts.push_back(w.time());
      ss.push_back((w.position(0) - x0).dot(down_slope));
    }
  }
  Eigen::MatrixXd A(ts.size(), 3);
  Eigen::VectorXd y(ts.size());
  for (std::size_t i = 0; i < ts.size(); ++i) {
    A(i, 0) = 1;
    A(i, 1) = ts[i];
    A(i, 2) = 0.5 * ts[i] * ts[i];
    y(i) = ss[i];
  }
  const Eigen::Vector3d coef = A.colPivHouseholderQr().solve(y);
  return {(w.position(0) - x0).dot(down_slope), coef(2)};
}

TEST(Incline, StaysAtRestBelowFrictionAngle) {
  const double mu = 0.4;
  const double theta = std::atan(mu) - 2.0 * M_PI / 180;  // 2 degrees below
  const SlideResult r = slide(theta, mu, 0.1);
  std::printf("incline %.2f deg < atan(mu): moved %.3e m\n", theta * 180 / M_PI, r.distance);
  EXPECT_LT(std::abs(r.distance), 1e-6);  // creep of the tangential springs only (< 1 um)
}

TEST(Incline, SlidesWithCoulombAcceleration) {
  const double mu = 0.3;
  const double theta = 30.0 * M_PI / 180;
  const SlideResult r = slide(theta, mu, 0.1);
  const double a = 9.81 * (std::sin(theta) - mu * std::cos(theta));
  std::printf("incline 30 deg, mu 0.3: a = %.5f m/s^2, expected %.5f (err %.3g%%)\n",
              r.acceleration, a, 100 * (r.acceleration / a - 1));
  EXPECT_NEAR(r.acceleration / a, 1.0, 0.01);
}

/// A sphere rolling without slip on a stiff floor under a constant rolling torque
/// mu_r F_n R stops after 7 v0^2 / (10 mu_r g): m a = -F_t, (2/5) m R^2 alpha = F_t R - mu_r m g R
/// with a = alpha R gives a = -(5/7) mu_r g. Both constant-torque models reduce to it against a
/// static wall (the relative-omega one with R* = R, the own-omega one with its arm R - delta/2).
double rolling_stop_ratio(law::RollingModel model) {
  WorldConfig cfg;
  World w(cfg);
  const int ball = w.add_type("ball", material(1e7, 0.3, 2600));
  const int floor = w.add_type("floor", material(2e11, 0.3, 7800));
  law::Interaction p;
  p.restitution = 0.5;
  p.static_friction = 0.5;
  p.rolling_friction = 0.05;
  p.rolling = model;
  w.set_interaction(ball, floor, p);
  const double r = 2e-3, v0 = 0.2;
  // Start at its static overlap so no bounce disturbs the roll.
  const double m = 2600 * 4.0 / 3.0 * M_PI * r * r * r;
  const double e_star = 1e7 / (1 - 0.09) * 1.0;  // floor 20000x stiffer: its term is 5e-5 of this
  const double e_eff = 1.0 / (1.0 / e_star + (1 - 0.09) / 2e11);
  const double d_static = std::pow(m * 9.81 / (4.0 / 3.0 * e_eff * std::sqrt(r)), 2.0 / 3.0);
  BodyDef b = sphere_body(r, 2600, ball, Vec3(0, 0, r - d_static));
  b.velocity = Vec3(v0, 0, 0);
  b.angular_velocity = Vec3(0, v0 / (r - d_static / 2), 0);  // rolling without slip
  w.add_body(b);
  w.add_wall(make_plane("floor", floor, Vec3::Zero(), Vec3::UnitZ()));
  w.initialize();
  const double x0 = w.position(0).x();
  long k = 0;
  while (w.velocity(0).x() > 1e-4 * v0 && k < 10000000) {
    w.step();
    ++k;
  }
  const double s = w.position(0).x() - x0;
  const double expected = 7 * v0 * v0 / (10 * 0.05 * 9.81);
  std::printf("rolling stop (%s): %.5f m, expected 7 v0^2/(10 mu_r g) = %.5f m (err %.3g%%)\n",
              law::to_string(model), s, expected, 100 * (s / expected - 1));
  return s / expected;
}

TEST(Rolling, ConstantTorqueStoppingDistance) {
  EXPECT_NEAR(rolling_stop_ratio(law::RollingModel::constant_torque), 1.0, 0.02);
}

TEST(Rolling, RelativeCdtStoppingDistance) {
  EXPECT_NEAR(rolling_stop_ratio(law::RollingModel::relative_cdt), 1.0, 0.02);
}

TEST(Broadphase, CandidatePairsNearTrueAabbOverlaps) {
  // 10,000 spheres of 1 mm radius on a 1.9 mm lattice (25 x 20 x 20): each sphere's tight
  // AABB overlaps its 26 lattice neighbours' (|dx|, |dy|, |dz| <= 1.9 mm < 2 mm) and nothing
  // else. Bullet's defaults would pad every AABB by 7 cm and pair nearly everything.
  WorldConfig cfg;
  cfg.gravity.setZero();
  World w(cfg);
  const int soil = w.add_type("soil", material(1e7, 0.3, 2600));
  w.set_interaction(soil, soil, elastic(0.5));
  const double r = 1e-3, a = 1.9e-3;
  std::vector<Vec3> centres;
  for (int i = 0; i < 25; ++i)
    for (int j = 0; j < 20; ++j)
      for (int k = 0; k < 20; ++k) centres.emplace_back(i * a, j * a, k * a);
  for (const Vec3& c : centres) w.add_body(sphere_body(r, 2600, soil, c));
  w.initialize();
  // True count of overlapping tight AABBs.
  std::size_t truth = 0;
  for (std::size_t i = 0; i < centres.size(); ++i) {
    for (std::size_t j = i + 1; j < centres.size(); ++j) {
      const Vec3 d = (centres[i] - centres[j]).cwiseAbs();
      if (d.x() < 2 * r && d.y() < 2 * r && d.z() < 2 * r) ++truth;
    }
  }
  const std::size_t candidates = w.candidate_pair_count();
  std::printf("broadphase: %zu candidate pairs, %zu true AABB overlaps (ratio %.3f)\n", candidates,
              truth, static_cast<double>(candidates) / truth);
  EXPECT_GE(candidates, truth);
  EXPECT_LE(candidates, 2 * truth);
  // Face neighbours overlap by 0.1 mm: (24*20*20) + 2 (25*19*20) contacts, found exactly.
  EXPECT_EQ(w.contact_count(), 28600u);
}

/// Three spheres colliding obliquely with friction, spin and rolling friction, gravity on.
std::vector<Vec3> three_body_run(const Eigen::Matrix3d& rot, bool reversed) {
  WorldConfig cfg;
  cfg.gravity = rot * Vec3(0, 0, -9.81);
  cfg.dt = 2e-6;
  World w(cfg);
  const int t = w.add_type("grain", material(1e7, 0.3, 2600));
  law::Interaction p;
  p.restitution = 0.6;
  p.static_friction = 0.4;
  p.rolling_friction = 0.05;
  p.rolling = law::RollingModel::epsd;
  w.set_interaction(t, t, p);
  const double r = 1e-3;
  std::vector<BodyDef> defs;
  for (int i = 0; i < 3; ++i) {
    BodyDef b =
        sphere_body(r * (1 + 0.2 * i), 2600, t, rot * Vec3(i * 2.1e-3, 0.3e-3 * i, 0.1e-3 * i * i));
    b.velocity = rot * Vec3(i == 0 ? 0.3 : -0.1 * i, 0.02 * i, -0.05);
    b.angular_velocity = rot * Vec3(10.0 * i, -5.0, 3.0);
    defs.push_back(b);
  }
  if (reversed) std::reverse(defs.begin(), defs.end());
  for (const BodyDef& b : defs) w.add_body(b);
  w.run(3000);
  std::vector<Vec3> out;
  for (int i = 0; i < 3; ++i) out.push_back(w.position(i));
  out.push_back(w.velocity(0));
  if (reversed) std::reverse(out.begin(), out.begin() + 3);
  return out;
}

TEST(Objectivity, BodyOrderDoesNotChangeTheResult) {
  const auto a = three_body_run(Eigen::Matrix3d::Identity(), false);
  const auto b = three_body_run(Eigen::Matrix3d::Identity(), true);
  for (int i = 0; i < 3; ++i) EXPECT_LT((a[i] - b[i]).norm(), 1e-12) << "body " << i;
}

TEST(Objectivity, RotatedWorldGivesRotatedResult) {
  const Eigen::Matrix3d rot = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  const auto a = three_body_run(Eigen::Matrix3d::Identity(), false);
  const auto b = three_body_run(rot, false);
  for (int i = 0; i < 3; ++i) EXPECT_LT((rot * a[i] - b[i]).norm(), 1e-11) << "body " << i;
}

TEST(Clump, TorqueFreeAsymmetricTopConservesEnergyAndMomentum) {
  // Gyroscopic term: an asymmetric clump spinning near its intermediate axis tumbles; kinetic
  // energy and angular momentum must stay constant.
  WorldConfig cfg;
  cfg.gravity.setZero();
  cfg.dt = 1e-5;
  World w(cfg);
  const int t = w.add_type("seed", material(5e7, 0.3, 1400));
  w.set_interaction(t, t, elastic());
  BodyDef b = flat_clump(1e-3, 1400, t, Vec3::Zero());
  b.angular_velocity = Vec3(0.1, 50.0, 0.2);
  const int id = w.add_body(b);
  w.initialize();
  auto momentum = [&] {
    const Eigen::Matrix3d R = w.orientation(id).toRotationMatrix();
    return Vec3(R * w.principal_moments(id).asDiagonal() * R.transpose() * w.angular_velocity(id));
  };
  const double e0 = w.kinetic_energy();
  const Vec3 L0 = momentum();
  double max_dev = 0.0;
  for (int k = 0; k < 20000; ++k) {
    w.step();
    max_dev = std::max(max_dev, (w.angular_velocity(id) - b.angular_velocity).norm());
  }
  std::printf("torque-free top: energy drift %.3e, |L| drift %.3e, max |w - w0| %.3g rad/s\n",
              w.kinetic_energy() / e0 - 1, (momentum() - L0).norm() / L0.norm(), max_dev);
  EXPECT_GT(max_dev, 10.0);  // it does tumble (intermediate-axis instability)
  EXPECT_LT(std::abs(w.kinetic_energy() / e0 - 1), 1e-4);
  EXPECT_LT((momentum() - L0).norm() / L0.norm(), 1e-12);
}

}  // namespace
}  // namespace seedsim::test
