#include "sweep/sweep_file.h"

#include <hdf5.h>
#include <unistd.h>

#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>

namespace seedsim::sweep {

namespace {

// ---- minimal HDF5 helpers (RAII; errors name the file) ----------------------------------------

struct H {
  hid_t id = H5I_INVALID_HID;
  herr_t (*close)(hid_t) = nullptr;
  H(hid_t i, herr_t (*c)(hid_t)) : id(i), close(c) {}
  H(const H&) = delete;
  H& operator=(const H&) = delete;
  ~H() {
    if (id >= 0 && close) close(id);
  }
  operator hid_t() const { return id; }
};

[[noreturn]] void fail(const std::filesystem::path& f, const std::string& what) {
  throw std::runtime_error(f.string() + ": HDF5: " + what);
}
hid_t ok(hid_t id, const std::filesystem::path& f, const std::string& what) {
  if (id < 0) fail(f, what);
  return id;
}
void ok_status(herr_t s, const std::filesystem::path& f, const std::string& what) {
  if (s < 0) fail(f, what);
}

void write_str_attr(hid_t obj, const std::string& name, const std::string& v,
                    const std::filesystem::path& f) {
  H type(ok(H5Tcopy(H5T_C_S1), f, "string type"), H5Tclose);
  H5Tset_size(type, H5T_VARIABLE);
  H5Tset_cset(type, H5T_CSET_UTF8);
  H space(ok(H5Screate(H5S_SCALAR), f, "scalar space"), H5Sclose);
  H a(ok(H5Acreate2(obj, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT), f,
         "attribute " + name),
      H5Aclose);
  const char* p = v.c_str();
  ok_status(H5Awrite(a, type, &p), f, "attribute " + name);
}

std::string read_str_attr(hid_t obj, const std::string& name, const std::filesystem::path& f) {
  if (H5Aexists(obj, name.c_str()) <= 0) fail(f, "attribute '" + name + "' missing");
  H a(ok(H5Aopen(obj, name.c_str(), H5P_DEFAULT), f, "attribute " + name), H5Aclose);
  H type(ok(H5Tcopy(H5T_C_S1), f, "string type"), H5Tclose);
  H5Tset_size(type, H5T_VARIABLE);
  H5Tset_cset(type, H5T_CSET_UTF8);
  char* p = nullptr;
  ok_status(H5Aread(a, type, &p), f, "attribute " + name);
  std::string s = p ? p : "";
  H space(H5Aget_space(a), H5Sclose);
  H5Dvlen_reclaim(type, space, H5P_DEFAULT, &p);
  return s;
}

void write_i64_attr(hid_t obj, const std::string& name, std::int64_t v,
                    const std::filesystem::path& f) {
  H space(ok(H5Screate(H5S_SCALAR), f, "scalar space"), H5Sclose);
  H a(ok(H5Acreate2(obj, name.c_str(), H5T_STD_I64LE, space, H5P_DEFAULT, H5P_DEFAULT), f,
         "attribute " + name),
      H5Aclose);
  ok_status(H5Awrite(a, H5T_NATIVE_INT64, &v), f, "attribute " + name);
}

std::int64_t read_i64_attr(hid_t obj, const std::string& name, const std::filesystem::path& f) {
  if (H5Aexists(obj, name.c_str()) <= 0) fail(f, "attribute '" + name + "' missing");
  H a(ok(H5Aopen(obj, name.c_str(), H5P_DEFAULT), f, "attribute " + name), H5Aclose);
  std::int64_t v = 0;
  ok_status(H5Aread(a, H5T_NATIVE_INT64, &v), f, "attribute " + name);
  return v;
}

void write_dataset(hid_t loc, const std::string& name, hid_t file_type, hid_t mem_type,
                   const std::vector<hsize_t>& dims, const void* data,
                   const std::filesystem::path& f) {
  H space(ok(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), f,
             "space of " + name),
          H5Sclose);
  H d(ok(H5Dcreate2(loc, name.c_str(), file_type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), f,
         "dataset " + name),
      H5Dclose);
  const bool empty = [&] {
    for (hsize_t n : dims)
      if (n == 0) return true;
    return false;
  }();
  if (!empty) ok_status(H5Dwrite(d, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), f, name);
}

void write_strings(hid_t loc, const std::string& name, const std::vector<std::string>& v,
                   const std::filesystem::path& f) {
  H type(ok(H5Tcopy(H5T_C_S1), f, "string type"), H5Tclose);
  H5Tset_size(type, H5T_VARIABLE);
  H5Tset_cset(type, H5T_CSET_UTF8);
  std::vector<const char*> p;
  for (const auto& s : v) p.push_back(s.c_str());
  write_dataset(loc, name, type, type, {v.size()}, p.data(), f);
}

std::vector<hsize_t> dims_of(hid_t d) {
  H space(H5Dget_space(d), H5Sclose);
  const int n = H5Sget_simple_extent_ndims(space);
  std::vector<hsize_t> dims(static_cast<std::size_t>(std::max(n, 0)));
  if (n > 0) H5Sget_simple_extent_dims(space, dims.data(), nullptr);
  return dims;
}

template <class T>
std::vector<T> read_numbers(hid_t loc, const std::string& name, hid_t mem_type,
                            const std::filesystem::path& f) {
  H d(ok(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), f, "dataset " + name), H5Dclose);
  std::size_t n = 1;
  for (hsize_t k : dims_of(d)) n *= static_cast<std::size_t>(k);
  std::vector<T> v(n);
  if (n > 0) ok_status(H5Dread(d, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), f, name);
  return v;
}

std::vector<std::string> read_strings(hid_t loc, const std::string& name,
                                      const std::filesystem::path& f) {
  H d(ok(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), f, "dataset " + name), H5Dclose);
  H type(ok(H5Tcopy(H5T_C_S1), f, "string type"), H5Tclose);
  H5Tset_size(type, H5T_VARIABLE);
  H5Tset_cset(type, H5T_CSET_UTF8);
  const auto dims = dims_of(d);
  const std::size_t n = dims.empty() ? 0 : static_cast<std::size_t>(dims[0]);
  std::vector<char*> p(n, nullptr);
  if (n > 0) ok_status(H5Dread(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, p.data()), f, name);
  std::vector<std::string> v;
  for (char* s : p) v.emplace_back(s ? s : "");
  if (n > 0) {
    H space(H5Dget_space(d), H5Sclose);
    H5Dvlen_reclaim(type, space, H5P_DEFAULT, p.data());
  }
  return v;
}

std::string first_difference(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (true) {
    const std::size_t ea = a.find('\n', i), eb = b.find('\n', j);
    const std::string la = a.substr(i, ea == std::string::npos ? std::string::npos : ea - i);
    const std::string lb = b.substr(j, eb == std::string::npos ? std::string::npos : eb - j);
    if (la != lb) return "file has '" + la + "', this sweep '" + lb + "'";
    if (ea == std::string::npos || eb == std::string::npos) return "lengths differ";
    i = ea + 1;
    j = eb + 1;
  }
}

void quiet_hdf5() {
  static const bool once = [] {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    return true;
  }();
  static_cast<void>(once);
}

void load(const std::filesystem::path& file, SweepSpec& spec, std::vector<RunResult>& results,
          std::int64_t& next_finished) {
  quiet_hdf5();
  H f(ok(H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), file, "cannot open"), H5Fclose);
  H root(ok(H5Gopen2(f, "/", H5P_DEFAULT), file, "root group"), H5Gclose);
  if (read_str_attr(root, "format", file) != "seedsim sweep v1")
    fail(file, "not a seedsim sweep file (attribute 'format')");
  spec.scenario.name = read_str_attr(root, "scenario", file);
  spec.scenario.preset = read_str_attr(root, "preset", file);
  spec.scenario.params = read_str_attr(root, "params", file);
  spec.scenario.contacts = read_str_attr(root, "contacts", file);
  spec.scenario.seed_key = read_str_attr(root, "seed_key", file);
  spec.label = read_str_attr(root, "label", file);
  spec.base_seed = read_i64_attr(root, "base_seed", file);
  spec.replicates = static_cast<std::size_t>(read_i64_attr(root, "replicates", file));
  spec.scenario.sets = read_strings(f, "/fixed_sets", file);
  spec.factor_keys = read_strings(f, "/factors", file);
  const auto pts = read_numbers<double>(f, "/points", H5T_NATIVE_DOUBLE, file);
  const auto k = static_cast<Eigen::Index>(spec.factor_keys.size());
  const Eigen::Index p =
      k > 0 ? static_cast<Eigen::Index>(pts.size()) / k : read_i64_attr(root, "point_count", file);
  spec.points.resize(p, k);
  for (Eigen::Index i = 0; i < p; ++i)
    for (Eigen::Index j = 0; j < k; ++j)
      spec.points(i, j) = pts[static_cast<std::size_t>(i * k + j)];
  const auto status = read_numbers<std::int8_t>(f, "/runs/status", H5T_NATIVE_INT8, file);
  const auto finished = read_numbers<std::int64_t>(f, "/runs/finished", H5T_NATIVE_INT64, file);
  const auto wall = read_numbers<double>(f, "/runs/wall_time_s", H5T_NATIVE_DOUBLE, file);
  const auto error = read_strings(f, "/runs/error", file);
  const auto summary = read_strings(f, "/runs/summary_json", file);
  if (status.size() != spec.run_count()) fail(file, "/runs/status has the wrong length");
  results.assign(status.size(), {});
  next_finished = 0;
  for (std::size_t i = 0; i < status.size(); ++i) {
    results[i].status = static_cast<Status>(status[i]);
    results[i].finished = finished[i];
    results[i].wall_time_s = wall[i];
    results[i].error = error[i];
    results[i].summary_json = summary[i];
    next_finished = std::max(next_finished, finished[i] + 1);
  }
}

}  // namespace

SweepFile SweepFile::open(const std::filesystem::path& file, const SweepSpec& spec) {
  spec.validate();
  SweepFile s;
  s.path_ = file;
  s.spec_ = spec;
  s.results_.assign(spec.run_count(), {});
  if (std::filesystem::exists(file)) {
    SweepSpec stored;
    std::vector<RunResult> results;
    std::int64_t next = 0;
    load(file, stored, results, next);
    if (stored.fingerprint() != spec.fingerprint())
      throw std::runtime_error(file.string() +
                               ": made for a different sweep, refusing to resume it (" +
                               first_difference(stored.fingerprint(), spec.fingerprint()) +
                               "); use another output file or delete this one");
    s.results_ = std::move(results);
    s.next_finished_ = next;
  }
  return s;
}

SweepFile SweepFile::read(const std::filesystem::path& file) {
  SweepFile s;
  s.path_ = file;
  load(file, s.spec_, s.results_, s.next_finished_);
  return s;
}

std::size_t SweepFile::count(Status st) const {
  std::size_t n = 0;
  for (const auto& r : results_) n += r.status == st ? 1 : 0;
  return n;
}

void SweepFile::record(std::size_t run, RunResult r) {
  r.finished = next_finished_++;
  results_.at(run) = std::move(r);
  write();
}

std::vector<std::string> SweepFile::response_names() const {
  std::set<std::string> names;
  for (const auto& r : results_)
    if (r.status == Status::done)
      for (const auto& [k, v] : numeric_summary(r.summary_json)) names.insert(k);
  return {names.begin(), names.end()};
}

std::vector<double> SweepFile::response(const std::string& name) const {
  std::vector<double> v(results_.size(), std::numeric_limits<double>::quiet_NaN());
  for (std::size_t i = 0; i < results_.size(); ++i) {
    if (results_[i].status != Status::done) continue;
    const auto m = numeric_summary(results_[i].summary_json);
    if (auto it = m.find(name); it != m.end()) v[i] = it->second;
  }
  return v;
}

std::vector<double> SweepFile::point_means(const std::string& name) const {
  const auto v = response(name);
  const auto p = static_cast<std::size_t>(spec_.points.rows());
  std::vector<double> mean(p, std::numeric_limits<double>::quiet_NaN());
  for (std::size_t i = 0; i < p; ++i) {
    double sum = 0;
    int n = 0;
    for (std::size_t r = 0; r < spec_.replicates; ++r) {
      const double x = v[i * spec_.replicates + r];
      if (!std::isnan(x)) {
        sum += x;
        ++n;
      }
    }
    if (n > 0) mean[i] = sum / n;
  }
  return mean;
}

void SweepFile::write() const {
  quiet_hdf5();
  const std::filesystem::path tmp =
      path_.string() + ".tmp" + std::to_string(static_cast<long long>(::getpid()));
  if (path_.has_parent_path()) std::filesystem::create_directories(path_.parent_path());
  {
    H f(ok(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), tmp, "cannot create"),
        H5Fclose);
    H root(ok(H5Gopen2(f, "/", H5P_DEFAULT), tmp, "root group"), H5Gclose);
    write_str_attr(root, "format", "seedsim sweep v1", tmp);
    write_str_attr(root, "producer", std::string("seedsim ") + SEEDSIM_VERSION + " sweep", tmp);
    write_str_attr(root, "scenario", spec_.scenario.name, tmp);
    write_str_attr(root, "executable", spec_.scenario.exe.string(), tmp);
    write_str_attr(root, "preset", spec_.scenario.preset, tmp);
    write_str_attr(root, "params", spec_.scenario.params, tmp);
    write_str_attr(root, "contacts", spec_.scenario.contacts, tmp);
    write_str_attr(root, "seed_key", spec_.scenario.seed_key, tmp);
    write_str_attr(root, "label", spec_.label, tmp);
    write_str_attr(root, "fingerprint", spec_.fingerprint(), tmp);
    write_i64_attr(root, "base_seed", spec_.base_seed, tmp);
    write_i64_attr(root, "replicates", static_cast<std::int64_t>(spec_.replicates), tmp);
    write_i64_attr(root, "point_count", static_cast<std::int64_t>(spec_.points.rows()), tmp);
    write_strings(f, "fixed_sets", spec_.scenario.sets, tmp);
    write_strings(f, "factors", spec_.factor_keys, tmp);
    std::vector<double> pts;
    for (Eigen::Index i = 0; i < spec_.points.rows(); ++i)
      for (Eigen::Index j = 0; j < spec_.points.cols(); ++j) pts.push_back(spec_.points(i, j));
    write_dataset(
        f, "points", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE,
        {static_cast<hsize_t>(spec_.points.rows()), static_cast<hsize_t>(spec_.points.cols())},
        pts.data(), tmp);
    H runs(ok(H5Gcreate2(f, "runs", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), tmp, "group runs"),
           H5Gclose);
    const std::size_t n = results_.size();
    std::vector<std::int64_t> point(n), rep(n), seed(n), finished(n);
    std::vector<std::int8_t> status(n);
    std::vector<double> wall(n);
    std::vector<std::string> assign(n), error(n), summary(n);
    for (std::size_t i = 0; i < n; ++i) {
      point[i] = static_cast<std::int64_t>(spec_.point_of(i));
      rep[i] = static_cast<std::int64_t>(spec_.replicate_of(i));
      seed[i] = spec_.seed_of(i);
      finished[i] = results_[i].finished;
      status[i] = static_cast<std::int8_t>(results_[i].status);
      wall[i] = results_[i].wall_time_s;
      for (const auto& a : spec_.assignments(i))
        assign[i].append(assign[i].empty() ? "" : " ").append(a);
      error[i] = results_[i].error;
      summary[i] = results_[i].summary_json;
    }
    const std::vector<hsize_t> d{n};
    write_dataset(runs, "point", H5T_STD_I64LE, H5T_NATIVE_INT64, d, point.data(), tmp);
    write_dataset(runs, "replicate", H5T_STD_I64LE, H5T_NATIVE_INT64, d, rep.data(), tmp);
    write_dataset(runs, "seed", H5T_STD_I64LE, H5T_NATIVE_INT64, d, seed.data(), tmp);
    write_dataset(runs, "status", H5T_STD_I8LE, H5T_NATIVE_INT8, d, status.data(), tmp);
    write_dataset(runs, "finished", H5T_STD_I64LE, H5T_NATIVE_INT64, d, finished.data(), tmp);
    write_dataset(runs, "wall_time_s", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, d, wall.data(), tmp);
    write_strings(runs, "assignments", assign, tmp);
    write_strings(runs, "error", error, tmp);
    write_strings(runs, "summary_json", summary, tmp);
    H resp(ok(H5Gcreate2(f, "responses", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), tmp,
              "group responses"),
           H5Gclose);
    for (const auto& name : response_names()) {
      const auto v = response(name);
      write_dataset(resp, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, d, v.data(), tmp);
    }
    ok_status(H5Fflush(f, H5F_SCOPE_GLOBAL), tmp, "flush");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path_, ec);
  if (ec)
    throw std::runtime_error(path_.string() + ": cannot replace with " + tmp.string() + ": " +
                             ec.message());
}

std::vector<std::string> compare_results(const SweepFile& a, const SweepFile& b,
                                         const std::vector<std::string>& ignore) {
  std::vector<std::string> diff;
  if (a.spec().fingerprint() != b.spec().fingerprint()) diff.push_back("the sweeps differ");
  if (a.results().size() != b.results().size()) {
    diff.push_back("run counts differ");
    return diff;
  }
  for (std::size_t i = 0; i < a.results().size(); ++i) {
    const auto &x = a.results()[i], &y = b.results()[i];
    if (x.status != y.status)
      diff.push_back("run " + std::to_string(i) + ": status " +
                     std::to_string(static_cast<int>(x.status)) + " vs " +
                     std::to_string(static_cast<int>(y.status)));
    if (x.error != y.error) diff.push_back("run " + std::to_string(i) + ": error texts differ");
  }
  std::set<std::string> names;
  for (const auto& n : a.response_names()) names.insert(n);
  for (const auto& n : b.response_names()) names.insert(n);
  for (const auto& n : ignore) names.erase(n);
  for (const auto& n : names) {
    const auto va = a.response(n), vb = b.response(n);
    for (std::size_t i = 0; i < va.size(); ++i) {
      const bool same = (std::isnan(va[i]) && std::isnan(vb[i])) || va[i] == vb[i];
      if (!same)
        diff.push_back("run " + std::to_string(i) + ": " + n + " " + format_value(va[i]) + " vs " +
                       format_value(vb[i]));
    }
  }
  return diff;
}

}  // namespace seedsim::sweep
