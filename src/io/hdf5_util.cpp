#include "io/hdf5_util.h"

#include <stdexcept>

namespace seedsim::io::h5 {

void silence_hdf5_errors() {
  // Idempotent and cheap; called by every writer and reader constructor. With the threadsafe
  // HDF5 build the setting is per thread, which is why it is not done once in a static.
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
}

namespace {
herr_t collect_innermost(unsigned n, const H5E_error2_t* error, void* client) {
  // H5E_WALK_UPWARD visits the innermost (most specific) error first.
  auto* out = static_cast<std::string*>(client);
  if (n == 0 && error != nullptr && error->desc != nullptr) *out = error->desc;
  return 0;
}
}  // namespace

std::string take_error_message() {
  std::string message;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, collect_innermost, &message);
  H5Eclear2(H5E_DEFAULT);
  return message;
}

void fail(const std::filesystem::path& file, const std::string& what) {
  const std::string detail = take_error_message();
  std::string message = file.string() + ": " + what;
  if (!detail.empty()) message += " (HDF5: " + detail + ")";
  throw std::runtime_error(message);
}

Handle file_handle(hid_t id, const std::filesystem::path& file, const std::string& what) {
  return {check(id, file, what), H5Fclose};
}
Handle group_handle(hid_t id, const std::filesystem::path& file, const std::string& what) {
  return {check(id, file, what), H5Gclose};
}
Handle dataset_handle(hid_t id, const std::filesystem::path& file, const std::string& what) {
  return {check(id, file, what), H5Dclose};
}
Handle dataspace_handle(hid_t id, const std::filesystem::path& file, const std::string& what) {
  return {check(id, file, what), H5Sclose};
}
Handle attribute_handle(hid_t id, const std::filesystem::path& file, const std::string& what) {
  return {check(id, file, what), H5Aclose};
}
Handle type_handle(hid_t id, const std::filesystem::path& file, const std::string& what) {
  return {check(id, file, what), H5Tclose};
}
Handle plist_handle(hid_t id, const std::filesystem::path& file, const std::string& what) {
  return {check(id, file, what), H5Pclose};
}

bool link_exists(hid_t location, const std::string& path) {
  // H5Lexists on "a/b" fails (rather than returning false) when "a" is missing: walk the path.
  std::string prefix;
  std::size_t start = 0;
  while (start <= path.size()) {
    const std::size_t slash = path.find('/', start);
    const std::string part =
        path.substr(start, slash == std::string::npos ? std::string::npos : slash - start);
    if (!part.empty()) {
      prefix += (prefix.empty() ? "" : "/") + part;
      if (H5Lexists(location, prefix.c_str(), H5P_DEFAULT) <= 0) {
        H5Eclear2(H5E_DEFAULT);
        return false;
      }
    }
    if (slash == std::string::npos) break;
    start = slash + 1;
  }
  return true;
}

std::vector<hsize_t> extent(hid_t dataset, const std::filesystem::path& file) {
  Handle space = dataspace_handle(H5Dget_space(dataset), file, "cannot get a dataspace");
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0) fail(file, "cannot get a dataset rank");
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  if (rank > 0 && H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr) < 0)
    fail(file, "cannot get dataset dimensions");
  return dims;
}

namespace {

void delete_if_exists(hid_t object, const std::string& name, const std::filesystem::path& file) {
  const htri_t exists = H5Aexists(object, name.c_str());
  if (exists < 0) fail(file, "cannot query attribute '" + name + "'");
  if (exists > 0)
    check_status(H5Adelete(object, name.c_str()), file, "cannot replace attribute '" + name + "'");
}

void write_attribute(hid_t object, const std::string& name, hid_t file_type, hid_t mem_type,
                     const std::vector<hsize_t>& dims, const void* data,
                     const std::filesystem::path& file) {
  delete_if_exists(object, name, file);
  Handle space =
      dims.empty()
          ? dataspace_handle(H5Screate(H5S_SCALAR), file, "cannot create a dataspace")
          : dataspace_handle(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr),
                             file, "cannot create a dataspace");
  Handle attr = attribute_handle(
      H5Acreate2(object, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT), file,
      "cannot create attribute '" + name + "'");
  check_status(H5Awrite(attr.get(), mem_type, data), file, "cannot write attribute '" + name + "'");
  check_status(attr.close(), file, "cannot close attribute '" + name + "'");
}

Handle string_type(std::size_t length, const std::filesystem::path& file) {
  Handle type = type_handle(H5Tcopy(H5T_C_S1), file, "cannot create a string type");
  // An HDF5 string type cannot have size 0; an empty string is stored as one NUL byte.
  check_status(H5Tset_size(type.get(), length == 0 ? 1 : length), file,
               "cannot size a string type");
  check_status(H5Tset_strpad(type.get(), H5T_STR_NULLPAD), file, "cannot set string padding");
  check_status(H5Tset_cset(type.get(), H5T_CSET_UTF8), file, "cannot set string charset");
  return type;
}

}  // namespace

void write_string_attribute(hid_t object, const std::string& name, const std::string& value,
                            const std::filesystem::path& file) {
  Handle type = string_type(value.size(), file);
  const char nul = '\0';
  write_attribute(object, name, type.get(), type.get(), {}, value.empty() ? &nul : value.data(),
                  file);
}

void write_double_attribute(hid_t object, const std::string& name, double value,
                            const std::filesystem::path& file) {
  write_attribute(object, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {}, &value, file);
}

void write_int64_attribute(hid_t object, const std::string& name, std::int64_t value,
                           const std::filesystem::path& file) {
  write_attribute(object, name, H5T_STD_I64LE, H5T_NATIVE_INT64, {}, &value, file);
}

void write_double_array_attribute(hid_t object, const std::string& name,
                                  const std::vector<double>& values,
                                  const std::filesystem::path& file) {
  write_attribute(object, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {values.size()}, values.data(),
                  file);
}

void write_int64_array_attribute(hid_t object, const std::string& name,
                                 const std::vector<std::int64_t>& values,
                                 const std::filesystem::path& file) {
  write_attribute(object, name, H5T_STD_I64LE, H5T_NATIVE_INT64, {values.size()}, values.data(),
                  file);
}

void write_bool_attribute(hid_t object, const std::string& name, bool value,
                          const std::filesystem::path& file) {
  Handle type = type_handle(H5Tenum_create(H5T_NATIVE_INT8), file, "cannot create a bool type");
  const std::int8_t f = 0;
  const std::int8_t t = 1;
  check_status(H5Tenum_insert(type.get(), "FALSE", &f), file, "cannot create a bool type");
  check_status(H5Tenum_insert(type.get(), "TRUE", &t), file, "cannot create a bool type");
  const std::int8_t v = value ? 1 : 0;
  write_attribute(object, name, type.get(), type.get(), {}, &v, file);
}

namespace {
std::optional<Handle> open_attribute(hid_t object, const std::string& name,
                                     const std::filesystem::path& file) {
  const htri_t exists = H5Aexists(object, name.c_str());
  if (exists < 0) fail(file, "cannot query attribute '" + name + "'");
  if (exists == 0) return std::nullopt;
  return attribute_handle(H5Aopen(object, name.c_str(), H5P_DEFAULT), file,
                          "cannot open attribute '" + name + "'");
}
}  // namespace

std::optional<std::string> read_string_attribute(hid_t object, const std::string& name,
                                                 const std::filesystem::path& file) {
  auto attr = open_attribute(object, name, file);
  if (!attr) return std::nullopt;
  Handle type = type_handle(H5Aget_type(attr->get()), file, "cannot get attribute type");
  if (H5Tget_class(type.get()) != H5T_STRING)
    throw std::runtime_error(file.string() + ": attribute '" + name + "' is not a string");
  const htri_t variable = H5Tis_variable_str(type.get());
  if (variable < 0) fail(file, "cannot inspect attribute '" + name + "'");
  if (variable > 0) {
    // Written by another tool (h5py writes str as variable length): read it the same way.
    Handle mem = type_handle(H5Tcopy(H5T_C_S1), file, "cannot create a string type");
    check_status(H5Tset_size(mem.get(), H5T_VARIABLE), file, "cannot size a string type");
    char* text = nullptr;
    check_status(H5Aread(attr->get(), mem.get(), &text), file,
                 "cannot read attribute '" + name + "'");
    std::string value = text != nullptr ? text : "";
    Handle space = dataspace_handle(H5Aget_space(attr->get()), file, "cannot get a dataspace");
    H5Dvlen_reclaim(mem.get(), space.get(), H5P_DEFAULT, &text);
    return value;
  }
  const std::size_t size = H5Tget_size(type.get());
  std::string value(size, '\0');
  check_status(H5Aread(attr->get(), type.get(), value.data()), file,
               "cannot read attribute '" + name + "'");
  const auto end = value.find('\0');
  if (end != std::string::npos) value.resize(end);
  return value;
}

std::optional<double> read_double_attribute(hid_t object, const std::string& name,
                                            const std::filesystem::path& file) {
  auto attr = open_attribute(object, name, file);
  if (!attr) return std::nullopt;
  double value = 0.0;
  check_status(H5Aread(attr->get(), H5T_NATIVE_DOUBLE, &value), file,
               "cannot read attribute '" + name + "' as a number");
  return value;
}

std::optional<std::int64_t> read_int64_attribute(hid_t object, const std::string& name,
                                                 const std::filesystem::path& file) {
  auto attr = open_attribute(object, name, file);
  if (!attr) return std::nullopt;
  std::int64_t value = 0;
  check_status(H5Aread(attr->get(), H5T_NATIVE_INT64, &value), file,
               "cannot read attribute '" + name + "' as an integer");
  return value;
}

}  // namespace seedsim::io::h5
