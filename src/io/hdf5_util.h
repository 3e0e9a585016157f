#pragma once
// Private to seedsim_io: RAII for hid_t and the few HDF5 helpers the writer and the reader share.
// Public headers never include this file, so users of seedsim_io do not see HDF5.
//
// Error policy: HDF5's automatic printing of its error stack is switched off once per process
// (silence_hdf5_errors); every call that can fail goes through check(), which throws a
// std::runtime_error that names the file, says what we were doing and quotes the innermost
// HDF5 message. Nothing is printed to stderr behind the caller's back.
#include <hdf5.h>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace seedsim::io::h5 {

void silence_hdf5_errors();

/// The innermost message on the current HDF5 error stack ("" when empty); clears the stack.
std::string take_error_message();

[[noreturn]] void fail(const std::filesystem::path& file, const std::string& what);

inline hid_t check(hid_t id, const std::filesystem::path& file, const std::string& what) {
  if (id < 0) fail(file, what);
  return id;
}
inline herr_t check_status(herr_t status, const std::filesystem::path& file,
                           const std::string& what) {
  if (status < 0) fail(file, what);
  return status;
}

/// Owns one hid_t and closes it with the matching H5?close. Move-only.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& other) noexcept
      : id_(std::exchange(other.id_, H5I_INVALID_HID)), closer_(other.closer_) {}
  Handle& operator=(Handle&& other) noexcept {
    if (this != &other) {
      reset();
      id_ = std::exchange(other.id_, H5I_INVALID_HID);
      closer_ = other.closer_;
    }
    return *this;
  }
  ~Handle() { reset(); }
  /// Closes now and reports failure (a destructor cannot).
  herr_t close() {
    herr_t status = 0;
    if (id_ >= 0 && closer_ != nullptr) status = closer_(id_);
    id_ = H5I_INVALID_HID;
    return status;
  }
  void reset() noexcept { static_cast<void>(close()); }
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }

 private:
  hid_t id_ = H5I_INVALID_HID;
  Closer closer_ = nullptr;
};

// Each wrapper checks the id and ties it to its closer in one step.
Handle file_handle(hid_t id, const std::filesystem::path& file, const std::string& what);
Handle group_handle(hid_t id, const std::filesystem::path& file, const std::string& what);
Handle dataset_handle(hid_t id, const std::filesystem::path& file, const std::string& what);
Handle dataspace_handle(hid_t id, const std::filesystem::path& file, const std::string& what);
Handle attribute_handle(hid_t id, const std::filesystem::path& file, const std::string& what);
Handle type_handle(hid_t id, const std::filesystem::path& file, const std::string& what);
Handle plist_handle(hid_t id, const std::filesystem::path& file, const std::string& what);

bool link_exists(hid_t location, const std::string& path);

/// Extent of a dataset, one entry per dimension.
std::vector<hsize_t> extent(hid_t dataset, const std::filesystem::path& file);

/// Attribute writers: replace an existing attribute of the same name.
void write_string_attribute(hid_t object, const std::string& name, const std::string& value,
                            const std::filesystem::path& file);
void write_double_attribute(hid_t object, const std::string& name, double value,
                            const std::filesystem::path& file);
void write_int64_attribute(hid_t object, const std::string& name, std::int64_t value,
                           const std::filesystem::path& file);
void write_double_array_attribute(hid_t object, const std::string& name,
                                  const std::vector<double>& values,
                                  const std::filesystem::path& file);
void write_int64_array_attribute(hid_t object, const std::string& name,
                                 const std::vector<std::int64_t>& values,
                                 const std::filesystem::path& file);
/// Stored like h5py stores a bool: an int8 enum {FALSE = 0, TRUE = 1}.
void write_bool_attribute(hid_t object, const std::string& name, bool value,
                          const std::filesystem::path& file);

std::optional<std::string> read_string_attribute(hid_t object, const std::string& name,
                                                 const std::filesystem::path& file);
std::optional<double> read_double_attribute(hid_t object, const std::string& name,
                                            const std::filesystem::path& file);
std::optional<std::int64_t> read_int64_attribute(hid_t object, const std::string& name,
                                                 const std::filesystem::path& file);

/// Fixed-layout ContactRecord <-> HDF5 is done column by column (see README), no compound type.

}  // namespace seedsim::io::h5
