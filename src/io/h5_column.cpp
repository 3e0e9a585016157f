#include "io/h5_column.h"

#include <algorithm>

namespace seedsim::io::h5 {

hsize_t Column::row_size() const {
  hsize_t n = 1;
  for (const hsize_t d : inner) n *= d;
  return n;
}

Column create_column(hid_t group, const std::string& group_path, const std::string& name,
                     const ColumnSpec& spec, const std::filesystem::path& file) {
  const std::string full = group_path + "/" + name;
  std::vector<hsize_t> dims{0};
  std::vector<hsize_t> max_dims{H5S_UNLIMITED};
  std::vector<hsize_t> chunk{std::max<hsize_t>(1, spec.chunk_rows)};
  // A chunk of at most ~4 MiB: keeps the chunk cache useful and memory bounded for big N.
  constexpr hsize_t max_chunk_values = hsize_t{1} << 19;
  hsize_t values = chunk[0];
  for (std::size_t i = 0; i < spec.inner.size(); ++i) {
    dims.push_back(spec.inner[i]);
    max_dims.push_back(spec.inner[i]);
    hsize_t rest = 1;
    for (std::size_t j = i + 1; j < spec.inner.size(); ++j) rest *= spec.inner[j];
    const hsize_t room =
        std::max<hsize_t>(1, max_chunk_values / (values * std::max<hsize_t>(1, rest)));
    const hsize_t c = std::clamp<hsize_t>(spec.inner[i], 1, room);
    chunk.push_back(c);
    values *= c;
  }
  const int rank = static_cast<int>(dims.size());
  Handle space = dataspace_handle(H5Screate_simple(rank, dims.data(), max_dims.data()), file,
                                  "cannot create the dataspace of " + full);
  Handle dcpl = plist_handle(H5Pcreate(H5P_DATASET_CREATE), file, "cannot create a property list");
  check_status(H5Pset_chunk(dcpl.get(), rank, chunk.data()), file,
               "cannot set the chunks of " + full);
  // No modification times: they would change metadata on every write and make files differ.
  check_status(H5Pset_obj_track_times(dcpl.get(), 0), file, "cannot set time tracking");
  if (spec.allocate_early && spec.gzip_level == 0) {
    check_status(H5Pset_alloc_time(dcpl.get(), H5D_ALLOC_TIME_EARLY), file,
                 "cannot set the allocation time of " + full);
    if (spec.fill == nullptr)  // rows beyond the frame counter are never read: do not fill
      check_status(H5Pset_fill_time(dcpl.get(), H5D_FILL_TIME_NEVER), file,
                   "cannot set the fill time of " + full);
  }
  if (spec.gzip_level > 0) {
    check_status(H5Pset_shuffle(dcpl.get()), file, "cannot set the shuffle filter of " + full);
    check_status(H5Pset_deflate(dcpl.get(), static_cast<unsigned>(spec.gzip_level)), file,
                 "cannot set the gzip filter of " + full);
  }
  if (spec.fill != nullptr)
    check_status(H5Pset_fill_value(dcpl.get(), spec.fill_type, spec.fill), file,
                 "cannot set the fill value of " + full);
  Column column;
  column.dataset = dataset_handle(H5Dcreate2(group, name.c_str(), spec.file_type, space.get(),
                                             H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
                                  file, "cannot create dataset " + full);
  column.inner = spec.inner;
  column.rows = 0;
  column.name = full;
  if (!spec.unit.empty()) write_string_attribute(column.dataset.get(), "unit", spec.unit, file);
  return column;
}

Column open_column(hid_t group, const std::string& group_path, const std::string& name,
                   const std::filesystem::path& file) {
  const std::string full = group_path + "/" + name;
  Column column;
  column.dataset = dataset_handle(H5Dopen2(group, name.c_str(), H5P_DEFAULT), file,
                                  "cannot open dataset " + full);
  const auto dims = extent(column.dataset.get(), file);
  if (dims.empty()) fail(file, "dataset " + full + " is a scalar, expected an array");
  column.rows = dims[0];
  column.inner.assign(dims.begin() + 1, dims.end());
  column.name = full;
  return column;
}

void resize_rows(Column& column, hsize_t rows, const std::filesystem::path& file) {
  if (rows == column.rows) return;
  std::vector<hsize_t> dims{rows};
  dims.insert(dims.end(), column.inner.begin(), column.inner.end());
  check_status(H5Dset_extent(column.dataset.get(), dims.data()), file,
               "cannot resize dataset " + column.name);
  column.rows = rows;
}

namespace {
// Selects rows [first, first + count) in the file and a matching memory space.
std::pair<Handle, Handle> row_selection(const Column& column, hsize_t first, hsize_t count,
                                        const std::filesystem::path& file) {
  Handle file_space = dataspace_handle(H5Dget_space(column.dataset.get()), file,
                                       "cannot get the dataspace of " + column.name);
  std::vector<hsize_t> start(column.inner.size() + 1, 0);
  std::vector<hsize_t> counts{count};
  start[0] = first;
  counts.insert(counts.end(), column.inner.begin(), column.inner.end());
  check_status(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start.data(), nullptr,
                                   counts.data(), nullptr),
               file, "cannot select rows of " + column.name);
  Handle mem_space =
      dataspace_handle(H5Screate_simple(static_cast<int>(counts.size()), counts.data(), nullptr),
                       file, "cannot create a memory dataspace");
  return {std::move(file_space), std::move(mem_space)};
}
}  // namespace

void write_rows(Column& column, hsize_t first, hsize_t count, hid_t mem_type, const void* data,
                const std::filesystem::path& file) {
  if (first + count > column.rows) resize_rows(column, first + count, file);
  if (count == 0 || column.row_size() == 0) return;
  auto [file_space, mem_space] = row_selection(column, first, count, file);
  check_status(H5Dwrite(column.dataset.get(), mem_type, mem_space.get(), file_space.get(),
                        H5P_DEFAULT, data),
               file, "cannot write dataset " + column.name);
}

void read_rows(const Column& column, hsize_t first, hsize_t count, hid_t mem_type, void* data,
               const std::filesystem::path& file) {
  if (count == 0 || column.row_size() == 0) return;
  if (first + count > column.rows)
    fail(file, "dataset " + column.name + " has fewer rows than the frame counter says");
  auto [file_space, mem_space] = row_selection(column, first, count, file);
  check_status(
      H5Dread(column.dataset.get(), mem_type, mem_space.get(), file_space.get(), H5P_DEFAULT, data),
      file, "cannot read dataset " + column.name);
}

void write_fixed(hid_t group, const std::string& name, hid_t file_type, hid_t mem_type,
                 hsize_t count, const void* data, const std::string& unit,
                 const std::filesystem::path& file) {
  Handle space = dataspace_handle(H5Screate_simple(1, &count, nullptr), file,
                                  "cannot create the dataspace of " + name);
  Handle dataset = dataset_handle(H5Dcreate2(group, name.c_str(), file_type, space.get(),
                                             H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                                  file, "cannot create dataset " + name);
  if (count > 0)
    check_status(H5Dwrite(dataset.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), file,
                 "cannot write dataset " + name);
  if (!unit.empty()) write_string_attribute(dataset.get(), "unit", unit, file);
}

void read_fixed(hid_t group, const std::string& name, hid_t mem_type, hsize_t count, void* data,
                const std::filesystem::path& file) {
  Handle dataset = dataset_handle(H5Dopen2(group, name.c_str(), H5P_DEFAULT), file,
                                  "cannot open dataset " + name);
  const auto dims = extent(dataset.get(), file);
  if (dims.size() != 1 || dims[0] != count)
    fail(file, "dataset " + name + " does not hold " + std::to_string(count) + " values");
  if (count > 0)
    check_status(H5Dread(dataset.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), file,
                 "cannot read dataset " + name);
}

}  // namespace seedsim::io::h5
