#include "resources.h"

#include <sys/statvfs.h>
#include <unistd.h>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <system_error>

#include "common/error.h"

namespace seedsim::scenario {

namespace {

constexpr double kBaseBytes = 40e6;  ///< libraries, Bullet's world, HDF5 buffers
// Per body: the World's state arrays (~400 B) and Bullet's rigid body, compound shape and
// broadphase proxy (~1.1 kB).
constexpr double kBodyBytes = 1500;
// Per child sphere: its offset, position, radius, neighbour-list position (~100 B) and Bullet's
// sphere shape, compound child and tree node (~300 B).
constexpr double kSphereBytes = 400;
constexpr double kContactsPerSphere = 3.0;  ///< half the coordination number of a dense bed
constexpr double kCandidatesPerContact = 2.0;
constexpr double kSecondsPerSphereStepLow = 0.33e-6;   ///< README benchmark, Hertz-Mindlin
constexpr double kSecondsPerSphereStepHigh = 0.78e-6;  ///< README benchmark, EEPA

std::string megabytes(double bytes) {
  char buf[32];
  std::snprintf(buf, sizeof buf, bytes < 10e6 ? "%.1f MB" : "%.0f MB", bytes / 1e6);
  return buf;
}

std::string seconds_text(double s) {
  char buf[32];
  if (s < 120)
    std::snprintf(buf, sizeof buf, "%.0f s", std::max(s, 1.0));
  else if (s < 7200)
    std::snprintf(buf, sizeof buf, "%.0f min", s / 60);
  else
    std::snprintf(buf, sizeof buf, "%.1f h", s / 3600);
  return buf;
}

}  // namespace

std::string ResourceEstimate::text() const {
  std::ostringstream s;
  s << bodies << " bodies, " << spheres << " spheres, about " << contacts << " contacts, " << steps
    << " steps: memory about " << megabytes(memory_bytes) << ", output about "
    << megabytes(output_bytes) << " (" << frames << " frames), time about "
    << seconds_text(seconds_low) << " to " << seconds_text(seconds_high)
    << " on one thread (estimates)";
  return s.str();
}

ResourceEstimate estimate_run(const World& w, double t_end, double frame_interval,
                              bool write_contacts) {
  ResourceEstimate e;
  e.bodies = w.body_count();
  e.spheres = w.sphere_count();
  e.contacts = static_cast<std::size_t>(kContactsPerSphere * static_cast<double>(e.spheres));
  const double remaining = std::max(0.0, t_end - w.time());
  e.steps = w.dt() > 0 ? static_cast<std::int64_t>(std::ceil(remaining / w.dt())) : 0;
  e.frames = frame_interval > 0 ? static_cast<std::int64_t>(remaining / frame_interval) + 1 : 0;
  // A contact: history (current and next), raw geometry, law result, record, key, candidates.
  const double contact_bytes = 2.0 * sizeof(law::ContactHistory) + sizeof(RawContact) +
                               sizeof(law::ContactResult) + sizeof(ContactRecord) +
                               sizeof(ContactKey) + kCandidatesPerContact * 64.0;
  const double n_b = static_cast<double>(e.bodies), n_s = static_cast<double>(e.spheres),
               n_c = static_cast<double>(e.contacts);
  e.memory_bytes = kBaseBytes + kBodyBytes * n_b + kSphereBytes * n_s + contact_bytes * n_c;
  // A frame: 13 doubles per body (position, orientation, velocities), 3 per sphere, and with
  // contacts about 100 B each; a checkpoint: state and contact history.
  const double frame_bytes = 104.0 * n_b + 24.0 * n_s + (write_contacts ? 100.0 * n_c : 0.0);
  e.output_bytes = frame_bytes * static_cast<double>(e.frames) + 200.0 * n_b +
                   static_cast<double>(sizeof(law::ContactHistory)) * n_c;
  const double sphere_steps = n_s * static_cast<double>(e.steps);
  e.seconds_low = kSecondsPerSphereStepLow * sphere_steps;
  e.seconds_high = kSecondsPerSphereStepHigh * sphere_steps;
  return e;
}

std::uint64_t available_memory_bytes() {
  std::ifstream in("/proc/meminfo");
  std::string key;
  std::uint64_t kb = 0;
  std::string unit;
  while (in >> key >> kb >> unit) {
    if (key == "MemAvailable:") return kb * 1024;
  }
  const long pages = ::sysconf(_SC_AVPHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
  return pages > 0 && page > 0
             ? static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(page)
             : 0;
}

std::uint64_t available_disk_bytes(const std::filesystem::path& dir) {
  struct statvfs s {};
  if (::statvfs(dir.c_str(), &s) != 0) return 0;
  return static_cast<std::uint64_t>(s.f_bavail) * static_cast<std::uint64_t>(s.f_frsize);
}

void check_output_dir(const std::filesystem::path& dir, double needed_bytes) {
  std::error_code ec;
  if (std::filesystem::exists(dir, ec) && !std::filesystem::is_directory(dir, ec))
    throw InputError(dir, "the output path exists and is not a directory");
  std::filesystem::create_directories(dir, ec);
  if (ec) throw InputError(dir, "cannot create the output directory: " + ec.message());
  // Permission bits are not the whole story (read-only mounts, root on NFS): write a file.
  const std::filesystem::path probe =
      dir / (".seedsim-write-test-" + std::to_string(static_cast<long>(::getpid())));
  {
    std::ofstream out(probe, std::ios::binary | std::ios::trunc);
    const int err = errno;
    if (!out) {
      throw InputError(dir,
                       std::string("the output directory is not writable: ") + std::strerror(err));
    }
    out << "seedsim";
    out.flush();
    if (!out) {
      std::filesystem::remove(probe, ec);
      throw InputError(dir, "cannot write in the output directory (disk full?)");
    }
  }
  std::filesystem::remove(probe, ec);
  if (needed_bytes > 0) {
    const std::uint64_t free_bytes = available_disk_bytes(dir);
    if (free_bytes > 0 && static_cast<double>(free_bytes) < needed_bytes) {
      throw InputError(dir, "the run's output needs about " + megabytes(needed_bytes) +
                                " and the file system has " +
                                megabytes(static_cast<double>(free_bytes)) +
                                " free; free some space or choose another --out");
    }
  }
}

void check_memory(const ResourceEstimate& e, std::uint64_t available_memory, bool print) {
  const bool large = e.seconds_high > 30 || e.memory_bytes > 512e6;
  if (print || large) std::fprintf(stderr, "  resources: %s\n", e.text().c_str());
  if (available_memory > 0 && e.memory_bytes > static_cast<double>(available_memory)) {
    throw ResourceError("the run does not fit in memory: " + e.text() + "; the system has " +
                        megabytes(static_cast<double>(available_memory)) +
                        " available. Use a smaller bed or preset, or a machine with more memory");
  }
}

}  // namespace seedsim::scenario
