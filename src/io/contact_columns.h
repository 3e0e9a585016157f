#pragma once
// Private to seedsim_io: the /contacts group, one row per contact and one column per field of
// ContactRecord. The writer and the reader both go through this one table of columns, so the
// file layout is stated once.
#include <cstddef>
#include <filesystem>
#include <span>
#include <vector>

#include "io/h5_column.h"
#include "io/trajectory_writer.h"

namespace seedsim::io::h5 {

struct ContactColumns {
  Column body_i, child_i, body_j, child_j, point, normal_force, tangential_force, overlap, branch;

  /// Every column, in file order.
  std::vector<Column*> all();

  /// Creates the nine columns in group (path "/contacts"), chunked by chunk_rows rows.
  void create(hid_t group, hsize_t chunk_rows, const std::filesystem::path& file);
  /// Opens the nine columns of an existing group.
  void open(hid_t group, const std::filesystem::path& file);

  /// Writes records as rows first, first + 1, ... (growing the columns as needed).
  void write(hsize_t first, std::span<const ContactRecord> records,
             const std::filesystem::path& file);
  /// Reads count rows starting at first.
  std::vector<ContactRecord> read(hsize_t first, std::size_t count,
                                  const std::filesystem::path& file) const;
};

}  // namespace seedsim::io::h5
