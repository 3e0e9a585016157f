#pragma once
// Writes a World's run to HDF5 (+ XDMF for ParaView) through seedsim_io: per-frame state, the
// energy tally as per-frame scalars, and as attributes the full parameter set, the contact-law
// choices, the code version and the time step, so a file says what produced it.
#include <filesystem>
#include <memory>
#include <string>

#include "engine/world.h"

namespace seedsim::io {
class TrajectoryWriter;
}

namespace seedsim {

/// The world's parameters (types, materials, interactions, laws, time step) as JSON text.
std::string parameters_json(const World& world);

class RunWriter {
 public:
  RunWriter(const std::filesystem::path& h5, const World& world, bool write_contacts,
            bool append = false);
  ~RunWriter();
  void write_frame(const World& world);
  std::int64_t frames() const;
  void close();

 private:
  std::unique_ptr<io::TrajectoryWriter> writer_;
  bool contacts_;
};

}  // namespace seedsim
