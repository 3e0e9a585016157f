#include "test_frames.h"

#include <unistd.h>

#include <cmath>

namespace seedsim::io::test {

BodyTable make_bodies() {
  BodyTable b;
  for (std::size_t i = 0; i < kBodies; ++i) {
    b.type.push_back(static_cast<int>(i % 3));
    b.mass.push_back(0.3e-3 + 1e-5 * static_cast<double>(i));
    b.bounding_radius.push_back(4e-3 + 1e-4 * static_cast<double>(i));
  }
  for (std::size_t k = 0; k < kSpheres; ++k) {
    b.sphere_body.push_back(static_cast<int>(k % kBodies));
    b.sphere_radius.push_back(2e-3 + 1e-4 * static_cast<double>(k));
  }
  return b;
}

FrameView FrameData::view() const {
  FrameView v;
  v.time = time;
  v.step = step;
  v.positions = positions;
  v.orientations = orientations;
  v.velocities = velocities;
  v.angular_velocities = angular_velocities;
  v.sphere_positions = sphere_positions;
  v.contacts = contacts;
  v.scalars = scalars;
  return v;
}

FrameData make_frame(std::int64_t index) {
  const auto f = static_cast<double>(index);
  FrameData d;
  d.time = 1e-4 * f + 1.0 / 3.0;  // not representable exactly: round trip must be bitwise
  d.step = 100 * index;
  for (std::size_t i = 0; i < kBodies; ++i) {
    const auto x = static_cast<double>(i);
    for (int a = 0; a < 3; ++a) {
      d.positions.push_back(std::sin(f + x + a) * 0.1);
      d.velocities.push_back(std::cos(f * x + a));
      d.angular_velocities.push_back(f - x * a);
    }
    const double angle = 0.01 * f + x;
    d.orientations.insert(d.orientations.end(),
                          {std::cos(angle / 2), std::sin(angle / 2), 0.0, 0.0});
  }
  for (std::size_t k = 0; k < kSpheres; ++k)
    for (int a = 0; a < 3; ++a) d.sphere_positions.push_back(f * 1e-3 + static_cast<double>(k + a));
  const std::size_t contacts = static_cast<std::size_t>(index % 4);  // includes frames with none
  for (std::size_t c = 0; c < contacts; ++c) {
    ContactRecord r;
    r.body_i = static_cast<std::uint32_t>(c);
    r.child_i = 0;
    r.body_j = static_cast<std::uint32_t>(c + 1);
    r.child_j = static_cast<std::uint32_t>(index % 2);
    for (int a = 0; a < 3; ++a) {
      r.point[a] = f + static_cast<double>(c) + 0.1 * a;
      r.normal_force[a] = -f * static_cast<double>(a);
      r.tangential_force[a] = 1e-7 * f;
    }
    r.overlap = 1e-6 * (f + 1.0);
    r.branch = static_cast<int>(c % 3);
    d.contacts.push_back(r);
  }
  d.scalars = {{"kinetic_energy", 0.5 * f}, {"dissipated_normal", f * f}};
  if (index >= 3) d.scalars.emplace_back("late_scalar", -f);
  return d;
}

TempDir::TempDir(const std::string& tag) {
  path_ = std::filesystem::temp_directory_path() /
          ("seedsim_io_" + tag + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(path_);
  std::filesystem::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

}  // namespace seedsim::io::test
