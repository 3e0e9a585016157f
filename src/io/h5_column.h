#pragma once
// Private to seedsim_io: a dataset whose first dimension grows by rows (frames or contacts).
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "io/hdf5_util.h"

namespace seedsim::io::h5 {

struct Column {
  Handle dataset;
  std::vector<hsize_t> inner;  ///< dimensions after the first (row shape)
  hsize_t rows = 0;            ///< current first extent
  std::string name;            ///< full path, for messages

  hsize_t row_size() const;  ///< number of values in one row
};

struct ColumnSpec {
  hid_t file_type = H5I_INVALID_HID;
  std::vector<hsize_t> inner;
  hsize_t chunk_rows = 1;
  int gzip_level = 0;
  const void* fill = nullptr;  ///< fill value in file_type's memory twin, or nullptr
  hid_t fill_type = H5I_INVALID_HID;
  std::string unit;  ///< stored as the dataset attribute "unit" when not empty
  /// Allocate chunks when the extent grows, not when first written, so that writing rows
  /// into the allocated extent changes no metadata (ignored with gzip: a compressed chunk is
  /// reallocated on every write anyway).
  bool allocate_early = false;
};

Column create_column(hid_t group, const std::string& group_path, const std::string& name,
                     const ColumnSpec& spec, const std::filesystem::path& file);
Column open_column(hid_t group, const std::string& group_path, const std::string& name,
                   const std::filesystem::path& file);

/// Writes count rows from data (mem_type values), growing the first extent to first + count
/// when it is smaller.
void write_rows(Column& column, hsize_t first, hsize_t count, hid_t mem_type, const void* data,
                const std::filesystem::path& file);
/// Sets the first extent (shrinking drops rows).
void resize_rows(Column& column, hsize_t rows, const std::filesystem::path& file);
/// Reads count rows starting at first into data (mem_type values).
void read_rows(const Column& column, hsize_t first, hsize_t count, hid_t mem_type, void* data,
               const std::filesystem::path& file);

/// Writes a small fixed-size 1-D dataset in one go (the static /bodies arrays).
void write_fixed(hid_t group, const std::string& name, hid_t file_type, hid_t mem_type,
                 hsize_t count, const void* data, const std::string& unit,
                 const std::filesystem::path& file);

/// Reads a fixed-size 1-D dataset of exactly count values; fails naming it otherwise.
void read_fixed(hid_t group, const std::string& name, hid_t mem_type, hsize_t count, void* data,
                const std::filesystem::path& file);

}  // namespace seedsim::io::h5
