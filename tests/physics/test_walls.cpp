// Walls: mesh, box and open cylinder against the analytic plane; kinematic walls (lift and
// tilt); Bullet's default-contact mode with the same parameters; HDF5 output of a run.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "engine/output.h"
#include "fixtures.h"
#include "io/trajectory_reader.h"
#include "laws/time_step.h"

namespace seedsim::test {
namespace {

law::Interaction grain_wall() {
  law::Interaction p;
  p.restitution = 0.6;
  p.static_friction = 0.3;
  p.rolling_friction = 0.05;
  p.rolling = law::RollingModel::constant_torque;
  return p;
}

/// A sphere thrown at an angle onto a horizontal floor of the given kind; returns its states.
std::vector<Vec3> throw_onto(const WallDef& floor, std::size_t* max_contacts = nullptr) {
  WorldConfig cfg;
  cfg.dt = 2e-6;
  World w(cfg);
  const int s = w.add_type("grain", material(1e7, 0.3, 2600));
  const int f = w.add_type("floor", material(1e9, 0.3, 7800));
  w.set_interaction(s, f, grain_wall());
  WallDef def = floor;
  def.type = f;
  w.add_wall(def);
  BodyDef b = sphere_body(1e-3, 2600, s, Vec3(-0.3e-3, 0.2e-3, 1.2e-3));
  b.velocity = Vec3(0.15, 0.05, -0.2);
  b.angular_velocity = Vec3(3, -20, 1);
  w.add_body(b);
  std::vector<Vec3> out;
  std::size_t most = 0;
  for (int k = 0; k < 20000; ++k) {
    w.step();
    most = std::max(most, w.contact_count());
    if (k % 1000 == 999) {
      out.push_back(w.position(0));
      out.push_back(w.angular_velocity(0));
    }
  }
  if (max_contacts) *max_contacts = most;
  return out;
}

TEST(Walls, MeshBoxAndPlaneGiveTheSameBounceAndRoll) {
  const auto plane = throw_onto(make_plane("p", 0, Vec3::Zero(), Vec3::UnitZ()));
  std::size_t mesh_contacts = 0;
  // The rectangle's diagonal runs under the sphere's path: it rolls across the shared edge.
  const auto mesh =
      throw_onto(make_rectangle_mesh("m", 0, Vec3::Zero(), Vec3::UnitZ(), 0.05), &mesh_contacts);
  const auto box = throw_onto(make_box("b", 0, Vec3(0, 0, -0.01), Vec3(0.05, 0.05, 0.01)));
  EXPECT_EQ(mesh_contacts, 1u) << "one contact where two triangles share the touched edge";
  ASSERT_EQ(plane.size(), mesh.size());
  double travelled = (plane.back() - plane.front()).norm();
  for (std::size_t k = 0; k < plane.size(); ++k) {
    EXPECT_LT((plane[k] - mesh[k]).norm(), 1e-9 * std::max(1.0, plane[k].norm())) << k;
    EXPECT_LT((plane[k] - box[k]).norm(), 1e-9 * std::max(1.0, plane[k].norm())) << k;
  }
  EXPECT_GT(travelled, 1e-3);  // it did move across the floor
}

TEST(Walls, CylinderShellReflectsFromInsideAndOutside) {
  for (double start : {0.02, 0.03}) {  // inside (radius 25 mm) and outside
    WorldConfig cfg;
    cfg.gravity.setZero();
    cfg.dt = 2e-6;
    World w(cfg);
    const int s = w.add_type("grain", material(1e7, 0.3, 2600));
    const int c = w.add_type("tube", rigid_wall());
    law::Interaction p = elastic(1.0, 0.0);
    w.set_interaction(s, c, p);
    w.add_wall(make_cylinder("tube", c, Vec3::Zero(), 0.025, 0.05));
    const double dir = start < 0.025 ? 1.0 : -1.0;  // towards the shell
    const Vec3 radial = Vec3(1, 1, 0).normalized();
    BodyDef b = sphere_body(1e-3, 2600, s, radial * start + Vec3(0, 0, 0.02));
    b.velocity = dir * 0.3 * radial;
    w.add_body(b);
    w.initialize();
    double max_overlap = 0.0;
    for (int k = 0; k < 40000; ++k) {
      w.step();
      for (const ContactRecord& r : w.contacts()) max_overlap = std::max(max_overlap, r.overlap);
    }
    // Elastic, frictionless: the radial velocity reverses, magnitude kept; it really touched.
    EXPECT_NEAR(w.velocity(0).dot(radial), -dir * 0.3, 1e-6) << "start " << start;
    EXPECT_NEAR(w.velocity(0).norm(), 0.3, 1e-6);
    const double m = 2600 * 4.0 / 3.0 * M_PI * 1e-9;
    const double e_star = 1e7 / (1 - 0.09);
    // Hertz against a flat wall: the shell's curvature (25 mm vs 1 mm) changes delta_max a bit.
    EXPECT_NEAR(max_overlap / law::hertz_max_overlap(e_star, 1e-3, m, 0.3), 1.0, 0.02);
  }
}

TEST(Walls, LiftingPlatformDoesTheWorkItShould) {
  // A sphere resting on a floor that then rises at 5 mm/s for 0.1 s: it rides along, and the
  // floor's work equals the gain in potential energy plus what the contact dissipated.
  WorldConfig cfg;
  World w(cfg);
  const int s = w.add_type("grain", material(1e7, 0.3, 2600));
  const int f = w.add_type("floor", material(1e9, 0.3, 7800));
  w.set_interaction(s, f, grain_wall());
  WallDef floor = make_plane("lift", f, Vec3::Zero(), Vec3::UnitZ());
  floor.motion.segments.push_back({0.02, 0.12, Vec3(0, 0, 0.005), Vec3::Zero(), Vec3::Zero()});
  w.add_wall(floor);
  w.add_body(sphere_body(1e-3, 2600, s, Vec3(0, 0, 1e-3)));
  w.initialize();
  const EnergyTally e0 = w.energy();
  w.run(static_cast<long>(0.2 / w.dt()));
  const EnergyTally e1 = w.energy();
  const double rise = w.position(0).z() - 1e-3;
  EXPECT_NEAR(rise, 0.005 * 0.1, 2e-6);
  const double work = e1.boundary_work - e0.boundary_work;
  const double gain = (e1.potential - e0.potential) + (e1.kinetic - e0.kinetic) +
                      (e1.stored_normal - e0.stored_normal) + (e1.dissipated() - e0.dissipated()) +
                      (e1.numerical - e0.numerical);
  std::printf("lift: rise %.4e m, wall work %.6e J, mgh %.6e J, balance %.2e of the work\n", rise,
              work, e1.potential - e0.potential, (gain - work) / work);
  EXPECT_NEAR(gain / work, 1.0, 1e-3);
}

TEST(Walls, TiltingTrayReleasesTheSeedAtTheFrictionAngle) {
  // A flat 4-sphere clump on a plate that turns about the y axis at 10 deg/s (the paper's
  // slide rate): it starts to slide when the tilt reaches atan(mu_s).
  WorldConfig cfg;
  World w(cfg);
  const int s = w.add_type("seed", material(5e7, 0.3, 1400));
  const int f = w.add_type("tray", material(1e9, 0.3, 7800));
  law::Interaction p = grain_wall();
  p.static_friction = 0.35;
  w.set_interaction(s, f, p);
  WallDef tray = make_plane("tray", f, Vec3::Zero(), Vec3::UnitZ());
  const double rate = 10.0 * M_PI / 180.0;
  tray.motion.segments.push_back({0.0, 10.0, Vec3::Zero(), Vec3(0, -rate, 0), Vec3::Zero()});
  w.add_wall(tray);
  BodyDef b;
  const double r = 1e-3, ms = 1400 * 4.0 / 3.0 * M_PI * r * r * r;
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j)
      b.spheres.push_back({Vec3((i - 0.5) * 1.5 * r, (j - 0.5) * 1.5 * r, 0), r});
  b.mass = 4 * ms;
  b.inertia = Eigen::Vector3d(3 * ms * r * r, 3 * ms * r * r, 5 * ms * r * r).asDiagonal();
  b.type = s;
  const double e_star = 1.0 / ((1 - 0.09) / 5e7 + (1 - 0.09) / 1e9);
  const double d = std::pow(ms * 9.81 / (4.0 / 3.0 * e_star * std::sqrt(r)), 2.0 / 3.0);
  b.position = Vec3(0, 0, r - d);
  const int id = w.add_body(b);
  w.initialize();
  double slip_angle = -1.0;
  while (w.time() < 3.0) {
    w.step();
    const Pose tp = w.wall_pose(0);
    const Vec3 local = tp.orientation.conjugate() * (w.position(id) - tp.position);
    if (std::abs(local.x()) > 1e-6) {  // moved 1 um along the tray
      slip_angle = rate * w.time();
      break;
    }
  }
  const double expected = std::atan(0.35);
  std::printf("tilting tray: slides at %.3f deg, atan(mu_s) = %.3f deg\n", slip_angle * 180 / M_PI,
              expected * 180 / M_PI);
  // After the onset the acceleration grows as g (cos + mu sin) omega t, so 1 um of travel takes
  // t = (6 um / (g (cos + mu sin) omega))^(1/3) = 15 ms, i.e. 0.15 degrees of extra tilt.
  const double delay =
      std::cbrt(6e-6 / (9.81 * (std::cos(expected) + 0.35 * std::sin(expected)) * rate)) * rate;
  EXPECT_NEAR((slip_angle - delay) * 180 / M_PI, expected * 180 / M_PI, 0.1);
}

TEST(BulletMode, UsesTheSameFrictionAndRestsWithoutSinking) {
  // Bullet's own contacts with our parameters mapped onto its manifold points: a box-like clump
  // sliding down a 30 degree plane accelerates at g (sin - mu cos) if the friction reached
  // Bullet; a sphere dropped on a plane comes to rest on it.
  for (ContactMode mode : {ContactMode::dem, ContactMode::bullet}) {
    WorldConfig cfg;
    cfg.mode = mode;
    cfg.dt = 1e-5;
    World w(cfg);
    const int s = w.add_type("seed", material(5e7, 0.3, 1400));
    const int f = w.add_type("tray", material(1e9, 0.3, 7800));
    law::Interaction p = grain_wall();
    p.rolling_friction = 0.0;
    p.rolling = law::RollingModel::none;
    w.set_interaction(s, f, p);
    const double theta = 30 * M_PI / 180;
    const Vec3 n(std::sin(theta), 0, std::cos(theta));
    w.add_wall(make_plane("tray", f, Vec3::Zero(), n));
    BodyDef b;
    const double r = 1e-3, ms = 1400 * 4.0 / 3.0 * M_PI * r * r * r;
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j)
        b.spheres.push_back({Vec3((i - 0.5) * 1.5 * r, (j - 0.5) * 1.5 * r, 0), r});
    b.mass = 4 * ms;
    b.inertia = Eigen::Vector3d(3 * ms * r * r, 3 * ms * r * r, 5 * ms * r * r).asDiagonal();
    b.type = s;
    b.position = n * r;
    b.orientation = Quat::FromTwoVectors(Vec3::UnitZ(), n);
    w.add_body(b);
    w.initialize();
    w.run(5000);
    const Vec3 down(std::cos(theta), 0, -std::sin(theta));
    const double v1 = w.velocity(0).dot(down), t1 = w.time();
    w.run(5000);
    const double a = (w.velocity(0).dot(down) - v1) / (w.time() - t1);
    const double expected = 9.81 * (std::sin(theta) - 0.3 * std::cos(theta));
    const double height = w.position(0).dot(n);
    std::printf("%s mode: slide a = %.4f m/s^2 (expected %.4f), height above the plane %.4f mm\n",
                to_string(mode), a, expected, height * 1e3);
    EXPECT_NEAR(a / expected, 1.0, mode == ContactMode::dem ? 0.01 : 0.05);
    EXPECT_NEAR(height, r, 0.02 * r);
    // Both modes report their contacts: the normal forces carry m g cos(theta).
    double fn = 0.0;
    for (const ContactRecord& c : w.contacts()) fn += c.normal_force;
    std::printf("  %zu contact records, sum of normal forces / (m g cos) = %.4f\n",
                w.contacts().size(), fn / (b.mass * 9.81 * std::cos(theta)));
    EXPECT_GT(w.contacts().size(), 0u);
    EXPECT_NEAR(fn / (b.mass * 9.81 * std::cos(theta)), 1.0, 0.02);
  }
}

TEST(Output, RunWriterStoresStateParametersAndEnergies) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "seedsim_output_test";
  std::filesystem::create_directories(dir);
  const std::filesystem::path h5 = dir / "run.h5";
  WorldConfig cfg;
  World w(cfg);
  const int s = w.add_type("grain", material(1e7, 0.3, 2600));
  const int f = w.add_type("floor", material(1e9, 0.3, 7800));
  w.set_interaction(s, f, grain_wall());
  w.set_interaction(s, s, grain_wall());
  w.add_wall(make_plane("floor", f, Vec3::Zero(), Vec3::UnitZ()));
  w.add_body(sphere_body(1e-3, 2600, s, Vec3(0, 0, 1.5e-3)));
  w.add_body(sphere_body(1e-3, 2600, s, Vec3(2.5e-3, 0, 1.1e-3)));
  w.initialize();
  {
    RunWriter out(h5, w, true);
    for (int k = 0; k < 5; ++k) {
      w.run(500);
      out.write_frame(w);
    }
    out.close();
  }
  io::TrajectoryReader rd(h5);
  ASSERT_EQ(rd.frame_count(), 5);
  const io::Frame last = rd.frame(4);
  EXPECT_EQ(last.step, w.step_count());
  for (int b = 0; b < 2; ++b)
    for (int k = 0; k < 3; ++k) EXPECT_EQ(last.positions[3 * b + k], w.position(b)[k]);
  EXPECT_EQ(rd.double_attribute("time_step_s").value(), w.dt());
  EXPECT_EQ(rd.string_attribute("contact_mode").value(), "dem");
  EXPECT_NE(rd.parameters_json().find("\"restitution\": 0.6"), std::string::npos);
  EXPECT_NE(rd.parameters_json().find("law_choices"), std::string::npos);
  const auto ke = rd.scalar_series("kinetic_energy_J");
  ASSERT_EQ(ke.size(), 5u);
  EXPECT_DOUBLE_EQ(ke.back(), w.energy().kinetic);
  EXPECT_TRUE(std::filesystem::exists(dir / "run.xdmf"));
  EXPECT_TRUE(rd.has_contacts());
  EXPECT_EQ(last.contacts.size(), w.contacts().size());
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace seedsim::test
