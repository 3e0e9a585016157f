#pragma once
// Reading OBJ, STL (ASCII and binary) and PLY through assimp. The length unit is a required
// argument: scans usually come in millimetres and CAD exports in either, and a factor-1000
// mistake in a seed's size is a factor 10^9 in its mass, so we never guess.
#include <filesystem>
#include <optional>
#include <string>

#include "shapes/mesh.h"

namespace seedsim::shapes {

enum class LengthUnit { millimetre, metre };

/// "mm" or "m" (also "millimetre", "metre", "meter", ...); throws std::invalid_argument.
LengthUnit parse_length_unit(const std::string& text);
double metres_per_unit(LengthUnit unit);

struct ReadOptions {
  LengthUnit unit = LengthUnit::millimetre;
  bool repair = false;  ///< weld near-duplicates, drop degenerate faces, fix orientation
};

struct ReadResult {
  TriMesh mesh;  ///< in metres, validated
  std::size_t welded_identical = 0;
  std::optional<RepairReport> repair;
};

/// Reads, converts to metres, welds identical vertices, optionally repairs, then validates.
/// Every failure (missing, empty, not a mesh, open, non-manifold, flipped, zero volume) is one
/// seedsim::InputError naming the file.
ReadResult read_mesh(const std::filesystem::path& path, const ReadOptions& options);

}  // namespace seedsim::shapes
