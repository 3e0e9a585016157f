#pragma once
// A simulated pile saved as data (repose_trial<k>_spheres.csv), read back by `repose --pile` and
// by the tests. Depends on nothing but the measurement's Particle and the CSV writer, so the
// reader is fuzzed on its own (tests/fuzz/fuzz_pile.cpp).
#include <filesystem>
#include <string>
#include <vector>

#include "repose_measure.h"

namespace seedsim::repose {

/// A pile as data: every sphere whose top is above `surface_z - 3 mm` (the side views' window),
/// with the bed's surface height and the half width the views span, so a pile can be measured
/// again later (`repose --pile FILE`) or kept as a test case.
struct PileSpheres {
  std::vector<Particle> spheres;
  double surface_z = 0.0;   ///< (unit: m)
  double half_width = 0.0;  ///< (unit: m)
};

/// CSV: comment lines `# surface_z_m = <v>` and `# half_width_m = <v>`, the header
/// `x_m,y_m,z_m,r_m`, one sphere per row (SI units).
void write_pile_csv(const std::filesystem::path& path, const PileSpheres& pile,
                    const std::vector<std::string>& comments = {});
/// Strict reader of write_pile_csv's format; InputError naming file, line and column.
PileSpheres read_pile_csv(const std::filesystem::path& path);

}  // namespace seedsim::repose
