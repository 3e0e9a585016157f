// Clump file: TOML, chosen over JSON because toml++ keeps the source line of every value, so a
// bad value is reported at its line, and because the file can carry comments saying what each
// figure means. The format is documented in shapes/README.md.
#include <toml++/toml.h>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "common/error.h"
#include "common/input_text.h"
#include "common/toml_file.h"
#include "shapes/clump.h"

namespace seedsim::shapes {

namespace {

constexpr const char* kFormat = "seedsim-clump";
constexpr long long kVersion = 1;

std::size_t line_of(const toml::node& n) {
  return n.source().begin.line;
}

class Reader {
 public:
  explicit Reader(std::filesystem::path path) : path_(std::move(path)) {}

  [[noreturn]] void fail(std::size_t line, const std::string& what) const {
    throw InputError(path_, line, what);
  }

  const toml::table& table(const toml::table& parent, const std::string& key,
                           const std::string& where) const {
    const toml::node* n = parent.get(key);
    if (n == nullptr) fail(line_of(parent), "missing table [" + where + key + "]");
    const toml::table* t = n->as_table();
    if (t == nullptr) fail(line_of(*n), "'" + where + key + "' must be a table");
    return *t;
  }

  double number(const toml::table& t, const std::string& key, const std::string& where,
                bool positive) const {
    const toml::node* n = t.get(key);
    if (n == nullptr) fail(line_of(t), "missing key '" + where + key + "'");
    std::optional<double> v = n->value<double>();
    if (!v || !std::isfinite(*v)) {
      fail(line_of(*n), "'" + where + key + "' must be a finite number");
    }
    if (positive && !(*v > 0)) fail(line_of(*n), "'" + where + key + "' must be positive");
    return *v;
  }

  double number_or(const toml::table& t, const std::string& key, double fallback) const {
    const toml::node* n = t.get(key);
    if (n == nullptr) return fallback;
    return number(t, key, "", false);
  }

  /// A count: an integer in [0, 2^31); the file may write it as 20000 or 20000.0.
  int count_or(const toml::table& t, const std::string& key, const std::string& where) const {
    const toml::node* n = t.get(key);
    if (n == nullptr) return 0;
    const double v = number(t, key, where, false);
    if (!(v >= 0 && v < 2147483648.0) || v != std::floor(v))
      fail(line_of(*n), "'" + where + key + "' must be a whole number >= 0");
    return static_cast<int>(v);
  }

  Eigen::Vector3d vector3(const toml::table& t, const std::string& key, const std::string& where,
                          bool positive, bool required = true) const {
    const toml::node* n = t.get(key);
    if (n == nullptr) {
      if (!required) return Eigen::Vector3d::Zero();
      fail(line_of(t), "missing key '" + where + key + "'");
    }
    return vector3(*n, where + key, positive);
  }

  Eigen::Vector3d vector3(const toml::node& n, const std::string& name, bool positive) const {
    const toml::array* a = n.as_array();
    if (a == nullptr || a->size() != 3) fail(line_of(n), "'" + name + "' must be 3 numbers");
    Eigen::Vector3d v;
    for (std::size_t k = 0; k < 3; ++k) {
      std::optional<double> x = (*a)[k].value<double>();
      if (!x || !std::isfinite(*x)) fail(line_of(n), "'" + name + "' must be 3 finite numbers");
      if (positive && !(*x > 0)) fail(line_of(n), "'" + name + "' must be positive");
      v[static_cast<Eigen::Index>(k)] = *x;
    }
    return v;
  }

  std::string text_or(const toml::table& t, const std::string& key,
                      const std::string& fallback) const {
    const toml::node* n = t.get(key);
    if (n == nullptr) return fallback;
    std::optional<std::string> s = n->value<std::string>();
    if (!s) fail(line_of(*n), "'" + key + "' must be a string");
    return *s;
  }

 private:
  std::filesystem::path path_;
};

}  // namespace

Clump read_clump_file(const std::filesystem::path& path) {
  std::ifstream probe(path);
  if (!probe) throw InputError(path, "cannot open clump file");
  const toml::table root = parse_toml_file(path, "not valid TOML: ");
  Reader r(path);
  Clump c;
  {
    const toml::node* f = root.get("format");
    if (f == nullptr || f->value<std::string>() != std::string(kFormat)) {
      r.fail(f ? line_of(*f) : 1,
             std::string("not a clump file: expected format = \"") + kFormat + "\"");
    }
    const toml::node* v = root.get("version");
    if (v == nullptr || v->value<long long>() != kVersion) {
      r.fail(v ? line_of(*v) : 1, "unsupported clump file version (this reader knows 1)");
    }
  }
  c.name = r.text_or(root, "name", path.stem().string());
  c.method = r.text_or(root, "method", "");
  if (const toml::node* s = root.get("source"); s != nullptr && s->is_table()) {
    c.source_mesh = r.text_or(*s->as_table(), "mesh", "");
    c.source_sha256 = r.text_or(*s->as_table(), "sha256", "");
    c.source_unit = r.text_or(*s->as_table(), "unit", "");
    if (c.source_unit != "" && c.source_unit != "mm" && c.source_unit != "m") {
      r.fail(line_of(*s->as_table()->get("unit")),
             "'source.unit' = \"" + c.source_unit + "\": \"mm\" or \"m\" expected");
    }
  }
  const toml::table& body = r.table(root, "body", "");
  c.mass = r.number(body, "mass", "body.", true);
  c.density = r.number(body, "density", "body.", true);
  c.volume = r.number(body, "volume", "body.", true);
  c.com_in_mesh_frame = r.vector3(body, "com_in_mesh_frame", "body.", false);
  c.principal_moments = r.vector3(body, "principal_moments", "body.", true);
  {
    const toml::node* n = body.get("rotation_mesh_to_body");
    if (n == nullptr) r.fail(line_of(body), "missing key 'body.rotation_mesh_to_body'");
    const toml::array* rows = n->as_array();
    if (rows == nullptr || rows->size() != 3) {
      r.fail(line_of(*n), "'body.rotation_mesh_to_body' must be 3 rows of 3 numbers");
    }
    for (std::size_t i = 0; i < 3; ++i) {
      c.rotation_mesh_to_body.row(static_cast<Eigen::Index>(i)) =
          r.vector3((*rows)[i], "body.rotation_mesh_to_body row " + std::to_string(i + 1), false)
              .transpose();
    }
    const Eigen::Matrix3d& q = c.rotation_mesh_to_body;
    if ((q * q.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 ||
        q.determinant() < 0) {
      r.fail(line_of(*n),
             "'body.rotation_mesh_to_body' is not a proper rotation "
             "(orthonormal rows, determinant +1, to 1e-6)");
    }
  }
  const toml::node* sn = root.get("spheres");
  if (sn == nullptr) r.fail(1, "missing [[spheres]]: a clump needs at least one sphere");
  const toml::array* spheres = sn->as_array();
  if (spheres == nullptr || spheres->empty()) {
    r.fail(line_of(*sn), "'spheres' must be a non-empty array of tables [[spheres]]");
  }
  for (std::size_t i = 0; i < spheres->size(); ++i) {
    const toml::table* t = (*spheres)[i].as_table();
    const std::string where = "spheres[" + std::to_string(i) + "].";
    if (t == nullptr) r.fail(line_of((*spheres)[i]), "'" + where + "' must be a table");
    c.spheres.push_back(
        {r.vector3(*t, "center", where, false), r.number(*t, "radius", where, true)});
  }
  if (const toml::node* fn = root.get("fidelity"); fn != nullptr && fn->is_table()) {
    const toml::table& f = *fn->as_table();
    Fidelity& fi = c.fidelity;
    fi.sphere_count = r.count_or(f, "sphere_count", "fidelity.");
    fi.mesh_volume = r.number_or(f, "mesh_volume", 0);
    fi.union_volume = r.number_or(f, "union_volume", 0);
    fi.volume_error = r.number_or(f, "volume_error", 0);
    fi.max_surface_deviation = r.number_or(f, "max_surface_deviation", 0);
    fi.mean_surface_deviation = r.number_or(f, "mean_surface_deviation", 0);
    fi.max_protrusion = r.number_or(f, "max_protrusion", 0);
    fi.mesh_bbox = r.vector3(f, "mesh_bbox", "fidelity.", false, false);
    fi.union_bbox = r.vector3(f, "union_bbox", "fidelity.", false, false);
    fi.mesh_principal_moments = r.vector3(f, "mesh_principal_moments", "fidelity.", false, false);
    fi.union_principal_moments = r.vector3(f, "union_principal_moments", "fidelity.", false, false);
    fi.surface_samples = r.count_or(f, "surface_samples", "fidelity.");
    fi.voxel_size = r.number_or(f, "voxel_size", 0);
  }
  return c;
}

namespace {

std::string num(double x) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  std::string s = buf;
  // TOML needs a float to look like one; %.17g may print an integer ("1") or "inf".
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

std::string vec(const Eigen::Vector3d& v) {
  return "[" + num(v.x()) + ", " + num(v.y()) + ", " + num(v.z()) + "]";
}

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char ch : s) {
    if (ch == '"' || ch == '\\') out += '\\';
    out += ch;
  }
  return out + "\"";
}

}  // namespace

void write_clump_file(const std::filesystem::path& path, const Clump& c) {
  std::ofstream out(path);
  if (!out) throw InputError(path, "cannot open for writing");
  const Fidelity& f = c.fidelity;
  out << "# seedsim clump file (see shapes/README.md). SI units: m, kg, kg m^2, kg/m^3.\n"
      << "# Body frame: origin at the mesh's centre of mass, axes along its principal axes.\n"
      << "format = \"" << kFormat << "\"\nversion = " << kVersion << "\n"
      << "name = " << quoted(c.name) << "\nmethod = " << quoted(c.method) << "\n\n"
      << "[source]\nmesh = " << quoted(c.source_mesh) << "\nsha256 = " << quoted(c.source_sha256)
      << "\nunit = " << quoted(c.source_unit) << "\n\n"
      << "[body]  # from the closed mesh (divergence theorem), not from the spheres\n"
      << "mass = " << num(c.mass) << "\ndensity = " << num(c.density)
      << "\nvolume = " << num(c.volume) << "\ncom_in_mesh_frame = " << vec(c.com_in_mesh_frame)
      << "\nprincipal_moments = " << vec(c.principal_moments)
      << "  # about the centre of mass, body axes\n"
      << "rotation_mesh_to_body = [  # rows: body axes in mesh coordinates\n";
  for (int i = 0; i < 3; ++i) {
    out << "  " << vec(c.rotation_mesh_to_body.row(i).transpose()) << (i < 2 ? "," : "") << "\n";
  }
  out << "]\n\n[fidelity]  # union of the spheres against the mesh\n"
      << "sphere_count = " << f.sphere_count << "\nmesh_volume = " << num(f.mesh_volume)
      << "\nunion_volume = " << num(f.union_volume) << "\nvolume_error = " << num(f.volume_error)
      << "  # (union - mesh) / mesh\n"
      << "max_surface_deviation = " << num(f.max_surface_deviation)
      << "  # mesh surface to clump surface\n"
      << "mean_surface_deviation = " << num(f.mean_surface_deviation)
      << "\nmax_protrusion = " << num(f.max_protrusion) << "  # spheres beyond the mesh\n"
      << "mesh_bbox = " << vec(f.mesh_bbox) << "\nunion_bbox = " << vec(f.union_bbox)
      << "\nmesh_principal_moments = " << vec(f.mesh_principal_moments)
      << "\nunion_principal_moments = " << vec(f.union_principal_moments)
      << "\nsurface_samples = " << f.surface_samples << "\nvoxel_size = " << num(f.voxel_size)
      << "\n";
  for (const auto& s : c.spheres) {
    out << "\n[[spheres]]\ncenter = " << vec(s.center) << "\nradius = " << num(s.radius) << "\n";
  }
  if (!out) throw InputError(path, "write failed");
}

}  // namespace seedsim::shapes
