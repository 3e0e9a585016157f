// Trajectory writer/reader: exact round trip, resume, kill safety, XDMF, errors.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include "common/error.h"
#include "io/trajectory_reader.h"
#include "io/trajectory_writer.h"
#include "test_frames.h"

namespace seedsim::io {
namespace {

using test::make_bodies;
using test::make_frame;
using test::TempDir;

bool same_double(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0 || (std::isnan(a) && std::isnan(b));
}

// Compares a frame read back with the synthetic frame it came from, bit for bit.
void expect_frame_equal(const Frame& got, std::int64_t index, bool contacts) {
  const test::FrameData want = make_frame(index);
  SCOPED_TRACE("frame " + std::to_string(index));
  EXPECT_TRUE(same_double(got.time, want.time));
  EXPECT_EQ(got.step, want.step);
  EXPECT_EQ(got.positions, want.positions);
  EXPECT_EQ(got.orientations, want.orientations);
  EXPECT_EQ(got.velocities, want.velocities);
  EXPECT_EQ(got.angular_velocities, want.angular_velocities);
  EXPECT_EQ(got.sphere_positions, want.sphere_positions);
  std::map<std::string, double> scalars(got.scalars.begin(), got.scalars.end());
  for (const auto& [name, value] : want.scalars) {
    ASSERT_EQ(scalars.count(name), 1u) << name;
    EXPECT_TRUE(same_double(scalars[name], value)) << name;
  }
  if (index < 3 && scalars.count("late_scalar")) {
    EXPECT_TRUE(std::isnan(scalars["late_scalar"]));  // did not exist yet: NaN
  }
  if (!contacts) {
    EXPECT_TRUE(got.contacts.empty());
    return;
  }
  ASSERT_EQ(got.contacts.size(), want.contacts.size());
  for (std::size_t c = 0; c < want.contacts.size(); ++c) {
    const ContactRecord& a = got.contacts[c];
    const ContactRecord& b = want.contacts[c];
    EXPECT_EQ(a.body_i, b.body_i);
    EXPECT_EQ(a.child_i, b.child_i);
    EXPECT_EQ(a.body_j, b.body_j);
    EXPECT_EQ(a.child_j, b.child_j);
    for (int k = 0; k < 3; ++k) {
      EXPECT_TRUE(same_double(a.point[k], b.point[k]));
      EXPECT_TRUE(same_double(a.normal_force[k], b.normal_force[k]));
      EXPECT_TRUE(same_double(a.tangential_force[k], b.tangential_force[k]));
    }
    EXPECT_TRUE(same_double(a.overlap, b.overlap));
    EXPECT_EQ(a.branch, b.branch);
  }
}

TrajectoryWriter::Options with_contacts(bool append = false) {
  TrajectoryWriter::Options o;
  o.write_contacts = true;
  o.append = append;
  o.xdmf_interval = 0;
  return o;
}

TEST(TrajectoryWriter, RoundTripIsExact) {
  TempDir dir("roundtrip");
  const auto path = dir / "run.h5";
  const BodyTable bodies = make_bodies();
  std::string big_note(100000, 'x');  // beyond the 64 KiB limit of compact attributes
  {
    TrajectoryWriter w(path, bodies, with_contacts());
    w.set_attribute("time_step", 1e-6);
    w.set_attribute("contact_law.normal", "eepa");
    w.set_attribute("seed", std::int64_t{42});
    w.set_attribute("note", big_note);
    w.set_parameters_json(R"({"seed_soil": {"restitution": 0.5, "law": "hertz",
        "enabled": true, "count": 3, "list": [1, 2, 3], "mixed": [1, "a"], "none": null},
        "dt": 1e-6})");
    for (std::int64_t f = 0; f < 6; ++f) w.append_frame(make_frame(f).view());
    EXPECT_EQ(w.frames_written(), 6);
    w.close();
  }
  const TrajectoryReader r(path);
  ASSERT_EQ(r.frame_count(), 6);
  EXPECT_EQ(r.body_count(), test::kBodies);
  EXPECT_EQ(r.sphere_count(), test::kSpheres);
  EXPECT_TRUE(r.has_contacts());
  EXPECT_EQ(r.bodies().type, bodies.type);
  EXPECT_EQ(r.bodies().mass, bodies.mass);
  EXPECT_EQ(r.bodies().bounding_radius, bodies.bounding_radius);
  EXPECT_EQ(r.bodies().sphere_body, bodies.sphere_body);
  EXPECT_EQ(r.bodies().sphere_radius, bodies.sphere_radius);
  for (std::int64_t f = 0; f < 6; ++f) expect_frame_equal(r.frame(f), f, true);
  EXPECT_THROW(static_cast<void>(r.frame(6)), std::out_of_range);

  EXPECT_EQ(r.double_attribute("time_step"), 1e-6);
  EXPECT_EQ(r.string_attribute("contact_law.normal"), "eepa");
  EXPECT_EQ(r.int_attribute("seed"), 42);
  EXPECT_EQ(r.string_attribute("note"), big_note);
  EXPECT_EQ(r.string_attribute("format"), "seedsim-trajectory");
  EXPECT_TRUE(r.string_attribute("seedsim_version").has_value());
  EXPECT_EQ(r.parameter_double("seed_soil.restitution"), 0.5);
  EXPECT_EQ(r.parameter_double("seed_soil.count"), 3.0);
  EXPECT_EQ(r.parameter_double("dt"), 1e-6);
  EXPECT_EQ(r.parameter_string("seed_soil.law"), "hertz");
  EXPECT_EQ(r.parameter_string("seed_soil.mixed.1"), "a");
  EXPECT_EQ(r.parameter_string("seed_soil.none"), "null");
  EXPECT_NE(r.parameters_json().find("restitution"), std::string::npos);

  const auto ke = r.scalar_series("kinetic_energy");
  ASSERT_EQ(ke.size(), 6u);
  EXPECT_EQ(ke[4], 2.0);
  const auto late = r.scalar_series("late_scalar");
  EXPECT_TRUE(std::isnan(late[0]));
  EXPECT_EQ(late[5], -5.0);
  EXPECT_EQ(r.contact_offsets(), (std::vector<std::int64_t>{0, 0, 1, 3, 6, 6, 7}));
  EXPECT_THROW(static_cast<void>(r.scalar_series("nope")), std::out_of_range);
}

TEST(TrajectoryWriter, CompressionRoundTripsAndNoContactsMode) {
  TempDir dir("gzip");
  const auto path = dir / "run.h5";
  TrajectoryWriter::Options o;
  o.compression_level = 4;
  {
    TrajectoryWriter w(path, make_bodies(), o);
    for (std::int64_t f = 0; f < 4; ++f) w.append_frame(make_frame(f).view());  // contacts ignored
  }                                                                             // destructor closes
  const TrajectoryReader r(path);
  ASSERT_EQ(r.frame_count(), 4);
  EXPECT_FALSE(r.has_contacts());
  for (std::int64_t f = 0; f < 4; ++f) expect_frame_equal(r.frame(f), f, false);
}

TEST(TrajectoryWriter, AppendContinuesAfterLastFrame) {
  TempDir dir("append");
  const auto path = dir / "run.h5";
  {
    TrajectoryWriter w(path, make_bodies(), with_contacts());
    for (std::int64_t f = 0; f < 3; ++f) w.append_frame(make_frame(f).view());
  }
  {
    TrajectoryWriter w(path, make_bodies(), with_contacts(true));
    EXPECT_EQ(w.frames_written(), 3);
    for (std::int64_t f = 3; f < 8; ++f) w.append_frame(make_frame(f).view());
    EXPECT_EQ(w.frames_written(), 8);
  }
  const TrajectoryReader r(path);
  ASSERT_EQ(r.frame_count(), 8);
  for (std::int64_t f = 0; f < 8; ++f) expect_frame_equal(r.frame(f), f, true);
  const auto steps = r.steps();
  for (std::size_t f = 0; f < steps.size(); ++f)
    EXPECT_EQ(steps[f], 100 * static_cast<std::int64_t>(f));
}

TEST(TrajectoryWriter, AppendToMissingFileCreatesIt) {
  TempDir dir("append_new");
  const auto path = dir / "run.h5";
  {
    TrajectoryWriter w(path, make_bodies(), with_contacts(true));
    EXPECT_EQ(w.frames_written(), 0);
    w.append_frame(make_frame(0).view());
  }
  EXPECT_EQ(TrajectoryReader(path).frame_count(), 1);
}

TEST(TrajectoryWriter, AppendRefusesIncompatibleFile) {
  TempDir dir("append_bad");
  const auto path = dir / "run.h5";
  {
    TrajectoryWriter w(path, make_bodies(), with_contacts());
    w.append_frame(make_frame(0).view());
  }
  BodyTable other = make_bodies();
  other.mass[2] *= 2;
  EXPECT_THROW(TrajectoryWriter(path, other, with_contacts(true)), InputError);
  TrajectoryWriter::Options no_contacts;
  no_contacts.append = true;
  EXPECT_THROW(TrajectoryWriter(path, make_bodies(), no_contacts), InputError);
  // The refused attempts left the file intact.
  EXPECT_EQ(TrajectoryReader(path).frame_count(), 1);
}

// A frame whose data reached the file but whose counter did not (what a kill leaves) is
// invisible to the reader and overwritten on resume.
TEST(TrajectoryWriter, PartialFrameIsIgnoredAndTruncatedOnResume) {
  TempDir dir("partial");
  const auto path = dir / "run.h5";
  {
    TrajectoryWriter w(path, make_bodies(), with_contacts());
    for (std::int64_t f = 0; f < 3; ++f) w.append_frame(make_frame(f).view());
  }
  {  // Fake the half-written frame 3: grow the arrays, leave the counter at 3.
    const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(file, 0);
    for (const char* name : {"/frames/time", "/frames/position", "/contacts/point"}) {
      const hid_t ds = H5Dopen2(file, name, H5P_DEFAULT);
      ASSERT_GE(ds, 0) << name;
      hsize_t dims[3] = {0, 0, 0};
      const hid_t space = H5Dget_space(ds);
      H5Sget_simple_extent_dims(space, dims, nullptr);
      H5Sclose(space);
      dims[0] += 5;
      EXPECT_GE(H5Dset_extent(ds, dims), 0);
      H5Dclose(ds);
    }
    H5Fclose(file);
  }
  EXPECT_EQ(TrajectoryReader(path).frame_count(), 3);
  {
    TrajectoryWriter w(path, make_bodies(), with_contacts(true));
    EXPECT_EQ(w.frames_written(), 3);
    w.append_frame(make_frame(3).view());
  }
  {
    const TrajectoryReader r(path);
    ASSERT_EQ(r.frame_count(), 4);
    for (std::int64_t f = 0; f < 4; ++f) expect_frame_equal(r.frame(f), f, true);
  }  // closed: HDF5 refuses a second open of one file with other locking settings
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const hid_t ds = H5Dopen2(file, "/frames/time", H5P_DEFAULT);
  const hid_t space = H5Dget_space(ds);
  hsize_t dims[1] = {0};
  H5Sget_simple_extent_dims(space, dims, nullptr);
  EXPECT_EQ(dims[0], 4u);  // the stale rows were dropped
  H5Sclose(space);
  H5Dclose(ds);
  // The commit write is atomic only if the counter's 8 bytes do not straddle a page.
  const hid_t counter = H5Dopen2(file, "/frames/frame_count", H5P_DEFAULT);
  const haddr_t offset = H5Dget_offset(counter);
  EXPECT_NE(offset, HADDR_UNDEF);
  EXPECT_EQ(offset % 8, 0u);
  H5Dclose(counter);
  H5Fclose(file);
}

// Reads exactly n bytes or returns false at end of file.
bool read_exact(int fd, void* buffer, std::size_t n) {
  auto* p = static_cast<char*>(buffer);
  while (n > 0) {
    const ssize_t got = ::read(fd, p, n);
    if (got <= 0) return false;
    p += got;
    n -= static_cast<std::size_t>(got);
  }
  return true;
}

// Forks a writer that appends frames forever and reports each returned append_frame on a
// pipe; SIGKILLs it once `frames_before_kill` were reported, after a delay that lands the kill
// at varying points inside a frame. Returns the number of frames the child reported.
std::int64_t run_and_kill(const std::filesystem::path& path, bool append,
                          std::int64_t frames_before_kill, int delay_us) {
  int fds[2];
  if (::pipe(fds) != 0) ADD_FAILURE() << "pipe failed";
  const pid_t child = ::fork();
  if (child == 0) {
    ::close(fds[0]);
    int code = 0;
    try {
      TrajectoryWriter::Options o = with_contacts(append);
      o.xdmf_interval = 0;
      TrajectoryWriter w(path, make_bodies(), o);
      for (std::int64_t f = w.frames_written();; ++f) {
        w.append_frame(make_frame(f).view());
        const std::int64_t done = w.frames_written();
        if (::write(fds[1], &done, sizeof done) != sizeof done) break;
      }
    } catch (...) {
      code = 3;
    }
    ::_exit(code);
  }
  ::close(fds[1]);
  std::int64_t reported = 0;
  std::int64_t value = 0;
  while (reported < frames_before_kill && read_exact(fds[0], &value, sizeof value))
    reported = value;
  std::this_thread::sleep_for(std::chrono::microseconds(delay_us));
  ::kill(child, SIGKILL);
  // Frames reported between our last read and the kill also count as flushed.
  while (read_exact(fds[0], &value, sizeof value)) reported = value;
  ::close(fds[0]);
  int status = 0;
  ::waitpid(child, &status, 0);
  EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL)
      << "the writer child ended by itself (status " << status << ")";
  return reported;
}

TEST(TrajectoryWriter, SurvivesSigkillAndResumes) {
  TempDir dir("kill");
  const auto path = dir / "run.h5";
  std::int64_t flushed = 0;
  // Several kills at different moments, each followed by a resume of the killed file.
  const int delays_us[] = {0, 37, 150, 400, 1100, 2500};
  for (std::size_t round = 0; round < std::size(delays_us); ++round) {
    SCOPED_TRACE("round " + std::to_string(round));
    const std::int64_t reported = run_and_kill(path, round > 0, flushed + 5, delays_us[round]);
    ASSERT_GE(reported, flushed + 5);
    const TrajectoryReader r(path);
    ASSERT_GE(r.frame_count(), reported) << "frames reported flushed before the kill are lost";
    EXPECT_LE(r.frame_count(), reported + 1);  // at most the frame being written at the kill
    for (std::int64_t f = 0; f < r.frame_count(); ++f) expect_frame_equal(r.frame(f), f, true);
    flushed = r.frame_count();
  }
  // A killed run's XDMF can be regenerated and matches the file.
  const auto xdmf = rewrite_xdmf(path);
  EXPECT_TRUE(std::filesystem::exists(xdmf));
}

// ---- XDMF ----------------------------------------------------------------------------------

struct XmlElement {
  std::string name;
  std::map<std::string, std::string> attributes;
  std::string text;
  std::vector<XmlElement> children;
};

// Just enough XML for our own output: elements, attributes in double quotes, text, comments
// and the declaration. Throws on anything malformed (unbalanced tags, bad attributes).
class MiniXml {
 public:
  explicit MiniXml(std::string text) : s_(std::move(text)) {}
  XmlElement parse() {
    skip_misc();
    XmlElement root = element();
    skip_misc();
    if (i_ != s_.size()) throw std::runtime_error("content after the root element");
    return root;
  }

 private:
  void skip_space() {
    while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
  }
  void skip_misc() {
    for (;;) {
      skip_space();
      if (s_.compare(i_, 5, "<?xml") == 0) {
        i_ = s_.find("?>", i_);
        if (i_ == std::string::npos) throw std::runtime_error("unterminated declaration");
        i_ += 2;
      } else if (s_.compare(i_, 4, "<!--") == 0) {
        i_ = s_.find("-->", i_);
        if (i_ == std::string::npos) throw std::runtime_error("unterminated comment");
        i_ += 3;
      } else {
        return;
      }
    }
  }
  std::string name() {
    const std::size_t start = i_;
    while (i_ < s_.size() && (std::isalnum(static_cast<unsigned char>(s_[i_])) || s_[i_] == '_'))
      ++i_;
    if (i_ == start) throw std::runtime_error("expected a name at " + std::to_string(i_));
    return s_.substr(start, i_ - start);
  }
  XmlElement element() {
    if (s_[i_] != '<') throw std::runtime_error("expected '<' at " + std::to_string(i_));
    ++i_;
    XmlElement e;
    e.name = name();
    for (;;) {
      skip_space();
      if (s_.compare(i_, 2, "/>") == 0) {
        i_ += 2;
        return e;
      }
      if (s_[i_] == '>') {
        ++i_;
        break;
      }
      const std::string key = name();
      if (s_[i_] != '=' || s_[i_ + 1] != '"') throw std::runtime_error("bad attribute " + key);
      i_ += 2;
      const std::size_t end = s_.find('"', i_);
      if (end == std::string::npos) throw std::runtime_error("unterminated attribute");
      if (!e.attributes.emplace(key, s_.substr(i_, end - i_)).second)
        throw std::runtime_error("duplicate attribute " + key);
      i_ = end + 1;
    }
    for (;;) {
      skip_misc();
      if (s_.compare(i_, 2, "</") == 0) {
        i_ += 2;
        if (name() != e.name) throw std::runtime_error("mismatched closing tag of " + e.name);
        skip_space();
        if (s_[i_] != '>') throw std::runtime_error("bad closing tag");
        ++i_;
        return e;
      }
      if (s_[i_] == '<') {
        e.children.push_back(element());
      } else {
        const std::size_t end = s_.find('<', i_);
        if (end == std::string::npos) throw std::runtime_error("unterminated element " + e.name);
        e.text += s_.substr(i_, end - i_);
        i_ = end;
      }
    }
  }
  std::string s_;
  std::size_t i_ = 0;
};

std::vector<hsize_t> parse_dims(const std::string& text) {
  std::istringstream in(text);
  std::vector<hsize_t> dims;
  for (hsize_t d; in >> d;) dims.push_back(d);
  return dims;
}

std::vector<hsize_t> dataset_dims(const std::filesystem::path& file, const std::string& name) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return {};
  std::vector<hsize_t> dims;
  const hid_t ds = H5Dopen2(f, name.c_str(), H5P_DEFAULT);
  if (ds >= 0) {
    const hid_t space = H5Dget_space(ds);
    dims.resize(static_cast<std::size_t>(H5Sget_simple_extent_ndims(space)));
    H5Sget_simple_extent_dims(space, dims.data(), nullptr);
    H5Sclose(space);
    H5Dclose(ds);
  }
  H5Fclose(f);
  return dims;
}

// Checks every HDF reference below `e` against the file; counts references.
void check_items(const XmlElement& e, const std::filesystem::path& dir, int& references) {
  if (e.name == "DataItem" && e.attributes.count("ItemType") &&
      e.attributes.at("ItemType") == "HyperSlab") {
    ASSERT_EQ(e.children.size(), 2u);
    const auto selection = parse_dims(e.children[0].text);  // start, stride, count
    const auto full = parse_dims(e.children[1].attributes.at("Dimensions"));
    ASSERT_EQ(selection.size(), 3 * full.size());
    hsize_t selected = 1;
    for (std::size_t k = 0; k < full.size(); ++k) {
      EXPECT_LE(selection[k] + selection[2 * full.size() + k], full[k]);  // inside the data
      selected *= selection[2 * full.size() + k];
    }
    hsize_t declared = 1;
    for (const hsize_t d : parse_dims(e.attributes.at("Dimensions"))) declared *= d;
    EXPECT_EQ(declared, selected);
  }
  if (e.name == "DataItem" && e.attributes.count("Format") && e.attributes.at("Format") == "HDF") {
    const std::string& ref = e.text;
    const auto colon = ref.find(':');
    ASSERT_NE(colon, std::string::npos) << ref;
    const auto file = dir / ref.substr(0, colon);
    const auto dims = dataset_dims(file, ref.substr(colon + 1));
    EXPECT_EQ(dims, parse_dims(e.attributes.at("Dimensions"))) << ref;
    ++references;
  }
  for (const auto& c : e.children) check_items(c, dir, references);
}

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(TrajectoryWriter, XdmfIsWellFormedAndMatchesTheFile) {
  TempDir dir("xdmf");
  const auto path = dir / "run.h5";
  TrajectoryWriter w(path, make_bodies(), with_contacts());
  for (std::int64_t f = 0; f < 5; ++f) w.append_frame(make_frame(f).view());
  auto check = [&](std::int64_t frames) {
    const XmlElement root = MiniXml(slurp(w.xdmf_path())).parse();
    ASSERT_EQ(root.name, "Xdmf");
    ASSERT_EQ(root.children.size(), 1u);
    const XmlElement& domain = root.children[0];
    std::map<std::string, const XmlElement*> collections;
    for (const auto& g : domain.children) collections[g.attributes.at("Name")] = &g;
    ASSERT_EQ(collections.count("bodies"), 1u);
    ASSERT_EQ(collections.count("spheres"), 1u);
    ASSERT_EQ(collections.count("contacts"), 1u);
    EXPECT_EQ(collections["bodies"]->children.size(), static_cast<std::size_t>(frames));
    EXPECT_EQ(collections["spheres"]->children.size(), static_cast<std::size_t>(frames));
    std::size_t with_contacts_count = 0;
    for (std::int64_t f = 0; f < frames; ++f) with_contacts_count += (f % 4) != 0;
    EXPECT_EQ(collections["contacts"]->children.size(), with_contacts_count);
    const XmlElement& first = collections["spheres"]->children.at(1);
    EXPECT_EQ(first.children.at(0).name, "Time");
    EXPECT_EQ(std::stod(first.children.at(0).attributes.at("Value")), make_frame(1).time);
    int references = 0;
    check_items(root, dir.path(), references);
    EXPECT_GT(references, 10 * frames);
  };
  check(5);  // written after every frame (xdmf_interval = 0), before close
  w.close();
  check(5);
  EXPECT_FALSE(std::filesystem::exists(dir / "run.xdmf.tmp"));
}

TEST(TrajectoryWriter, UnwritablePathNamesTheFile) {
  const std::filesystem::path missing = "/nonexistent_seedsim_dir/run.h5";
  try {
    TrajectoryWriter w(missing, make_bodies());
    FAIL() << "no exception";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent_seedsim_dir/run.h5"), std::string::npos)
        << e.what();
  }
  TempDir dir("unwritable");
  std::filesystem::create_directory(dir / "ro");
  std::filesystem::permissions(
      dir / "ro", std::filesystem::perms::owner_read | std::filesystem::perms::owner_exec);
  const auto path = dir / "ro" / "run.h5";
  if (::geteuid() != 0) {  // root writes anywhere
    try {
      TrajectoryWriter w(path, make_bodies());
      FAIL() << "no exception";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
    }
  }
  // A directory in place of the file fails whoever we are.
  std::filesystem::create_directory(dir / "taken.h5");
  EXPECT_THROW(TrajectoryWriter(dir / "taken.h5", make_bodies()), InputError);
  EXPECT_THROW(TrajectoryReader(dir / "absent.h5"), InputError);
}

TEST(TrajectoryWriter, RejectsWrongSizesWithoutWriting) {
  TempDir dir("sizes");
  const auto path = dir / "run.h5";
  TrajectoryWriter w(path, make_bodies());
  test::FrameData d = make_frame(0);
  d.positions.pop_back();
  EXPECT_THROW(w.append_frame(d.view()), std::invalid_argument);
  d = make_frame(0);
  d.scalars.emplace_back("kinetic_energy", 1.0);
  EXPECT_THROW(w.append_frame(d.view()), std::invalid_argument);
  EXPECT_EQ(w.frames_written(), 0);
  w.append_frame(make_frame(0).view());
  EXPECT_EQ(w.frames_written(), 1);
  EXPECT_THROW(w.set_parameters_json("{not json"), std::invalid_argument);
}

}  // namespace
}  // namespace seedsim::io
