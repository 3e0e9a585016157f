#pragma once
// Private to seedsim_io: writes the XDMF 3 description of a trajectory file, so that ParaView
// ("Xdmf3 Reader") opens a run directly. Three temporal collections of Polyvertex grids:
//   spheres  - child sphere centres with radius and body id (glyph with Sphere, scale by radius)
//   bodies   - centres of mass with velocity, angular velocity, orientation, type, mass
//   contacts - contact points with forces and overlap (frames without contacts are left out)
// Every array is a hyperslab of a dataset in the .h5 beside it, referenced by file name only,
// so the pair of files can be moved together.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace seedsim::io::detail {

struct XdmfLayout {
  std::string h5_file_name;        ///< name of the .h5, relative to the XDMF
  std::uint64_t bodies = 0;        ///< N
  std::uint64_t spheres = 0;       ///< M
  std::uint64_t frame_extent = 0;  ///< first extent of the /frames arrays (>= times)
  std::vector<double> times;       ///< (unit: s) one per complete frame
  bool contacts = false;
  std::vector<std::int64_t> contact_offsets;  ///< times.size() + 1 entries when contacts
  std::uint64_t contact_extent = 0;           ///< extent of the /contacts columns
};

std::string xdmf_text(const XdmfLayout& layout);

/// Writes to "<path>.tmp" and renames over path, so a reader never sees half a file.
void write_xdmf_atomically(const std::filesystem::path& path, const XdmfLayout& layout);

}  // namespace seedsim::io::detail
