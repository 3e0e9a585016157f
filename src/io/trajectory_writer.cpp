#include "io/trajectory_writer.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <system_error>

#include "common/error.h"
#include "io/contact_columns.h"
#include "io/h5_column.h"
#include "io/hdf5_util.h"
#include "io/xdmf.h"

#ifndef SEEDSIM_VERSION
#define SEEDSIM_VERSION "unknown"
#endif

namespace seedsim::io {

namespace {

constexpr const char* kFormatName = "seedsim-trajectory";
constexpr std::int64_t kFormatVersion = 1;
constexpr hsize_t kSeriesChunk = 1024;   // rows per chunk of 1-D per-frame series
constexpr hsize_t kContactChunk = 4096;  // rows per chunk of contact columns

// Why these file properties (the kill-safety contract of trajectory_writer.h):
// - The metadata cache must not evict: an evicted dirty entry would be written between two
//   flushes and mix a half-updated frame's metadata into the last consistent state on disk.
//   Without evictions, metadata reaches the disk only inside H5Fflush. The cache then holds all
//   metadata touched since the last flush, which is small (one frame's worth).
// - Between two flushes only raw data goes to the disk, and it must not land on blocks that the
//   on-disk metadata still uses. Appending a frame frees nothing (chunks of the per-frame arrays
//   are written once, contact and series chunks are unfiltered and rewritten in place, the
//   frame counter is overwritten in place); the operations that do free space (replacing an
//   attribute, creating a scalar series, truncating on resume) are each followed by a flush
//   before any raw data is written. (A file-space strategy that never reuses space would say
//   this more strongly, but HDF5 stores it with the 1.10 format, see the next point.)
// - Format bounds 1.8: dense attribute storage (a parameter set larger than 64 KiB) and no
//   1.10 superblock, whose "file open for writing" flag would make a killed run's file
//   unopenable without h5clear.
h5::Handle file_access(const std::filesystem::path& file) {
  h5::Handle fapl = h5::plist_handle(H5Pcreate(H5P_FILE_ACCESS), file, "cannot create a fapl");
  h5::check_status(H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_V18, H5F_LIBVER_V18), file,
                   "cannot set format bounds");
  // 8-byte alignment: the frame counter's 8 bytes never straddle a page, so its one write is
  // all or nothing.
  h5::check_status(H5Pset_alignment(fapl.get(), 8, 8), file, "cannot set alignment");
  H5AC_cache_config_t config{};
  config.version = H5AC__CURR_CACHE_CONFIG_VERSION;
  h5::check_status(H5Pget_mdc_config(fapl.get(), &config), file, "cannot read cache config");
  config.evictions_enabled = false;
  config.incr_mode = H5C_incr__off;
  config.flash_incr_mode = H5C_flash_incr__off;
  config.decr_mode = H5C_decr__off;
  h5::check_status(H5Pset_mdc_config(fapl.get(), &config), file, "cannot set cache config");
  return fapl;
}

void require_size(std::size_t got, std::size_t want, const char* what) {
  if (got != want)
    throw std::invalid_argument(std::string("TrajectoryWriter::append_frame: ") + what + " has " +
                                std::to_string(got) + " values, expected " + std::to_string(want));
}

bool valid_h5_name(const std::string& name) {
  return !name.empty() && name != "." && name.find('/') == std::string::npos;
}

}  // namespace

struct TrajectoryWriter::Impl {
  std::filesystem::path h5_path;
  std::filesystem::path xdmf_path;
  Options options;
  std::uint64_t n = 0;  // bodies
  std::uint64_t m = 0;  // child spheres

  h5::Handle file;
  h5::Handle frames_group;
  h5::Handle scalars_group;
  h5::Handle contacts_group;
  h5::Handle frame_counter;  // /frames/frame_count, contiguous, one int64

  hsize_t frame_capacity = 0;    // allocated rows of every /frames array
  hsize_t contact_capacity = 0;  // allocated rows of every /contacts column

  h5::Column time, step, position, orientation, velocity, angular_velocity, sphere_position;
  h5::Column contact_offset;
  h5::ContactColumns contact;
  std::vector<std::pair<std::string, h5::Column>> scalars;  // in creation order
  std::map<std::string, std::size_t> scalar_index;

  std::int64_t frames = 0;
  std::vector<double> times;
  std::vector<std::int64_t> offsets{0};
  bool closed = false;
  std::chrono::steady_clock::time_point last_xdmf{};

  void flush() {
    h5::check_status(H5Fflush(file.get(), H5F_SCOPE_LOCAL), h5_path, "cannot flush the file");
  }

  void create(const BodyTable& bodies);
  void reopen(const BodyTable& bodies);
  void create_scalar(const std::string& name);
  void write_xdmf();
  std::vector<h5::Column*> frame_columns();
  std::vector<h5::Column*> contact_columns();
  /// Sets the extent of every /frames array (contact_offset: rows + 1) to rows.
  void resize_all(hsize_t rows, bool force);
  void resize_contacts(hsize_t rows, bool force);
};

std::vector<h5::Column*> TrajectoryWriter::Impl::frame_columns() {
  std::vector<h5::Column*> out{&time, &step, &position, &orientation, &velocity, &angular_velocity};
  if (m > 0) out.push_back(&sphere_position);
  for (auto& entry : scalars) out.push_back(&entry.second);
  return out;
}

std::vector<h5::Column*> TrajectoryWriter::Impl::contact_columns() {
  if (!options.write_contacts) return {};
  return contact.all();
}

void TrajectoryWriter::Impl::resize_all(hsize_t rows, bool force) {
  if (rows == frame_capacity && !force) return;
  for (h5::Column* c : frame_columns()) h5::resize_rows(*c, rows, h5_path);
  if (options.write_contacts) h5::resize_rows(contact_offset, rows + 1, h5_path);
  frame_capacity = rows;
}

void TrajectoryWriter::Impl::resize_contacts(hsize_t rows, bool force) {
  if (rows == contact_capacity && !force) return;
  for (h5::Column* c : contact_columns()) h5::resize_rows(*c, rows, h5_path);
  contact_capacity = rows;
}

void TrajectoryWriter::Impl::create(const BodyTable& bodies) {
  h5::Handle fapl = file_access(h5_path);
  const hid_t id = H5Fcreate(h5_path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get());
  if (id < 0)
    throw InputError(h5_path,
                     "cannot create the trajectory file (HDF5: " + h5::take_error_message() + ")");
  file = h5::Handle(id, H5Fclose);
  const hid_t root = file.get();
  h5::write_string_attribute(root, "format", kFormatName, h5_path);
  h5::write_int64_attribute(root, "format_version", kFormatVersion, h5_path);
  h5::write_string_attribute(root, "seedsim_version", SEEDSIM_VERSION, h5_path);

  {
    h5::Handle g =
        h5::group_handle(H5Gcreate2(root, "bodies", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), h5_path,
                         "cannot create group /bodies");
    h5::write_fixed(g.get(), "type", H5T_STD_I32LE, H5T_NATIVE_INT, n, bodies.type.data(), "",
                    h5_path);
    h5::write_fixed(g.get(), "mass", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, n, bodies.mass.data(), "kg",
                    h5_path);
    h5::write_fixed(g.get(), "bounding_radius", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, n,
                    bodies.bounding_radius.data(), "m", h5_path);
    h5::write_fixed(g.get(), "sphere_body", H5T_STD_I32LE, H5T_NATIVE_INT, m,
                    bodies.sphere_body.data(), "", h5_path);
    h5::write_fixed(g.get(), "sphere_radius", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, m,
                    bodies.sphere_radius.data(), "m", h5_path);
  }

  frames_group = h5::group_handle(H5Gcreate2(root, "frames", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                                  h5_path, "cannot create group /frames");
  const hid_t fg = frames_group.get();
  const int gz = options.compression_level;
  time = h5::create_column(
      fg, "/frames", "time",
      {H5T_IEEE_F64LE, {}, kSeriesChunk, 0, nullptr, H5I_INVALID_HID, "s", true}, h5_path);
  step = h5::create_column(fg, "/frames", "step",
                           {H5T_STD_I64LE, {}, kSeriesChunk, 0, nullptr, H5I_INVALID_HID, "", true},
                           h5_path);
  // One frame per chunk: a frame's chunks are written once and never rewritten (see Options).
  position = h5::create_column(fg, "/frames", "position",
                               {H5T_IEEE_F64LE, {n, 3}, 1, gz, nullptr, H5I_INVALID_HID, "m", true},
                               h5_path);
  orientation = h5::create_column(
      fg, "/frames", "orientation",
      {H5T_IEEE_F64LE, {n, 4}, 1, gz, nullptr, H5I_INVALID_HID, "1 (quaternion w, x, y, z)", true},
      h5_path);
  velocity = h5::create_column(
      fg, "/frames", "velocity",
      {H5T_IEEE_F64LE, {n, 3}, 1, gz, nullptr, H5I_INVALID_HID, "m/s", true}, h5_path);
  angular_velocity = h5::create_column(
      fg, "/frames", "angular_velocity",
      {H5T_IEEE_F64LE, {n, 3}, 1, gz, nullptr, H5I_INVALID_HID, "rad/s", true}, h5_path);
  if (m > 0)
    sphere_position = h5::create_column(
        fg, "/frames", "sphere_position",
        {H5T_IEEE_F64LE, {m, 3}, 1, gz, nullptr, H5I_INVALID_HID, "m", true}, h5_path);
  scalars_group = h5::group_handle(H5Gcreate2(fg, "scalars", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                                   h5_path, "cannot create group /frames/scalars");

  if (options.write_contacts) {
    contact_offset = h5::create_column(
        fg, "/frames", "contact_offset",
        {H5T_STD_I64LE, {}, kSeriesChunk, 0, nullptr, H5I_INVALID_HID, "", true}, h5_path);
    const std::int64_t zero = 0;
    h5::write_rows(contact_offset, 0, 1, H5T_NATIVE_INT64, &zero, h5_path);
    contacts_group =
        h5::group_handle(H5Gcreate2(root, "contacts", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                         h5_path, "cannot create group /contacts");
    contact.create(contacts_group.get(), kContactChunk, h5_path);
  }

  // The frame counter readers trust: contiguous, so its 8 bytes sit at a fixed address and
  // updating it is one raw write that touches no metadata.
  const std::int64_t zero_frames = 0;
  h5::write_fixed(fg, "frame_count", H5T_STD_I64LE, H5T_NATIVE_INT64, 1, &zero_frames, "", h5_path);
  frame_counter = h5::dataset_handle(H5Dopen2(fg, "frame_count", H5P_DEFAULT), h5_path,
                                     "cannot open /frames/frame_count");
  flush();
}

void TrajectoryWriter::Impl::reopen(const BodyTable& bodies) {
  h5::Handle fapl = file_access(h5_path);
  const hid_t id = H5Fopen(h5_path.c_str(), H5F_ACC_RDWR, fapl.get());
  if (id < 0)
    throw InputError(h5_path, "cannot open the trajectory file for appending (HDF5: " +
                                  h5::take_error_message() + ")");
  file = h5::Handle(id, H5Fclose);
  const hid_t root = file.get();
  const auto format = h5::read_string_attribute(root, "format", h5_path);
  if (!format || *format != kFormatName)
    throw InputError(h5_path, "is not a seedsim trajectory (root attribute 'format' is not '" +
                                  std::string(kFormatName) + "')");
  const auto version = h5::read_int64_attribute(root, "format_version", h5_path);
  if (!version || *version != kFormatVersion)
    throw InputError(h5_path, "has trajectory format version " +
                                  (version ? std::to_string(*version) : std::string("none")) +
                                  ", this seedsim writes version " +
                                  std::to_string(kFormatVersion));

  frames_group =
      h5::group_handle(H5Gopen2(root, "frames", H5P_DEFAULT), h5_path, "cannot open group /frames");
  const hid_t fg = frames_group.get();
  time = h5::open_column(fg, "/frames", "time", h5_path);
  step = h5::open_column(fg, "/frames", "step", h5_path);
  position = h5::open_column(fg, "/frames", "position", h5_path);
  orientation = h5::open_column(fg, "/frames", "orientation", h5_path);
  velocity = h5::open_column(fg, "/frames", "velocity", h5_path);
  angular_velocity = h5::open_column(fg, "/frames", "angular_velocity", h5_path);
  const std::uint64_t file_n = position.inner.empty() ? 0 : position.inner[0];
  std::uint64_t file_m = 0;
  if (h5::link_exists(fg, "sphere_position")) {
    sphere_position = h5::open_column(fg, "/frames", "sphere_position", h5_path);
    file_m = sphere_position.inner[0];
  }
  if (file_n != n || file_m != m)
    throw InputError(h5_path, "holds " + std::to_string(file_n) + " bodies and " +
                                  std::to_string(file_m) +
                                  " child spheres, the run to append has " + std::to_string(n) +
                                  " and " + std::to_string(m));
  {
    // Same bodies in the same order: a resumed run must describe the same particles.
    h5::Handle g = h5::group_handle(H5Gopen2(root, "bodies", H5P_DEFAULT), h5_path,
                                    "cannot open group /bodies");
    std::vector<int> type(n), sphere_body(m);
    std::vector<double> mass(n), sphere_radius(m);
    h5::read_fixed(g.get(), "type", H5T_NATIVE_INT, n, type.data(), h5_path);
    h5::read_fixed(g.get(), "mass", H5T_NATIVE_DOUBLE, n, mass.data(), h5_path);
    h5::read_fixed(g.get(), "sphere_body", H5T_NATIVE_INT, m, sphere_body.data(), h5_path);
    h5::read_fixed(g.get(), "sphere_radius", H5T_NATIVE_DOUBLE, m, sphere_radius.data(), h5_path);
    if (type != bodies.type || mass != bodies.mass || sphere_body != bodies.sphere_body ||
        sphere_radius != bodies.sphere_radius)
      throw InputError(h5_path,
                       "describes other bodies (type, mass or child spheres differ) "
                       "than the run to append");
  }
  const bool file_contacts = h5::link_exists(root, "contacts");
  if (file_contacts != options.write_contacts)
    throw InputError(h5_path, std::string("was written ") + (file_contacts ? "with" : "without") +
                                  " contacts; append with the same write_contacts option");

  frame_counter = h5::dataset_handle(H5Dopen2(fg, "frame_count", H5P_DEFAULT), h5_path,
                                     "cannot open /frames/frame_count");
  std::int64_t count = 0;
  h5::check_status(
      H5Dread(frame_counter.get(), H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, &count),
      h5_path, "cannot read /frames/frame_count");
  if (count < 0 || static_cast<hsize_t>(count) > time.rows)
    throw InputError(h5_path, "frame counter " + std::to_string(count) +
                                  " does not match its /frames/time dataset");
  frames = count;
  const auto f = static_cast<hsize_t>(count);
  times.resize(f);
  h5::read_rows(time, 0, f, H5T_NATIVE_DOUBLE, times.data(), h5_path);

  scalars_group = h5::group_handle(H5Gopen2(fg, "scalars", H5P_DEFAULT), h5_path,
                                   "cannot open group /frames/scalars");
  {
    H5G_info_t info{};
    h5::check_status(H5Gget_info(scalars_group.get(), &info), h5_path,
                     "cannot list /frames/scalars");
    for (hsize_t i = 0; i < info.nlinks; ++i) {
      const ssize_t len = H5Lget_name_by_idx(scalars_group.get(), ".", H5_INDEX_CRT_ORDER,
                                             H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
      ssize_t used = len;
      H5_index_t index = H5_INDEX_CRT_ORDER;
      if (len < 0) {  // creation order is not tracked: fall back to names
        H5Eclear2(H5E_DEFAULT);
        index = H5_INDEX_NAME;
        used = H5Lget_name_by_idx(scalars_group.get(), ".", index, H5_ITER_INC, i, nullptr, 0,
                                  H5P_DEFAULT);
        if (used < 0) h5::fail(h5_path, "cannot list /frames/scalars");
      }
      std::string name(static_cast<std::size_t>(used), '\0');
      H5Lget_name_by_idx(scalars_group.get(), ".", index, H5_ITER_INC, i, name.data(),
                         static_cast<std::size_t>(used) + 1, H5P_DEFAULT);
      scalar_index[name] = scalars.size();
      scalars.emplace_back(name,
                           h5::open_column(scalars_group.get(), "/frames/scalars", name, h5_path));
    }
  }

  if (file_contacts) {
    contact_offset = h5::open_column(fg, "/frames", "contact_offset", h5_path);
    offsets.resize(f + 1);
    h5::read_rows(contact_offset, 0, f + 1, H5T_NATIVE_INT64, offsets.data(), h5_path);
    contacts_group = h5::group_handle(H5Gopen2(root, "contacts", H5P_DEFAULT), h5_path,
                                      "cannot open group /contacts");
    contact.open(contacts_group.get(), h5_path);
  }

  // Rows after the counter (a frame a killed writer did not finish, or preallocation) are
  // simply overwritten; the arrays keep their allocated extent as capacity.
  frame_capacity = time.rows;
  if (file_contacts) contact_capacity = contact.body_i.rows;
  resize_all(std::max<hsize_t>(frame_capacity, f), true);
  if (file_contacts)
    resize_contacts(std::max<hsize_t>(contact_capacity, static_cast<hsize_t>(offsets.back())),
                    true);
  flush();
}

void TrajectoryWriter::Impl::create_scalar(const std::string& name) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  h5::Column column = h5::create_column(
      scalars_group.get(), "/frames/scalars", name,
      {H5T_IEEE_F64LE, {}, kSeriesChunk, 0, &nan, H5T_NATIVE_DOUBLE, "", true}, h5_path);
  // Earlier frames read as the fill value, NaN: the scalar did not exist then.
  h5::resize_rows(column, frame_capacity, h5_path);
  scalar_index[name] = scalars.size();
  scalars.emplace_back(name, std::move(column));
}

void TrajectoryWriter::Impl::write_xdmf() {
  detail::XdmfLayout layout;
  layout.h5_file_name = h5_path.filename().string();
  layout.bodies = n;
  layout.spheres = m;
  layout.frame_extent = frame_capacity;
  layout.times = times;
  layout.contacts = options.write_contacts;
  if (layout.contacts) {
    layout.contact_offsets = offsets;
    layout.contact_extent = contact_capacity;
  }
  detail::write_xdmf_atomically(xdmf_path, layout);
  last_xdmf = std::chrono::steady_clock::now();
}

namespace {

// Flattens a JSON value into attributes named by dotted key paths.
void flatten_json(hid_t group, const nlohmann::json& value, const std::string& key,
                  const std::filesystem::path& file) {
  const std::string name = key.empty() ? "value" : key;
  if (value.is_object()) {
    for (auto it = value.begin(); it != value.end(); ++it)
      flatten_json(group, it.value(), key.empty() ? it.key() : key + "." + it.key(), file);
  } else if (value.is_array()) {
    bool all_numbers = !value.empty();
    bool all_integers = !value.empty();
    for (const auto& v : value) {
      all_numbers = all_numbers && v.is_number();
      all_integers = all_integers && v.is_number_integer() &&
                     !(v.is_number_unsigned() &&
                       v.get<std::uint64_t>() >
                           static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()));
    }
    if (all_integers) {
      std::vector<std::int64_t> values;
      for (const auto& v : value) values.push_back(v.get<std::int64_t>());
      h5::write_int64_array_attribute(group, name, values, file);
    } else if (all_numbers) {
      std::vector<double> values;
      for (const auto& v : value) values.push_back(v.get<double>());
      h5::write_double_array_attribute(group, name, values, file);
    } else if (value.empty()) {
      h5::write_string_attribute(group, name, "[]", file);
    } else {
      for (std::size_t i = 0; i < value.size(); ++i)
        flatten_json(group, value[i], name + "." + std::to_string(i), file);
    }
  } else if (value.is_boolean()) {
    h5::write_bool_attribute(group, name, value.get<bool>(), file);
  } else if (value.is_number_unsigned() &&
             value.get<std::uint64_t>() >
                 static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
    h5::write_double_attribute(group, name, value.get<double>(), file);
  } else if (value.is_number_integer()) {
    h5::write_int64_attribute(group, name, value.get<std::int64_t>(), file);
  } else if (value.is_number()) {
    h5::write_double_attribute(group, name, value.get<double>(), file);
  } else if (value.is_string()) {
    h5::write_string_attribute(group, name, value.get<std::string>(), file);
  } else {  // null
    h5::write_string_attribute(group, name, "null", file);
  }
}

void validate_bodies(const BodyTable& b) {
  const std::size_t n = b.type.size();
  if (n == 0) throw std::invalid_argument("TrajectoryWriter: the body table is empty");
  if (b.mass.size() != n || b.bounding_radius.size() != n)
    throw std::invalid_argument(
        "TrajectoryWriter: BodyTable type, mass and bounding_radius "
        "must have one entry per body");
  if (b.sphere_body.size() != b.sphere_radius.size())
    throw std::invalid_argument(
        "TrajectoryWriter: BodyTable sphere_body and sphere_radius "
        "must have one entry per child sphere");
  for (const int body : b.sphere_body)
    if (body < 0 || static_cast<std::size_t>(body) >= n)
      throw std::invalid_argument("TrajectoryWriter: BodyTable sphere_body " +
                                  std::to_string(body) + " is not a body index");
}

}  // namespace

TrajectoryWriter::TrajectoryWriter(std::filesystem::path h5_path, const BodyTable& bodies)
    : TrajectoryWriter(std::move(h5_path), bodies, Options{}) {}

TrajectoryWriter::TrajectoryWriter(std::filesystem::path h5_path, const BodyTable& bodies,
                                   Options options)
    : impl_(std::make_unique<Impl>()) {
  validate_bodies(bodies);
  if (options.compression_level < 0 || options.compression_level > 9)
    throw std::invalid_argument("TrajectoryWriter: compression_level must be 0..9");
  h5::silence_hdf5_errors();
  Impl& d = *impl_;
  d.h5_path = std::move(h5_path);
  d.xdmf_path = d.h5_path;
  d.xdmf_path.replace_extension(".xdmf");
  d.options = options;
  d.n = bodies.type.size();
  d.m = bodies.sphere_body.size();
  const auto parent =
      d.h5_path.has_parent_path() ? d.h5_path.parent_path() : std::filesystem::path(".");
  std::error_code ec;
  if (!std::filesystem::is_directory(parent, ec))
    throw InputError(d.h5_path, "cannot create the trajectory file: directory " + parent.string() +
                                    " does not exist");
  if (options.append && std::filesystem::exists(d.h5_path, ec))
    d.reopen(bodies);
  else
    d.create(bodies);
  d.write_xdmf();
}

TrajectoryWriter::~TrajectoryWriter() {
  try {
    if (impl_) close();
  } catch (...) {  // NOLINT(bugprone-empty-catch): a destructor must not throw; see close()
  }
}

TrajectoryWriter::TrajectoryWriter(TrajectoryWriter&&) noexcept = default;
TrajectoryWriter& TrajectoryWriter::operator=(TrajectoryWriter&&) noexcept = default;

TrajectoryWriter::Impl& TrajectoryWriter::live() {
  if (!impl_ || impl_->closed) throw std::logic_error("TrajectoryWriter: used after close()");
  return *impl_;
}

void TrajectoryWriter::set_attribute(const std::string& name, const std::string& value) {
  Impl& d = live();
  h5::write_string_attribute(d.file.get(), name, value, d.h5_path);
  d.flush();
}
void TrajectoryWriter::set_attribute(const std::string& name, const char* value) {
  set_attribute(name, std::string(value));
}
void TrajectoryWriter::set_attribute(const std::string& name, double value) {
  Impl& d = live();
  h5::write_double_attribute(d.file.get(), name, value, d.h5_path);
  d.flush();
}
void TrajectoryWriter::set_attribute(const std::string& name, std::int64_t value) {
  Impl& d = live();
  h5::write_int64_attribute(d.file.get(), name, value, d.h5_path);
  d.flush();
}

void TrajectoryWriter::set_parameters_json(const std::string& json) {
  Impl& d = live();
  nlohmann::json parsed;
  try {
    parsed = nlohmann::json::parse(json);
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(std::string("TrajectoryWriter::set_parameters_json: ") + e.what());
  }
  h5::write_string_attribute(d.file.get(), "parameters_json", json, d.h5_path);
  if (h5::link_exists(d.file.get(), "parameters"))
    h5::check_status(H5Ldelete(d.file.get(), "parameters", H5P_DEFAULT), d.h5_path,
                     "cannot replace group /parameters");
  h5::Handle g = h5::group_handle(
      H5Gcreate2(d.file.get(), "parameters", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), d.h5_path,
      "cannot create group /parameters");
  flatten_json(g.get(), parsed, "", d.h5_path);
  d.flush();
}

void TrajectoryWriter::append_frame(const FrameView& frame) {
  Impl& d = live();
  // Check everything before writing anything.
  require_size(frame.positions.size(), 3 * d.n, "positions");
  require_size(frame.orientations.size(), 4 * d.n, "orientations");
  require_size(frame.velocities.size(), 3 * d.n, "velocities");
  require_size(frame.angular_velocities.size(), 3 * d.n, "angular_velocities");
  require_size(frame.sphere_positions.size(), 3 * d.m, "sphere_positions");
  std::map<std::string, double> values;
  for (const auto& [name, value] : frame.scalars) {
    if (!valid_h5_name(name))
      throw std::invalid_argument("TrajectoryWriter::append_frame: scalar name '" + name +
                                  "' is empty or contains '/'");
    if (!values.emplace(name, value).second)
      throw std::invalid_argument("TrajectoryWriter::append_frame: scalar '" + name +
                                  "' given twice");
  }

  bool created = false;
  for (const auto& entry : values)
    if (d.scalar_index.find(entry.first) == d.scalar_index.end()) {
      d.create_scalar(entry.first);
      created = true;
    }
  // Capacity grows in steps of a quarter (at least 16 frames, 4096 contacts), so metadata
  // changes in O(log frames) flushes only; between them a frame changes raw data alone.
  const auto need = static_cast<hsize_t>(d.frames) + 1;
  bool grew = false;
  if (need > d.frame_capacity) {
    d.resize_all(std::max(need, d.frame_capacity + std::max<hsize_t>(16, d.frame_capacity / 4)),
                 false);
    grew = true;
  }
  if (d.options.write_contacts) {
    const auto rows = static_cast<hsize_t>(d.offsets.back()) + frame.contacts.size();
    if (rows > d.contact_capacity) {
      d.resize_contacts(
          std::max(rows, d.contact_capacity + std::max<hsize_t>(4096, d.contact_capacity / 4)),
          false);
      grew = true;
    }
  }
  // New objects and extents reach the disk before any raw data of this frame.
  if (created || grew) d.flush();

  const auto f = static_cast<hsize_t>(d.frames);
  const std::filesystem::path& p = d.h5_path;
  h5::write_rows(d.time, f, 1, H5T_NATIVE_DOUBLE, &frame.time, p);
  h5::write_rows(d.step, f, 1, H5T_NATIVE_INT64, &frame.step, p);
  h5::write_rows(d.position, f, 1, H5T_NATIVE_DOUBLE, frame.positions.data(), p);
  h5::write_rows(d.orientation, f, 1, H5T_NATIVE_DOUBLE, frame.orientations.data(), p);
  h5::write_rows(d.velocity, f, 1, H5T_NATIVE_DOUBLE, frame.velocities.data(), p);
  h5::write_rows(d.angular_velocity, f, 1, H5T_NATIVE_DOUBLE, frame.angular_velocities.data(), p);
  if (d.m > 0)
    h5::write_rows(d.sphere_position, f, 1, H5T_NATIVE_DOUBLE, frame.sphere_positions.data(), p);
  for (auto& [name, column] : d.scalars) {
    const auto it = values.find(name);
    const double v = it != values.end() ? it->second : std::numeric_limits<double>::quiet_NaN();
    h5::write_rows(column, f, 1, H5T_NATIVE_DOUBLE, &v, p);
  }

  std::int64_t next_offset = d.offsets.back();
  if (d.options.write_contacts) {
    const std::size_t c = frame.contacts.size();
    d.contact.write(static_cast<hsize_t>(d.offsets.back()), frame.contacts, p);
    next_offset += static_cast<std::int64_t>(c);
    h5::write_rows(d.contact_offset, f + 1, 1, H5T_NATIVE_INT64, &next_offset, p);
  }

  // The frame's data on disk first, then the counter (one aligned 8-byte write) and a second
  // flush. A kill before the counter reaches the disk leaves the old count, and the rows of the
  // torn frame are ignored by readers and overwritten on resume.
  d.flush();
  const std::int64_t count = d.frames + 1;
  h5::check_status(
      H5Dwrite(d.frame_counter.get(), H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, &count), p,
      "cannot write /frames/frame_count");
  d.flush();
  d.frames = count;
  d.times.push_back(frame.time);
  if (d.options.write_contacts) d.offsets.push_back(next_offset);

  const double interval = d.options.xdmf_interval;
  if (interval >= 0) {
    const std::chrono::duration<double> since = std::chrono::steady_clock::now() - d.last_xdmf;
    if (since.count() >= interval) d.write_xdmf();
  }
}

std::int64_t TrajectoryWriter::frames_written() const {
  return impl_ ? impl_->frames : 0;
}
const std::filesystem::path& TrajectoryWriter::h5_path() const {
  if (!impl_) throw std::logic_error("TrajectoryWriter: moved from");
  return impl_->h5_path;
}
const std::filesystem::path& TrajectoryWriter::xdmf_path() const {
  if (!impl_) throw std::logic_error("TrajectoryWriter: moved from");
  return impl_->xdmf_path;
}

void TrajectoryWriter::close() {
  if (!impl_ || impl_->closed) return;
  Impl& d = *impl_;
  d.closed = true;  // even if what follows throws: a second close() must not retry
  // Drop the preallocated rows so that the closed file holds exactly its frames.
  d.resize_all(static_cast<hsize_t>(d.frames), false);
  if (d.options.write_contacts) d.resize_contacts(static_cast<hsize_t>(d.offsets.back()), false);
  d.flush();
  d.write_xdmf();
  d.frame_counter.reset();
  for (h5::Column* c : {&d.time, &d.step, &d.position, &d.orientation, &d.velocity,
                        &d.angular_velocity, &d.sphere_position, &d.contact_offset})
    c->dataset.reset();
  for (h5::Column* c : d.contact.all()) c->dataset.reset();
  d.scalars.clear();
  d.scalars_group.reset();
  d.contacts_group.reset();
  d.frames_group.reset();
  h5::check_status(d.file.close(), d.h5_path, "cannot close the file");
}

}  // namespace seedsim::io
