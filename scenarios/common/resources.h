#pragma once
// Resources of a run, checked before it starts (issue 8): the output directory must exist or be
// creatable, be writable and have room for the trajectory; the run's memory must fit in what
// the machine has free. A refusal is one sentence with the figures, given before any time is
// spent (Setup::load checks the output directory before the soil bed is prepared; Loop checks
// memory and disk once the world is built). Disk full while running is still reported where
// it happens (the HDF5 and checkpoint writers name their file).
//
// The estimates are deliberately simple, from counts and the sizes of the engine's own records,
// and say so when printed: memory = a fixed 40 MB (libraries, Bullet's world, HDF5 buffers) +
// per body, per child sphere and per expected contact (3 per sphere: half the coordination of a
// dense packing) the bytes the World, Bullet and the contact table hold; time from the README's
// benchmark, 0.33 to 0.78 us per sphere-step on one core (Hertz-Mindlin to EEPA, settle-1k).
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>

#include "engine/world.h"

namespace seedsim::scenario {

/// The run does not fit (memory): what() holds the estimate and what is available.
class ResourceError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ResourceEstimate {
  std::size_t bodies = 0, spheres = 0, contacts = 0;  ///< contacts: expected
  std::int64_t steps = 0;
  std::int64_t frames = 0;
  double memory_bytes = 0;                   ///< peak resident, estimated (unit: B)
  double output_bytes = 0;                   ///< HDF5 trajectory + checkpoint (unit: B)
  double seconds_low = 0, seconds_high = 0;  ///< wall-clock on one thread (unit: s)
  /// "968 spheres, 20000 steps: memory ~45 MB, output ~12 MB, time ~6-15 s on one thread".
  std::string text() const;
};

/// Estimate for `w` (built) running until `t_end` with a frame every `frame_interval` (0: no
/// trajectory) and optionally every contact per frame.
ResourceEstimate estimate_run(const World& w, double t_end, double frame_interval,
                              bool write_contacts);

/// Memory the system can give without swapping: MemAvailable from /proc/meminfo, else
/// sysconf(_SC_AVPHYS_PAGES) pages (unit: B).
std::uint64_t available_memory_bytes();
/// Free space for an unprivileged writer of the file system holding `dir` (unit: B); 0 when
/// it cannot be told.
std::uint64_t available_disk_bytes(const std::filesystem::path& dir);

/// Creates `dir` if needed and proves it writable by creating and removing a file in it; with
/// `needed_bytes` > 0, refuses a file system with less free space. Throws seedsim::InputError
/// naming the directory and the reason (the system's own words) otherwise.
void check_output_dir(const std::filesystem::path& dir, double needed_bytes = 0);

/// Refuses (ResourceError) a run whose memory estimate exceeds `available_memory`; prints the
/// estimate to stderr when `print` or when the run is large (over 30 s or 512 MB).
void check_memory(const ResourceEstimate& e, std::uint64_t available_memory, bool print);

}  // namespace seedsim::scenario
