#pragma once
// HDF5 trajectory of a seedsim run, with an XDMF file beside it for ParaView. The layout,
// units and attributes are documented in src/io/README.md.
//
// Robustness contract: after append_frame() returns, that frame is on disk in a consistent
// file (HDF5 metadata flushed). A process killed at any later moment leaves a file in which
// every returned frame is readable: between two flushes HDF5 is not allowed to write metadata
// (the metadata cache does not evict), so only raw data of the new frame reaches the disk and
// the last flushed metadata still describes a complete file (details in trajectory_writer.cpp). The
// frame counter
// (/frames@frame_count) is updated after the frame's data; readers and resumption trust it,
// not the dataset extents, so a half-written frame is ignored on reading and truncated on
// resume (Options::append).
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace seedsim::io {

/// Static per-body data, written once at /bodies.
struct BodyTable {
  std::vector<int> type;                ///< particle type id per body
  std::vector<double> mass;             ///< (unit: kg) per body
  std::vector<double> bounding_radius;  ///< (unit: m) per body
  /// Child spheres of all bodies (a sphere body has one), for ParaView glyphs.
  std::vector<int> sphere_body;       ///< owning body index per child sphere
  std::vector<double> sphere_radius;  ///< (unit: m) per child sphere
};

/// One contact of one frame. Forces act on body_i; body_j feels the opposite.
struct ContactRecord {
  std::uint32_t body_i = 0, child_i = 0, body_j = 0, child_j = 0;
  double point[3] = {0, 0, 0};             ///< (unit: m) contact point, world frame
  double normal_force[3] = {0, 0, 0};      ///< (unit: N) on body_i, world frame
  double tangential_force[3] = {0, 0, 0};  ///< (unit: N) on body_i, world frame
  double overlap = 0;                      ///< (unit: m) normal overlap, positive in contact
  int branch = 0;  ///< contact-law branch id (loading, unloading, ...), law-specific
};

/// One frame, borrowed from the caller for the duration of append_frame().
struct FrameView {
  double time = 0;                             ///< (unit: s) simulated time
  std::int64_t step = 0;                       ///< integration step index
  std::span<const double> positions;           ///< N*3 (unit: m) centre of mass, world
  std::span<const double> orientations;        ///< N*4 unit quaternion (w, x, y, z)
  std::span<const double> velocities;          ///< N*3 (unit: m/s)
  std::span<const double> angular_velocities;  ///< N*3 (unit: rad/s) world frame
  std::span<const double> sphere_positions;    ///< M*3 (unit: m) child sphere centres, world
  std::span<const ContactRecord> contacts;     ///< written only with Options::write_contacts
  /// Per-frame scalars (kinetic energy in J, dissipated energies in J, ...). A name first seen
  /// after frame 0 gets NaN for the earlier frames; a name missing from a frame gets NaN.
  std::vector<std::pair<std::string, double>> scalars;
};

class TrajectoryWriter {
 public:
  struct Options {
    bool write_contacts = false;
    /// gzip level 0..9 for the per-frame body arrays (0: none). Contact columns and 1-D
    /// series stay uncompressed: their chunks are rewritten in place across frames, and a
    /// compressed chunk moves when rewritten, which would break the kill-safety contract.
    int compression_level = 0;
    /// Continue an existing file after its last complete frame (create it when missing).
    bool append = false;
    /// (unit: s of wall-clock time) The XDMF is rewritten after a frame when this much time
    /// has passed since its last rewrite (0: after every frame; negative: only on open and
    /// close). Each rewrite costs O(frames); rewrite_xdmf() repairs a killed run's XDMF.
    double xdmf_interval = 10.0;
  };

  /// Creates (or, with Options::append, reopens) the file. Throws seedsim::InputError naming
  /// the file when it cannot be created or is not a compatible seedsim trajectory.
  TrajectoryWriter(std::filesystem::path h5_path, const BodyTable& bodies, Options options);
  TrajectoryWriter(std::filesystem::path h5_path, const BodyTable& bodies);
  ~TrajectoryWriter();  ///< closes; errors are swallowed here, call close() to see them
  TrajectoryWriter(const TrajectoryWriter&) = delete;
  TrajectoryWriter& operator=(const TrajectoryWriter&) = delete;
  TrajectoryWriter(TrajectoryWriter&&) noexcept;
  TrajectoryWriter& operator=(TrajectoryWriter&&) noexcept;

  /// Root attributes (replace an existing one of the same name). Flushed at once.
  void set_attribute(const std::string& name, const std::string& value);
  void set_attribute(const std::string& name, const char* value);
  void set_attribute(const std::string& name, double value);
  void set_attribute(const std::string& name, std::int64_t value);

  /// The full parameter set: stored verbatim as the root attribute "parameters_json" and
  /// flattened into attributes of the group /parameters ("seed_soil.restitution" = 0.5).
  /// Throws std::invalid_argument when the text is not JSON.
  void set_parameters_json(const std::string& json);

  /// Appends one frame and flushes it. Throws std::invalid_argument on wrong array sizes
  /// (nothing is written then) and std::runtime_error naming the file on HDF5 failures.
  void append_frame(const FrameView& frame);

  std::int64_t frames_written() const;  ///< including frames found on resume
  const std::filesystem::path& h5_path() const;
  const std::filesystem::path& xdmf_path() const;  ///< same stem, extension ".xdmf"

  /// Writes the XDMF and closes the file. Idempotent.
  void close();

 private:
  struct Impl;
  Impl& live();  ///< throws std::logic_error after close() or a move
  std::unique_ptr<Impl> impl_;
};

/// Regenerates the XDMF beside an existing trajectory (for a run that was killed between two
/// XDMF rewrites). Like a resume, it truncates a half-written last frame. Returns the XDMF path.
std::filesystem::path rewrite_xdmf(const std::filesystem::path& h5_path);

}  // namespace seedsim::io
