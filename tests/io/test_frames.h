#pragma once
// Deterministic synthetic frames for the I/O tests: every value is a function of the frame
// index and the slot, so a test can check any frame it reads back without storing it.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "io/trajectory_writer.h"

namespace seedsim::io::test {

constexpr std::size_t kBodies = 7;
constexpr std::size_t kSpheres = 11;

BodyTable make_bodies();

struct FrameData {
  double time = 0;
  std::int64_t step = 0;
  std::vector<double> positions, orientations, velocities, angular_velocities, sphere_positions;
  std::vector<ContactRecord> contacts;
  std::vector<std::pair<std::string, double>> scalars;
  FrameView view() const;
};

FrameData make_frame(std::int64_t index);

/// A fresh directory under the system temp dir, removed by the destructor.
class TempDir {
 public:
  explicit TempDir(const std::string& tag);
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

}  // namespace seedsim::io::test
