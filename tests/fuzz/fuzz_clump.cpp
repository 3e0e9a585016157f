// libFuzzer target: clump files (shapes/clump_file.cpp). A read clump must be usable: finite,
// positive radii and mass, at least one sphere.
#include <cmath>

#include "fuzz_common.h"
#include "shapes/clump.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = seedsim::fuzz::as_file(data, size, ".clump.toml");
  seedsim::fuzz::expect_only_input_errors([&] {
    const seedsim::shapes::Clump c = seedsim::shapes::read_clump_file(path);
    if (c.spheres.empty() || !(c.mass > 0) || !std::isfinite(c.mass)) std::abort();
    for (const auto& s : c.spheres)
      if (!(s.radius > 0) || !std::isfinite(s.radius) || !s.center.allFinite()) std::abort();
  });
  return 0;
}
