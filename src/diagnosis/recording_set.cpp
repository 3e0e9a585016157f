#include "diagnosis/recording_set.h"

#include <toml++/toml.h>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include "common/error.h"
#include "common/input_text.h"
#include "common/toml_file.h"
#include "io/csv.h"

namespace seedsim::diag {

const char* to_string(Kind k) {
  switch (k) {
    case Kind::compression:
      return "compression";
    case Kind::drop:
      return "drop";
    case Kind::slide:
      return "slide";
    case Kind::repose:
      return "repose";
  }
  return "?";
}

namespace {

std::size_t line_of(const toml::node& n) {
  return n.source().begin.line;
}

/// The required keys of each kind, in FORMAT.md's order ("kind" and "file" are common).
const std::map<std::string, std::vector<std::string>>& kind_keys() {
  static const std::map<std::string, std::vector<std::string>> k = {
      {"compression", {"trial", "probe_speed_mm_s", "max_depth_mm"}},
      {"drop", {"trial", "drop_height_mm", "frame_rate_hz"}},
      {"slide", {"tilt_rate_deg_s"}},
      {"repose", {"cylinder_diameter_mm", "lift_speed_mm_min", "seed_mass_kg", "soil_mass_kg"}},
  };
  return k;
}

double number(const toml::node& n, const std::filesystem::path& file, const std::string& key) {
  if (auto v = n.value<double>()) {
    if (!std::isfinite(*v)) throw InputError(file, line_of(n), key + ": not a finite number");
    return *v;
  }
  throw InputError(file, line_of(n), key + ": expected a number");
}

std::string text(const toml::node& n, const std::filesystem::path& file, const std::string& key) {
  if (auto v = n.value<std::string>()) return *v;
  throw InputError(file, line_of(n), key + ": expected a string");
}

/// Splits "slip_angle_deg" into ("slip_angle", "deg"); "trial" into ("trial", "").
std::pair<std::string, std::string> split_unit(const std::string& column) {
  const auto u = column.rfind('_');
  if (u == std::string::npos) return {column, ""};
  return {column.substr(0, u), column.substr(u + 1)};
}

std::string trim(const std::string& s) {
  std::size_t a = 0, b = s.size();
  while (a < b && (s[a] == ' ' || s[a] == '\t' || s[a] == '\r')) ++a;
  while (b > a && (s[b - 1] == ' ' || s[b - 1] == '\t' || s[b - 1] == '\r')) --b;
  return s.substr(a, b - a);
}

std::vector<std::string> split_cells(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  for (char c : line) {
    if (c == ',') {
      cells.push_back(trim(cell));
      cell.clear();
    } else {
      cell += c;
    }
  }
  cells.push_back(trim(cell));
  return cells;
}

struct ColumnSpec {
  std::string base;  ///< name before the unit
  enum class Dim { time, length, force, angle, count } dim;
};

double unit_factor(ColumnSpec::Dim dim, const std::string& unit) {
  using D = ColumnSpec::Dim;
  switch (dim) {
    case D::time:
      if (unit == "s") return 1.0;
      if (unit == "ms") return 1e-3;
      break;
    case D::length:
      if (unit == "m") return 1.0;
      if (unit == "mm") return 1e-3;
      break;
    case D::force:
      if (unit == "N") return 1.0;
      if (unit == "gf") return 9.80665e-3;
      break;
    case D::angle:
      if (unit == "deg") return 1.0;
      break;
    case D::count:
      if (unit.empty()) return 1.0;
      break;
  }
  return 0.0;
}

const char* dim_units(ColumnSpec::Dim dim) {
  using D = ColumnSpec::Dim;
  switch (dim) {
    case D::time:
      return "s or ms";
    case D::length:
      return "mm or m";
    case D::force:
      return "N or gf";
    case D::angle:
      return "deg";
    case D::count:
      return "none";
  }
  return "?";
}

std::vector<ColumnSpec> columns_of(Kind k) {
  using D = ColumnSpec::Dim;
  switch (k) {
    case Kind::compression:
      return {{"time", D::time}, {"displacement", D::length}, {"force", D::force}};
    case Kind::drop:
      return {{"time", D::time}, {"x", D::length}, {"z", D::length}};
    case Kind::slide:
      return {{"trial", D::count}, {"slip_angle", D::angle}};
    case Kind::repose:
      return {{"trial", D::count}, {"angle", D::angle}};
  }
  return {};
}

void check_positive(const toml::node& n, double v, const std::filesystem::path& file,
                    const std::string& key) {
  if (!(v > 0.0))
    throw InputError(file, line_of(n),
                     key + " = " + io::format_double(v) + ": must be positive (FORMAT.md)");
}

}  // namespace

void read_recording_csv(const std::filesystem::path& file, Recording& r) {
  std::ifstream in(file);
  if (!in) throw InputError(file, "cannot open the recording (named in experiment.toml)");
  const std::vector<ColumnSpec> specs = columns_of(r.kind);
  std::vector<int> index(specs.size(), -1);
  std::vector<double> factor(specs.size(), 1.0);
  std::size_t n_header = 0;
  std::string line;
  std::size_t line_no = 0;
  bool header = false;
  double t_prev = -std::numeric_limits<double>::infinity();
  while (std::getline(in, line)) {
    ++line_no;
    if (line_no == 1) line = std::string(strip_bom(line));  // spreadsheets write a UTF-8 BOM
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    const std::vector<std::string> cells = split_cells(t);
    if (!header) {
      header = true;
      n_header = cells.size();
      for (std::size_t c = 0; c < cells.size(); ++c) {
        const auto [base, unit] = split_unit(cells[c]);
        for (std::size_t s = 0; s < specs.size(); ++s) {
          const bool count = specs[s].dim == ColumnSpec::Dim::count;
          const bool match = count ? cells[c] == specs[s].base : base == specs[s].base;
          if (!match) continue;
          if (index[s] >= 0)
            throw InputError(file, line_no, c + 1,
                             "two columns for '" + specs[s].base + "' (" +
                                 cells[static_cast<std::size_t>(index[s])] + " and " + cells[c] +
                                 ")");
          const double f = unit_factor(specs[s].dim, count ? "" : unit);
          if (f == 0.0)
            throw InputError(file, line_no, c + 1,
                             "column '" + cells[c] + "': unit '" + unit + "' is not one of " +
                                 dim_units(specs[s].dim) + " (FORMAT.md)");
          index[s] = static_cast<int>(c);
          factor[s] = f;
        }
      }
      for (std::size_t s = 0; s < specs.size(); ++s) {
        if (index[s] < 0)
          throw InputError(
              file, line_no,
              std::string("a ") + to_string(r.kind) + " recording needs a '" + specs[s].base +
                  (specs[s].dim == ColumnSpec::Dim::count ? "" : "_<unit>") + "' column");
      }
      continue;
    }
    // More cells than the header is as wrong as fewer: "0,5" under a decimal-comma locale
    // would otherwise be read as two numbers.
    if (cells.size() != n_header)
      throw InputError(file, line_no,
                       "row has " + std::to_string(cells.size()) + " cells, the header " +
                           std::to_string(n_header) +
                           (cells.size() > n_header && find_decimal_comma(t) > 0
                                ? " (a decimal comma splits a number into two cells: write "
                                  "0.5, not 0,5)"
                                : ""));
    std::vector<double> v(specs.size());
    for (std::size_t s = 0; s < specs.size(); ++s) {
      const std::size_t c = static_cast<std::size_t>(index[s]);
      const std::string& cell = cells[c];
      double value = 0.0;
      const char* end = cell.data() + cell.size();
      const auto res = std::from_chars(cell.data(), end, value);
      if (cell.empty() || res.ec != std::errc() || res.ptr != end || !std::isfinite(value))
        throw InputError(file, line_no, c + 1, "'" + cell + "' is not a number");
      v[s] = value * factor[s];
    }
    r.lines.push_back(line_no);
    if (r.kind == Kind::compression || r.kind == Kind::drop) {
      if (v[0] < t_prev)
        throw InputError(file, line_no,
                         "time goes backwards (" + io::format_double(v[0]) + " s after " +
                             io::format_double(t_prev) + " s)");
      t_prev = v[0];
      r.time.push_back(v[0]);
      if (r.kind == Kind::compression) {
        r.displacement.push_back(v[1]);
        r.force.push_back(v[2]);
      } else {
        r.x.push_back(v[1]);
        r.z.push_back(v[2]);
      }
    } else {
      if (v[0] != std::floor(v[0]) || v[0] < 1)
        throw InputError(file, line_no,
                         "trial '" + cells[static_cast<std::size_t>(index[0])] +
                             "' is not a positive whole number");
      r.trials.push_back(static_cast<int>(v[0]));
      r.angle_deg.push_back(v[1]);
      if (!(v[1] > 0.0 && v[1] < 90.0))
        throw InputError(file, line_no,
                         "angle " + io::format_double(v[1]) + " deg is outside (0, 90)");
    }
  }
  if (!header) throw InputError(file, "no header line");
  if (r.lines.empty()) throw InputError(file, line_no, "no data rows");
}

double* numeric_key(Recording& r, std::string_view key) {
  if (key == "probe_speed_mm_s") return &r.probe_speed_mm_s;
  if (key == "max_depth_mm") return &r.max_depth_mm;
  if (key == "drop_height_mm") return &r.drop_height_mm;
  if (key == "frame_rate_hz") return &r.frame_rate_hz;
  if (key == "tilt_rate_deg_s") return &r.tilt_rate_deg_s;
  if (key == "cylinder_diameter_mm") return &r.cylinder_diameter_mm;
  if (key == "lift_speed_mm_min") return &r.lift_speed_mm_min;
  if (key == "seed_mass_kg") return &r.seed_mass_kg;
  if (key == "soil_mass_kg") return &r.soil_mass_kg;
  return nullptr;
}

RecordingSet merge_recording_sets(const std::vector<RecordingSet>& sets) {
  if (sets.empty()) throw std::invalid_argument("merge_recording_sets: no set");
  RecordingSet out = sets.front();
  for (std::size_t k = 1; k < sets.size(); ++k) {
    const RecordingSet& s = sets[k];
    const std::filesystem::path manifest = s.dir / "experiment.toml";
    auto differs = [&](const std::string& key, const std::string& a, const std::string& b) {
      throw InputError(manifest, "experiment." + key + " " + b + " differs from " + a + " in " +
                                     (sets.front().dir / "experiment.toml").string() +
                                     ": the sets to merge must describe the same seed and soil");
    };
    if (!s.seed.empty() && !out.seed.empty() && s.seed != out.seed)
      differs("seed", "'" + out.seed + "'", "'" + s.seed + "'");
    if (s.seed_mass_g > 0 && out.seed_mass_g > 0 &&
        std::abs(s.seed_mass_g - out.seed_mass_g) > 1e-9 * out.seed_mass_g)
      differs("seed_mass_g", io::format_double(out.seed_mass_g), io::format_double(s.seed_mass_g));
    if (s.soil_moisture_percent >= 0 && out.soil_moisture_percent >= 0 &&
        s.soil_moisture_percent != out.soil_moisture_percent)
      differs("soil_moisture_percent", io::format_double(out.soil_moisture_percent),
              io::format_double(s.soil_moisture_percent));
    if (out.seed.empty()) out.seed = s.seed;
    if (!(out.seed_mass_g > 0)) out.seed_mass_g = s.seed_mass_g;
    if (out.soil_moisture_percent < 0) out.soil_moisture_percent = s.soil_moisture_percent;
    for (Recording r : s.recordings) {
      // a file name another set uses too is named by its path, so notes and conditions keyed
      // by file (a slide, a repose) stay apart
      if (std::any_of(out.recordings.begin(), out.recordings.end(),
                      [&](const Recording& o) { return o.file == r.file; }))
        r.file = (s.dir / r.file).string();
      out.recordings.push_back(std::move(r));
    }
  }
  return out;
}

RecordingSet read_recording_set(const std::filesystem::path& dir) {
  const std::filesystem::path manifest = dir / "experiment.toml";
  if (!std::filesystem::exists(manifest))
    throw InputError(manifest, "no experiment.toml in the recording set folder");
  const toml::table root = parse_toml_file(manifest);
  RecordingSet set;
  set.dir = dir;
  for (const auto& [k, node] : root) {
    const std::string key(k.str());
    if (key != "experiment" && key != "recording")
      throw InputError(manifest, line_of(node),
                       "unknown key '" + key + "' (expected [experiment] and [[recording]])");
  }
  const toml::table* exp = root["experiment"].as_table();
  if (!exp) throw InputError(manifest, "no [experiment] table");
  for (const auto& [k, node] : *exp) {
    const std::string key(k.str());
    if (key == "name") {
      set.name = text(node, manifest, "experiment.name");
    } else if (key == "seed") {
      set.seed = text(node, manifest, "experiment.seed");
    } else if (key == "seed_mass_g") {
      set.seed_mass_g = number(node, manifest, "experiment.seed_mass_g");
      check_positive(node, set.seed_mass_g, manifest, "experiment.seed_mass_g");
    } else if (key == "soil_moisture_percent") {
      set.soil_moisture_percent = number(node, manifest, "experiment.soil_moisture_percent");
      if (set.soil_moisture_percent < 0)
        throw InputError(manifest, line_of(node), "experiment.soil_moisture_percent is negative");
    } else {
      throw InputError(manifest, line_of(node), "unknown key 'experiment." + key + "'");
    }
  }
  if (!exp->contains("name"))
    throw InputError(manifest, exp->source().begin.line, "experiment.name is missing");
  if (!exp->contains("seed"))
    throw InputError(manifest, exp->source().begin.line, "experiment.seed is missing");
  const toml::array* recs = root["recording"].as_array();
  if (!recs || recs->empty()) throw InputError(manifest, "no [[recording]] entries");
  std::set<std::string> files;
  for (const toml::node& rn : *recs) {
    const toml::table* rt = rn.as_table();
    if (!rt) throw InputError(manifest, line_of(rn), "[[recording]] must be a table");
    const std::size_t line = rt->source().begin.line;
    Recording r;
    r.manifest_line = line;
    const toml::node* kind_node = rt->get("kind");
    if (!kind_node) throw InputError(manifest, line, "recording without 'kind'");
    const std::string kind = text(*kind_node, manifest, "kind");
    const auto kk = kind_keys().find(kind);
    if (kk == kind_keys().end())
      throw InputError(manifest, line_of(*kind_node),
                       "unknown kind '" + kind + "' (compression, drop, slide, repose)");
    r.kind = kind == "compression" ? Kind::compression
             : kind == "drop"      ? Kind::drop
             : kind == "slide"     ? Kind::slide
                                   : Kind::repose;
    const toml::node* file_node = rt->get("file");
    if (!file_node) throw InputError(manifest, line, kind + " recording without 'file'");
    r.file = text(*file_node, manifest, "file");
    if (!files.insert(r.file).second)
      throw InputError(manifest, line_of(*file_node), "file '" + r.file + "' is named twice");
    r.path = dir / r.file;
    const std::vector<std::string>& req = kk->second;
    for (const auto& [k, node] : *rt) {
      const std::string key(k.str());
      if (key == "kind" || key == "file") continue;
      if (std::find(req.begin(), req.end(), key) == req.end())
        throw InputError(manifest, line_of(node),
                         "unknown key '" + key + "' for a " + kind + " recording");
      if (key == "trial") {
        const auto t = node.value<std::int64_t>();
        if (!t || *t < 1 || !node.is_integer())
          throw InputError(manifest, line_of(node), "trial: expected a whole number >= 1");
        r.trial = static_cast<int>(*t);
        continue;
      }
      const double v = number(node, manifest, key);
      check_positive(node, v, manifest, key);
      *numeric_key(r, key) = v;  // key is one of the kind's required keys (checked above)
    }
    for (const std::string& key : req) {
      if (!rt->contains(key))
        throw InputError(manifest, line,
                         kind + " recording '" + r.file + "': '" + key +
                             "' is missing (required for this kind)");
    }
    read_recording_csv(r.path, r);
    set.recordings.push_back(std::move(r));
  }
  return set;
}

namespace {
/// Ten significant digits: the quantised values of synthesize without binary noise
/// (17.400000000000002 written as 17.4).
double clean(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return std::strtod(buf, nullptr);
}

}  // namespace

void write_recording_set(const std::filesystem::path& dir, const RecordingSet& set,
                         const std::string& comment) {
  std::filesystem::create_directories(dir);
  std::ostringstream t;
  std::istringstream cs(comment);
  for (std::string l; std::getline(cs, l);) t << "# " << l << "\n";
  t << "[experiment]\nname = " << toml_quoted(set.name) << "\nseed = " << toml_quoted(set.seed)
    << "\n";
  if (set.seed_mass_g > 0) t << "seed_mass_g = " << io::format_double(set.seed_mass_g) << "\n";
  if (set.soil_moisture_percent >= 0)
    t << "soil_moisture_percent = " << io::format_double(set.soil_moisture_percent) << "\n";
  auto num = [](double v) {
    std::string s = io::format_double(v);
    if (s.find_first_of(".eE") == std::string::npos) s += ".0";
    return s;
  };
  for (const Recording& r : set.recordings) {
    t << "\n[[recording]]\nkind = " << toml_quoted(to_string(r.kind))
      << "\nfile = " << toml_quoted(r.file) << "\n";
    const std::filesystem::path csv_path = dir / r.file;
    switch (r.kind) {
      case Kind::compression: {
        t << "trial = " << r.trial << "\nprobe_speed_mm_s = " << num(r.probe_speed_mm_s)
          << "\nmax_depth_mm = " << num(r.max_depth_mm) << "\n";
        io::CsvWriter csv(csv_path, {"time_s", "displacement_mm", "force_N"}, r.comments);
        for (std::size_t i = 0; i < r.time.size(); ++i)
          csv.row({clean(r.time[i]), clean(r.displacement[i] * 1e3), clean(r.force[i])});
        csv.close();
        break;
      }
      case Kind::drop: {
        t << "trial = " << r.trial << "\ndrop_height_mm = " << num(r.drop_height_mm)
          << "\nframe_rate_hz = " << num(r.frame_rate_hz) << "\n";
        io::CsvWriter csv(csv_path, {"time_s", "x_mm", "z_mm"}, r.comments);
        for (std::size_t i = 0; i < r.time.size(); ++i)
          csv.row({clean(r.time[i]), clean(r.x[i] * 1e3), clean(r.z[i] * 1e3)});
        csv.close();
        break;
      }
      case Kind::slide:
      case Kind::repose: {
        if (r.kind == Kind::slide) {
          t << "tilt_rate_deg_s = " << num(r.tilt_rate_deg_s) << "\n";
        } else {
          t << "cylinder_diameter_mm = " << num(r.cylinder_diameter_mm)
            << "\nlift_speed_mm_min = " << num(r.lift_speed_mm_min)
            << "\nseed_mass_kg = " << num(r.seed_mass_kg)
            << "\nsoil_mass_kg = " << num(r.soil_mass_kg) << "\n";
        }
        io::CsvWriter csv(csv_path,
                          {"trial", r.kind == Kind::slide ? "slip_angle_deg" : "angle_deg"},
                          r.comments);
        for (std::size_t i = 0; i < r.trials.size(); ++i)
          csv.row({static_cast<double>(r.trials[i]), clean(r.angle_deg[i])});
        csv.close();
        break;
      }
    }
  }
  std::ofstream out(dir / "experiment.toml");
  out << t.str();
  if (!out) throw InputError(dir / "experiment.toml", "cannot write");
}

}  // namespace seedsim::diag
