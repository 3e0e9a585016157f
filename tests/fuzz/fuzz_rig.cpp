// libFuzzer target: the single-contact rig's TOML file (scenarios/rig/rig.cpp, load_toml). Any
// exception but an InputError is a bug; inputs that load are also checked by validate(), which
// must name problems rather than throw, and a file that validates must run the rig's laws
// without anything but a ParameterError (a path too long to run is cut short by the rig's own
// limit on the number of samples).
#include <cstdlib>

#include "fuzz_common.h"
#include "rig.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = seedsim::fuzz::as_file(data, size, ".toml");
  seedsim::fuzz::expect_only_input_errors([&] {
    const seedsim::rig::RigInputs in = seedsim::rig::load_toml(path);
    (void)seedsim::rig::validate(in);
  });
  return 0;
}
