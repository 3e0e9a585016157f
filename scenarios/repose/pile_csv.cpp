#include "pile_csv.h"

#include <charconv>
#include <cmath>
#include <fstream>

#include "common/error.h"
#include "io/csv.h"

namespace seedsim::repose {

void write_pile_csv(const std::filesystem::path& path, const PileSpheres& pile,
                    const std::vector<std::string>& comments) {
  std::vector<std::string> c = comments;
  c.push_back("surface_z_m = " + io::format_double(pile.surface_z));
  c.push_back("half_width_m = " + io::format_double(pile.half_width));
  io::CsvWriter w(path, {"x_m", "y_m", "z_m", "r_m"}, c);
  for (const Particle& p : pile.spheres) w.row({p.x.x(), p.x.y(), p.x.z(), p.r});
  w.close();
}

PileSpheres read_pile_csv(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot open the pile file");
  PileSpheres pile;
  bool have_surface = false, have_half = false, have_header = false;
  std::string line;
  std::size_t n = 0;
  auto number = [&](const std::string& text, std::size_t col) {
    double v = 0;
    const char* b = text.data();
    const char* e = b + text.size();
    const auto r = std::from_chars(b, e, v);
    if (r.ec != std::errc() || r.ptr != e || !std::isfinite(v))
      throw InputError(path, n, col,
                       "expected a finite number (decimal point), found '" + text + "'");
    return v;
  };
  while (std::getline(in, line)) {
    ++n;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (n == 1 && line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);
    if (line.empty()) continue;
    if (line[0] == '#') {
      const auto eq = line.find('=');
      if (eq == std::string::npos) continue;
      std::string key = line.substr(1, eq - 1), val = line.substr(eq + 1);
      auto trim = [](std::string& t) {
        t.erase(0, t.find_first_not_of(' '));
        t.erase(t.find_last_not_of(' ') + 1);
      };
      trim(key);
      trim(val);
      if (key == "surface_z_m") {
        pile.surface_z = number(val, eq + 2);
        have_surface = true;
      } else if (key == "half_width_m") {
        pile.half_width = number(val, eq + 2);
        have_half = true;
      }
      continue;
    }
    if (!have_header) {
      if (line != "x_m,y_m,z_m,r_m")
        throw InputError(path, n, 1, "expected the header 'x_m,y_m,z_m,r_m', found '" + line + "'");
      have_header = true;
      continue;
    }
    double v[4];
    std::size_t start = 0;
    for (int k = 0; k < 4; ++k) {
      const std::size_t comma = line.find(',', start);
      if ((k < 3) != (comma != std::string::npos))
        throw InputError(path, n, start + 1, "expected 4 comma-separated numbers x,y,z,r");
      const std::string cell = line.substr(start, k < 3 ? comma - start : std::string::npos);
      v[k] = number(cell, start + 1);
      start = comma + 1;
    }
    if (v[3] <= 0) throw InputError(path, n, 0, "sphere radius r_m must be positive");
    pile.spheres.push_back({Eigen::Vector3d(v[0], v[1], v[2]), v[3]});
  }
  if (!have_header) throw InputError(path, n, "no header 'x_m,y_m,z_m,r_m'");
  if (!have_surface) throw InputError(path, "missing the comment '# surface_z_m = <value>'");
  if (!have_half || pile.half_width <= 0)
    throw InputError(path, "missing or non-positive '# half_width_m = <value>'");
  if (pile.spheres.size() < 10) throw InputError(path, "fewer than 10 spheres: not a pile");
  return pile;
}

}  // namespace seedsim::repose
