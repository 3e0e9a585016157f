#pragma once
// Reads a trajectory written by TrajectoryWriter (tests, resumption, diagnosis). Only complete
// frames are visible: the frame count is the file's frame counter, never a dataset extent.
// The file is opened without HDF5 file locking, so a run still being written can be read; what
// it sees is the state of the writer's last flush (a read that races a flush may fail, retry).
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "io/trajectory_writer.h"

namespace seedsim::io {

/// One frame, owning its arrays (same shapes and units as FrameView).
struct Frame {
  double time = 0;
  std::int64_t step = 0;
  std::vector<double> positions, orientations, velocities, angular_velocities, sphere_positions;
  std::vector<ContactRecord> contacts;                  ///< empty when the file has no contacts
  std::vector<std::pair<std::string, double>> scalars;  ///< in scalar_names() order
};

class TrajectoryReader {
 public:
  /// Throws seedsim::InputError naming the file when it is missing or not a trajectory.
  explicit TrajectoryReader(const std::filesystem::path& h5_path);
  ~TrajectoryReader();
  TrajectoryReader(TrajectoryReader&&) noexcept;
  TrajectoryReader& operator=(TrajectoryReader&&) noexcept;
  TrajectoryReader(const TrajectoryReader&) = delete;
  TrajectoryReader& operator=(const TrajectoryReader&) = delete;

  std::int64_t frame_count() const;
  std::size_t body_count() const;
  std::size_t sphere_count() const;
  bool has_contacts() const;
  const BodyTable& bodies() const;

  /// Frame index in [0, frame_count()); throws std::out_of_range otherwise.
  Frame frame(std::int64_t index) const;

  std::vector<double> times() const;        ///< (unit: s) one per frame
  std::vector<std::int64_t> steps() const;  ///< one per frame
  std::vector<std::string> scalar_names() const;
  /// One value per frame; throws std::out_of_range for an unknown name.
  std::vector<double> scalar_series(const std::string& name) const;
  /// frame_count() + 1 entries: frame f's contacts are rows [o[f], o[f+1]) of /contacts/*.
  std::vector<std::int64_t> contact_offsets() const;

  /// Root attributes; nullopt when absent.
  std::optional<std::string> string_attribute(const std::string& name) const;
  std::optional<double> double_attribute(const std::string& name) const;
  std::optional<std::int64_t> int_attribute(const std::string& name) const;
  /// Attributes of /parameters (flattened keys such as "seed_soil.restitution").
  std::optional<double> parameter_double(const std::string& key) const;
  std::optional<std::string> parameter_string(const std::string& key) const;
  /// The verbatim parameter JSON, "" when none was stored.
  std::string parameters_json() const;

  const std::filesystem::path& path() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace seedsim::io
