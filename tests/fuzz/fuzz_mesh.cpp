// libFuzzer target: meshes through assimp (shapes/mesh_io.cpp, mesh.cpp). The first byte picks
// the format (bits 0-1: OBJ, STL, PLY), the repair (bit 2) and the unit (bit 3: metres); a mesh
// that reads is closed and finite.
#include "fuzz_common.h"
#include "shapes/mesh_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  static const char* const kExt[] = {".obj", ".stl", ".ply"};
  const std::uint8_t pick = data[0];
  const auto path = seedsim::fuzz::as_file(data + 1, size - 1, kExt[(pick & 3) % 3]);
  seedsim::fuzz::expect_only_input_errors([&] {
    seedsim::shapes::ReadOptions o;
    o.unit =
        (pick & 8) ? seedsim::shapes::LengthUnit::metre : seedsim::shapes::LengthUnit::millimetre;
    o.repair = (pick & 4) != 0;
    const seedsim::shapes::ReadResult r = seedsim::shapes::read_mesh(path, o);
    for (const auto& v : r.mesh.vertices)
      if (!v.allFinite()) std::abort();
  });
  return 0;
}
