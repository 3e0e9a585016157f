#include "io/trajectory_reader.h"

#include <algorithm>
#include <limits>
#include <stdexcept>

#include "common/error.h"
#include "io/contact_columns.h"
#include "io/h5_column.h"
#include "io/hdf5_util.h"

namespace seedsim::io {

namespace {
template <class T>
std::vector<T> read_all(hid_t group, const std::string& name, hid_t mem_type,
                        const std::filesystem::path& file) {
  h5::Handle dataset = h5::dataset_handle(H5Dopen2(group, name.c_str(), H5P_DEFAULT), file,
                                          "cannot open dataset /bodies/" + name);
  const auto dims = h5::extent(dataset.get(), file);
  if (dims.size() != 1) h5::fail(file, "dataset /bodies/" + name + " is not one-dimensional");
  std::vector<T> values(dims[0]);
  h5::read_fixed(group, name, mem_type, dims[0], values.data(), file);
  return values;
}
}  // namespace

struct TrajectoryReader::Impl {
  std::filesystem::path path;
  h5::Handle file;
  h5::Handle parameters;  // invalid when the file has no /parameters
  BodyTable bodies;
  std::int64_t frames = 0;
  h5::Column time, step, position, orientation, velocity, angular_velocity, sphere_position;
  bool contacts = false;
  h5::Column contact_offset;
  h5::ContactColumns contact;
  std::vector<std::pair<std::string, h5::Column>> scalars;
};

TrajectoryReader::TrajectoryReader(const std::filesystem::path& h5_path)
    : impl_(std::make_unique<Impl>()) {
  h5::silence_hdf5_errors();
  Impl& d = *impl_;
  d.path = h5_path;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(h5_path, ec))
    throw InputError(h5_path, "trajectory file does not exist");
  h5::Handle fapl = h5::plist_handle(H5Pcreate(H5P_FILE_ACCESS), h5_path, "cannot create fapl");
  h5::check_status(H5Pset_file_locking(fapl.get(), false, true), h5_path,
                   "cannot disable file locking");
  const hid_t id = H5Fopen(h5_path.c_str(), H5F_ACC_RDONLY, fapl.get());
  if (id < 0)
    throw InputError(h5_path,
                     "cannot open the trajectory file (HDF5: " + h5::take_error_message() + ")");
  d.file = h5::Handle(id, H5Fclose);
  const hid_t root = d.file.get();
  const auto format = h5::read_string_attribute(root, "format", h5_path);
  if (!format || *format != "seedsim-trajectory")
    throw InputError(h5_path,
                     "is not a seedsim trajectory (no root attribute "
                     "format = \"seedsim-trajectory\")");

  {
    h5::Handle g = h5::group_handle(H5Gopen2(root, "bodies", H5P_DEFAULT), h5_path,
                                    "cannot open group /bodies");
    d.bodies.type = read_all<int>(g.get(), "type", H5T_NATIVE_INT, h5_path);
    d.bodies.mass = read_all<double>(g.get(), "mass", H5T_NATIVE_DOUBLE, h5_path);
    d.bodies.bounding_radius =
        read_all<double>(g.get(), "bounding_radius", H5T_NATIVE_DOUBLE, h5_path);
    d.bodies.sphere_body = read_all<int>(g.get(), "sphere_body", H5T_NATIVE_INT, h5_path);
    d.bodies.sphere_radius = read_all<double>(g.get(), "sphere_radius", H5T_NATIVE_DOUBLE, h5_path);
  }

  h5::Handle fg =
      h5::group_handle(H5Gopen2(root, "frames", H5P_DEFAULT), h5_path, "cannot open group /frames");
  std::optional<std::int64_t> counter;
  if (h5::link_exists(fg.get(), "frame_count")) {
    std::int64_t value = 0;
    h5::read_fixed(fg.get(), "frame_count", H5T_NATIVE_INT64, 1, &value, h5_path);
    counter = value;
  }
  if (!counter) throw InputError(h5_path, "has no frame counter (/frames/frame_count)");
  d.time = h5::open_column(fg.get(), "/frames", "time", h5_path);
  d.step = h5::open_column(fg.get(), "/frames", "step", h5_path);
  d.position = h5::open_column(fg.get(), "/frames", "position", h5_path);
  d.orientation = h5::open_column(fg.get(), "/frames", "orientation", h5_path);
  d.velocity = h5::open_column(fg.get(), "/frames", "velocity", h5_path);
  d.angular_velocity = h5::open_column(fg.get(), "/frames", "angular_velocity", h5_path);
  if (!d.bodies.sphere_body.empty())
    d.sphere_position = h5::open_column(fg.get(), "/frames", "sphere_position", h5_path);
  // The counter is the truth; the extents can only be larger (a frame being written).
  hsize_t rows = std::numeric_limits<hsize_t>::max();
  for (const h5::Column* c :
       {&d.time, &d.step, &d.position, &d.orientation, &d.velocity, &d.angular_velocity})
    rows = std::min(rows, c->rows);
  if (d.sphere_position.dataset.valid()) rows = std::min(rows, d.sphere_position.rows);
  if (*counter < 0 || static_cast<hsize_t>(*counter) > rows)
    throw InputError(h5_path, "frame counter " + std::to_string(*counter) +
                                  " exceeds the frames stored (" + std::to_string(rows) + ")");
  d.frames = *counter;

  {
    h5::Handle sg = h5::group_handle(H5Gopen2(fg.get(), "scalars", H5P_DEFAULT), h5_path,
                                     "cannot open group /frames/scalars");
    H5G_info_t info{};
    h5::check_status(H5Gget_info(sg.get(), &info), h5_path, "cannot list /frames/scalars");
    for (hsize_t i = 0; i < info.nlinks; ++i) {
      const ssize_t len =
          H5Lget_name_by_idx(sg.get(), ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
      if (len < 0) h5::fail(h5_path, "cannot list /frames/scalars");
      std::string name(static_cast<std::size_t>(len), '\0');
      H5Lget_name_by_idx(sg.get(), ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(),
                         static_cast<std::size_t>(len) + 1, H5P_DEFAULT);
      d.scalars.emplace_back(name, h5::open_column(sg.get(), "/frames/scalars", name, h5_path));
    }
  }

  d.contacts = h5::link_exists(root, "contacts");
  if (d.contacts) {
    d.contact_offset = h5::open_column(fg.get(), "/frames", "contact_offset", h5_path);
    h5::Handle cg = h5::group_handle(H5Gopen2(root, "contacts", H5P_DEFAULT), h5_path,
                                     "cannot open group /contacts");
    d.contact.open(cg.get(), h5_path);
  }
  if (h5::link_exists(root, "parameters"))
    d.parameters = h5::group_handle(H5Gopen2(root, "parameters", H5P_DEFAULT), h5_path,
                                    "cannot open group /parameters");
}

TrajectoryReader::~TrajectoryReader() = default;
TrajectoryReader::TrajectoryReader(TrajectoryReader&&) noexcept = default;
TrajectoryReader& TrajectoryReader::operator=(TrajectoryReader&&) noexcept = default;

std::int64_t TrajectoryReader::frame_count() const {
  return impl_->frames;
}
std::size_t TrajectoryReader::body_count() const {
  return impl_->bodies.type.size();
}
std::size_t TrajectoryReader::sphere_count() const {
  return impl_->bodies.sphere_body.size();
}
bool TrajectoryReader::has_contacts() const {
  return impl_->contacts;
}
const BodyTable& TrajectoryReader::bodies() const {
  return impl_->bodies;
}
const std::filesystem::path& TrajectoryReader::path() const {
  return impl_->path;
}

Frame TrajectoryReader::frame(std::int64_t index) const {
  const Impl& d = *impl_;
  if (index < 0 || index >= d.frames)
    throw std::out_of_range(d.path.string() + ": frame " + std::to_string(index) +
                            " requested, the file has " + std::to_string(d.frames));
  const auto f = static_cast<hsize_t>(index);
  const std::size_t n = body_count();
  const std::size_t m = sphere_count();
  const auto& p = d.path;
  Frame out;
  h5::read_rows(d.time, f, 1, H5T_NATIVE_DOUBLE, &out.time, p);
  h5::read_rows(d.step, f, 1, H5T_NATIVE_INT64, &out.step, p);
  out.positions.resize(3 * n);
  out.orientations.resize(4 * n);
  out.velocities.resize(3 * n);
  out.angular_velocities.resize(3 * n);
  out.sphere_positions.resize(3 * m);
  h5::read_rows(d.position, f, 1, H5T_NATIVE_DOUBLE, out.positions.data(), p);
  h5::read_rows(d.orientation, f, 1, H5T_NATIVE_DOUBLE, out.orientations.data(), p);
  h5::read_rows(d.velocity, f, 1, H5T_NATIVE_DOUBLE, out.velocities.data(), p);
  h5::read_rows(d.angular_velocity, f, 1, H5T_NATIVE_DOUBLE, out.angular_velocities.data(), p);
  if (m > 0)
    h5::read_rows(d.sphere_position, f, 1, H5T_NATIVE_DOUBLE, out.sphere_positions.data(), p);
  for (const auto& [name, column] : d.scalars) {
    double v = 0;
    h5::read_rows(column, f, 1, H5T_NATIVE_DOUBLE, &v, p);
    out.scalars.emplace_back(name, v);
  }
  if (d.contacts) {
    std::int64_t range[2] = {0, 0};
    h5::read_rows(d.contact_offset, f, 2, H5T_NATIVE_INT64, range, p);
    if (range[0] < 0 || range[1] < range[0])
      h5::fail(p, "/frames/contact_offset is not increasing at frame " + std::to_string(index));
    const auto first = static_cast<hsize_t>(range[0]);
    const auto c = static_cast<std::size_t>(range[1] - range[0]);
    out.contacts = d.contact.read(first, c, p);
  }
  return out;
}

std::vector<double> TrajectoryReader::times() const {
  std::vector<double> out(static_cast<std::size_t>(impl_->frames));
  h5::read_rows(impl_->time, 0, out.size(), H5T_NATIVE_DOUBLE, out.data(), impl_->path);
  return out;
}

std::vector<std::int64_t> TrajectoryReader::steps() const {
  std::vector<std::int64_t> out(static_cast<std::size_t>(impl_->frames));
  h5::read_rows(impl_->step, 0, out.size(), H5T_NATIVE_INT64, out.data(), impl_->path);
  return out;
}

std::vector<std::string> TrajectoryReader::scalar_names() const {
  std::vector<std::string> names;
  for (const auto& entry : impl_->scalars) names.push_back(entry.first);
  return names;
}

std::vector<double> TrajectoryReader::scalar_series(const std::string& name) const {
  for (const auto& [key, column] : impl_->scalars)
    if (key == name) {
      std::vector<double> out(static_cast<std::size_t>(impl_->frames));
      h5::read_rows(column, 0, out.size(), H5T_NATIVE_DOUBLE, out.data(), impl_->path);
      return out;
    }
  throw std::out_of_range(impl_->path.string() + ": no scalar series '" + name + "'");
}

std::vector<std::int64_t> TrajectoryReader::contact_offsets() const {
  if (!impl_->contacts) return {};
  std::vector<std::int64_t> out(static_cast<std::size_t>(impl_->frames) + 1);
  h5::read_rows(impl_->contact_offset, 0, out.size(), H5T_NATIVE_INT64, out.data(), impl_->path);
  return out;
}

std::optional<std::string> TrajectoryReader::string_attribute(const std::string& name) const {
  return h5::read_string_attribute(impl_->file.get(), name, impl_->path);
}
std::optional<double> TrajectoryReader::double_attribute(const std::string& name) const {
  return h5::read_double_attribute(impl_->file.get(), name, impl_->path);
}
std::optional<std::int64_t> TrajectoryReader::int_attribute(const std::string& name) const {
  return h5::read_int64_attribute(impl_->file.get(), name, impl_->path);
}
std::optional<double> TrajectoryReader::parameter_double(const std::string& key) const {
  if (!impl_->parameters.valid()) return std::nullopt;
  return h5::read_double_attribute(impl_->parameters.get(), key, impl_->path);
}
std::optional<std::string> TrajectoryReader::parameter_string(const std::string& key) const {
  if (!impl_->parameters.valid()) return std::nullopt;
  return h5::read_string_attribute(impl_->parameters.get(), key, impl_->path);
}
std::string TrajectoryReader::parameters_json() const {
  return string_attribute("parameters_json").value_or("");
}

std::filesystem::path rewrite_xdmf(const std::filesystem::path& h5_path) {
  // Reopening for append is the repair: it drops a half-written frame, so that the extents the
  // XDMF declares are the datasets' real extents, and then writes the XDMF.
  BodyTable bodies;
  TrajectoryWriter::Options options;
  {
    const TrajectoryReader reader(h5_path);
    bodies = reader.bodies();
    options.write_contacts = reader.has_contacts();
  }
  options.append = true;
  options.xdmf_interval = -1;
  TrajectoryWriter writer(h5_path, bodies, options);
  writer.close();
  return writer.xdmf_path();
}

}  // namespace seedsim::io
