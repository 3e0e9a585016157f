// libFuzzer target: saved piles (scenarios/repose/pile_csv.cpp), the spheres CSV that
// `repose --pile` and the repose tests read back. Anything but an InputError is a bug; a pile
// that is accepted has finite coordinates and positive radii.
#include <cmath>
#include <cstdlib>

#include "fuzz_common.h"
#include "pile_csv.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = seedsim::fuzz::as_file(data, size, ".csv");
  seedsim::fuzz::expect_only_input_errors([&] {
    const seedsim::repose::PileSpheres p = seedsim::repose::read_pile_csv(path);
    if (!std::isfinite(p.surface_z) || !(p.half_width > 0) || p.spheres.size() < 10) std::abort();
    for (const auto& s : p.spheres)
      if (!s.x.allFinite() || !(s.r > 0)) std::abort();
  });
  return 0;
}
