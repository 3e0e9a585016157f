#include "rig.h"

#include <toml++/toml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "common/error.h"
#include "common/toml_file.h"

namespace seedsim::rig {
namespace {

using law::Branch;
using law::Interaction;
using law::Material;

std::string show(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string flag(const std::string& field) {
  std::string f = field;
  std::replace(f.begin(), f.end(), '_', '-');
  return "--" + f;
}

/// "field = value: rule" becomes "field (--field) = value: rule".
std::string with_flag(const std::string& msg) {
  const auto eq = msg.find(" = ");
  if (eq == std::string::npos || msg.find(' ') < eq) return msg;
  const std::string field = msg.substr(0, eq);
  return field + " (" + flag(field) + ")" + msg.substr(eq);
}

bool is_eepa(const RigInputs& in) {
  return in.law == "eepa";
}
bool is_wall(const RigInputs& in) {
  return in.contact == "sphere-wall";
}

Material material_i(const RigInputs& in) {
  Material m;
  m.name = "sphere";
  m.density = 1000.0;  // quasi-static: the mass never enters
  m.poisson_ratio = in.poisson_ratio;
  m.shear_modulus = in.shear_modulus > 0.0 ? in.shear_modulus
                                           : in.youngs_modulus / (2.0 * (1.0 + in.poisson_ratio));
  return m;
}

Material material_j(const RigInputs& in) {
  Material m = material_i(in);
  m.name = is_wall(in) ? "wall" : "sphere_j";
  const bool given = !std::isnan(in.youngs_modulus_j) || !std::isnan(in.shear_modulus_j);
  if (!std::isnan(in.poisson_ratio_j)) m.poisson_ratio = in.poisson_ratio_j;
  if (is_wall(in) && !given) {
    m.rigid = true;  // contributes nothing; its nu is not sphere i's to inherit
    m.poisson_ratio = std::isnan(in.poisson_ratio_j) ? 0.0 : in.poisson_ratio_j;
    return m;
  }
  if (!std::isnan(in.shear_modulus_j)) {
    m.shear_modulus = in.shear_modulus_j;
  } else if (!std::isnan(in.youngs_modulus_j)) {
    m.shear_modulus = in.youngs_modulus_j / (2.0 * (1.0 + m.poisson_ratio));
  }
  return m;
}

Interaction interaction(const RigInputs& in) {
  Interaction p;
  p.normal = is_eepa(in) ? law::NormalModel::eepa : law::NormalModel::hertz_mindlin;
  p.restitution = 1.0;  // quasi-static: no velocity, so no damping either way
  p.static_friction = 0.0;
  p.rolling = law::RollingModel::none;
  p.pull_off_force = in.pull_off_force;
  p.surface_energy = in.surface_energy;
  p.plasticity_ratio = in.plasticity_ratio;
  p.slope_exponent = in.slope_exponent;
  p.tensile_exponent = in.tensile_exponent;
  p.k1_direct = in.k1;
  p.k_adh_direct = in.k_adh;
  return p;
}

double radius_j_m(const RigInputs& in) {
  return (std::isnan(in.radius_j_mm) ? in.radius_mm : in.radius_j_mm) * 1e-3;
}

double step_m(const RigInputs& in) {
  if (in.step_mm > 0.0) return in.step_mm * 1e-3;
  double top = 0.0;
  for (double w : in.path_mm) top = std::max(top, std::abs(w));
  return top / 2000.0 * 1e-3;
}

void need(bool ok, const std::string& field, double value, const std::string& rule,
          std::vector<std::string>& problems) {
  if (ok && std::isfinite(value)) return;
  problems.push_back(field + " = " + show(value) + ": must be " + rule);
}

}  // namespace

std::vector<double> parse_list(const std::string& text, const std::string& key) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const auto b = item.find_first_not_of(" \t");
    const auto e = item.find_last_not_of(" \t");
    if (b == std::string::npos) throw ParameterError(key + ": empty entry in '" + text + "'");
    const std::string t = item.substr(b, e - b + 1);
    double v = 0.0;
    const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (ec != std::errc() || ptr != t.data() + t.size()) {
      throw ParameterError(key + ": '" + t + "' is not a number (in '" + text + "')");
    }
    out.push_back(v);
  }
  return out;
}

std::vector<std::string> validate(const RigInputs& in) {
  std::vector<std::string> problems;
  if (in.law != "eepa" && in.law != "hertz-mindlin") {
    problems.push_back("law = '" + in.law + "': must be eepa or hertz-mindlin");
  }
  if (in.contact != "sphere-wall" && in.contact != "sphere-sphere") {
    problems.push_back("contact = '" + in.contact + "': must be sphere-wall or sphere-sphere");
  }
  // Moduli are checked as the user gave them (E or G), so the message names that parameter.
  bool moduli_ok = true;
  if (in.shear_modulus != 0.0) {  // given (NaN compares unequal too)
    moduli_ok = in.shear_modulus > 0.0 && std::isfinite(in.shear_modulus);
    need(moduli_ok, "shear_modulus", in.shear_modulus, "> 0 Pa", problems);
  } else {
    moduli_ok = in.youngs_modulus > 0.0 && std::isfinite(in.youngs_modulus);
    need(moduli_ok, "youngs_modulus", in.youngs_modulus, "> 0 Pa", problems);
  }
  for (auto [field, v] : {std::pair{"youngs_modulus_j", in.youngs_modulus_j},
                          std::pair{"shear_modulus_j", in.shear_modulus_j}}) {
    if (!std::isnan(v) && !(v > 0.0 && std::isfinite(v))) {
      moduli_ok = false;
      need(false, field, v, "> 0 Pa (omit it for a rigid wall)", problems);
    }
  }
  need(in.radius_mm > 0.0, "radius_mm", in.radius_mm, "> 0 mm", problems);
  if (!is_wall(in) && !std::isnan(in.radius_j_mm)) {
    need(in.radius_j_mm > 0.0, "radius_j_mm", in.radius_j_mm, "> 0 mm", problems);
  }
  // The laws' own checks, with their keys mapped onto the rig's parameter names.
  std::vector<std::string> law_problems;
  {
    // With a bad modulus (already reported under the name the user gave), check the rest of
    // the material with a stand-in modulus, so a bad Poisson ratio is reported as well.
    Material mi = material_i(in), mj = material_j(in);
    if (!moduli_ok) mi.shear_modulus = mj.shear_modulus = 1.0;
    law::validate(mi, "@", law_problems);
    law::validate(mj, "@j", law_problems);
  }
  law::validate(interaction(in), "@", law_problems);
  for (std::string m : law_problems) {
    if (m.rfind("@j.", 0) == 0) {
      const auto eq = m.find(' ');
      m = m.substr(3, eq - 3) + "_j" + m.substr(eq);
    }
    std::string::size_type at;
    while ((at = m.find("@.")) != std::string::npos) m.erase(at, 2);
    problems.push_back(m);
  }
  // The path.
  if (in.path_mm.size() < 2) {
    problems.push_back("path_mm: needs at least two waypoints (unit: mm), e.g. 0,0.1,0");
  }
  for (double w : in.path_mm) {
    if (!std::isfinite(w)) problems.push_back("path_mm: waypoint " + show(w) + " is not finite");
  }
  need(in.step_mm >= 0.0, "step_mm", in.step_mm, ">= 0 mm (0 = automatic)", problems);
  if (problems.empty()) {
    double travel = 0.0;
    for (std::size_t k = 1; k < in.path_mm.size(); ++k) {
      travel += std::abs(in.path_mm[k] - in.path_mm[k - 1]) * 1e-3;
    }
    const double h = step_m(in);
    if (!(travel > 0.0) || !(h > 0.0)) {
      problems.push_back("path_mm: the waypoints never move (all equal)");
    } else if (travel / h > 5e6) {
      problems.push_back("step_mm = " + show(h * 1e3) + ": gives " + show(travel / h) +
                         " steps, more than 5e6; take a larger step");
    }
  }
  for (std::string& m : problems) m = with_flag(m);
  return problems;
}

RigResult run(const RigInputs& in) {
  const std::vector<std::string> problems = validate(in);
  if (!problems.empty()) {
    std::string all = "impossible rig parameters:";
    for (const auto& p : problems) all += "\n  " + p;
    throw ParameterError(all);
  }
  RigResult res;
  const Material mi = material_i(in), mj = material_j(in);
  const Interaction p = interaction(in);
  res.law = law::make_pair_law(p, mi, mj);
  const double r_i = in.radius_mm * 1e-3;
  res.r_star = is_wall(in) ? r_i : law::effective_radius(r_i, radius_j_m(in));
  std::ostringstream d;
  d << in.law << ", " << in.contact << ": R* = " << show(res.r_star) << " m";
  if (in.k1 <= 0.0) d << ", E* = " << show(res.law.e_star) << " Pa";
  if (is_eepa(in)) {
    res.constants = law::eepa_constants(p, res.law.e_star, res.r_star);
    const auto& c = res.constants;
    d << ", k1 = " << show(c.k1) << " N/m^" << show(c.n) << ", k2 = " << show(c.k2)
      << ", lambda_p = " << show(c.lambda_p) << ", n = " << show(c.n) << ", chi = " << show(c.chi)
      << ", f0 = " << show(c.f0) << " N";
    if (in.k_adh > 0.0) {
      d << ", k_adh = " << show(in.k_adh) << " N/m^" << show(c.chi);
    } else {
      d << ", surface energy = " << show(c.surface_energy) << " J/m^2";
    }
  }
  res.description = d.str();
  std::ostringstream t;
  if (is_eepa(in)) {
    const auto& c = res.constants;
    t << "EEPA " << in.contact << ", R* = " << show(res.r_star * 1e3)
      << " mm: \u03bb\u209a = " << show(c.lambda_p);
    if (in.k_adh > 0.0) {
      t << ", k_adh = " << show(in.k_adh);
    } else {
      t << ", \u0394\u03b3 = " << show(c.surface_energy) << " J/m\u00b2";
    }
    t << ", f\u2080 = " << show(c.f0 * 1e3) << " mN, ";
    if (c.n == c.chi) {
      t << "n = \u03c7 = " << show(c.n);
    } else {
      t << "n = " << show(c.n) << ", \u03c7 = " << show(c.chi);
    }
  } else {
    t << "Hertz-Mindlin " << in.contact << ": E* = " << show(res.law.e_star * 1e-6)
      << " MPa, R* = " << show(res.r_star * 1e3) << " mm";
  }
  res.title = t.str();

  // Walk the waypoints; every waypoint is hit exactly. Overlap <= 0 ends the contact (its
  // books are closed with finish_contact and its history erased, eepa.md 4.7); a later
  // overlap starts a new, virgin contact.
  std::vector<double> path{in.path_mm.front() * 1e-3};
  const double h = step_m(in);
  for (std::size_t w = 1; w < in.path_mm.size(); ++w) {
    const double a = in.path_mm[w - 1] * 1e-3, b = in.path_mm[w] * 1e-3;
    const int m = std::max(1, static_cast<int>(std::ceil(std::abs(b - a) / h - 1e-9)));
    for (int k = 1; k <= m; ++k) path.push_back(k == m ? b : a + (b - a) * k / m);
  }
  law::ContactHistory hist;
  double dissipated = 0.0;
  res.rows.reserve(path.size());
  for (double delta : path) {
    RigRow row;
    row.overlap = delta;
    if (delta > 0.0) {
      law::ContactGeometry g;
      g.overlap = delta;
      g.radius_eff = res.r_star;
      g.mass_eff = 1.0;
      g.arm_i = r_i - 0.5 * delta;
      g.j_is_wall = is_wall(in);
      g.dt = 1.0;
      const law::ContactResult r = law::evaluate_contact(res.law, g, hist);
      dissipated += r.energy.hysteresis;
      row.force = r.f_spring;
      row.branch = r.branch;
      row.delta_p = hist.delta_p;
      row.k_adh = hist.k_adh;
      row.stored = r.stored_normal;
    } else if (hist.steps > 0) {
      dissipated += law::finish_contact(res.law, hist).hysteresis;
      hist = law::ContactHistory{};
    }
    row.dissipated = dissipated;
    res.rows.push_back(row);
  }
  return res;
}

namespace {
void put(std::ostream& os, double v) {
  char buf[32];
  const auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, v);
  os.write(buf, ptr - buf);
}
}  // namespace

void write_csv(const std::filesystem::path& file, const RigResult& r) {
  std::ofstream os(file);
  if (!os) throw InputError(file, "cannot open for writing");
  os << "# contact_rig (seedsim " << SEEDSIM_VERSION << "), quasi-static: " << r.description
     << "\n";
  os << "# units: overlap m, force N (+ repulsive), delta_p m, k_adh N/m^chi, energies J; "
        "dissipated = cumulative hysteresis\n";
  os << "overlap_m,force_N,branch,delta_p_m,k_adh,stored_J,dissipated_J\n";
  for (const RigRow& row : r.rows) {
    put(os, row.overlap);
    os << ',';
    put(os, row.force);
    os << ',' << law::to_string(row.branch) << ',';
    put(os, row.delta_p);
    os << ',';
    put(os, row.k_adh);
    os << ',';
    put(os, row.stored);
    os << ',';
    put(os, row.dissipated);
    os << '\n';
  }
  os.close();
  if (!os) throw InputError(file, "writing failed (disk full?)");
}

RigInputs load_toml(const std::filesystem::path& file, RigInputs in) {
  const toml::table t = parse_toml_file(file);
  struct Num {
    const char* key;
    double* value;
  };
  const Num nums[] = {
      {"youngs_modulus", &in.youngs_modulus},
      {"shear_modulus", &in.shear_modulus},
      {"poisson_ratio", &in.poisson_ratio},
      {"youngs_modulus_j", &in.youngs_modulus_j},
      {"shear_modulus_j", &in.shear_modulus_j},
      {"poisson_ratio_j", &in.poisson_ratio_j},
      {"radius_mm", &in.radius_mm},
      {"radius_j_mm", &in.radius_j_mm},
      {"surface_energy", &in.surface_energy},
      {"plasticity_ratio", &in.plasticity_ratio},
      {"pull_off_force", &in.pull_off_force},
      {"slope_exponent", &in.slope_exponent},
      {"tensile_exponent", &in.tensile_exponent},
      {"k1", &in.k1},
      {"k_adh", &in.k_adh},
      {"step_mm", &in.step_mm},
  };
  for (const auto& [k, node] : t) {
    const std::string key(k.str());
    const auto line = node.source().begin.line;
    if (key == "law" || key == "contact") {
      const auto s = node.value<std::string>();
      if (!s) throw InputError(file, line, key + " must be a string");
      (key == "law" ? in.law : in.contact) = *s;
      continue;
    }
    if (key == "path_mm") {
      const toml::array* a = node.as_array();
      if (!a) throw InputError(file, line, "path_mm must be an array of numbers (mm)");
      in.path_mm.clear();
      for (const auto& e : *a) {
        const auto v = e.value<double>();
        if (!v) throw InputError(file, e.source().begin.line, "path_mm: not a number");
        in.path_mm.push_back(*v);
      }
      continue;
    }
    bool known = false;
    for (const Num& n : nums) {
      if (key != n.key) continue;
      const auto v = node.value<double>();
      if (!v) throw InputError(file, line, key + " must be a number");
      *n.value = *v;
      known = true;
    }
    if (!known) {
      std::string all = "law, contact, path_mm";
      for (const Num& n : nums) all += std::string(", ") + n.key;
      throw InputError(file, line, "unknown key '" + key + "' (known: " + all + ")");
    }
  }
  return in;
}

}  // namespace seedsim::rig
