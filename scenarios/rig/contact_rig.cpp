// contact_rig: drive one contact of any law through a prescribed overlap history and write
// overlap, force and branch as CSV (plus a PNG of the loop). See README.md next to this file.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdio>
#include <exception>
#include <string>

#include "common/error.h"
#include "rig.h"
#ifdef SEEDSIM_RIG_HAVE_PNG
#include "rig_plot.h"
#endif

namespace {

std::string join(const std::vector<double>& v) {
  std::string s;
  for (std::size_t k = 0; k < v.size(); ++k) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v[k]);
    s += (k ? "," : "") + std::string(buf);
  }
  return s;
}

/// --config is read before the other options are bound, so the file supplies the defaults
/// and any flag on the command line overrides it.
std::string find_config(int argc, char** argv) {
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    if (a == "--config" && k + 1 < argc) return argv[k + 1];
    if (a.rfind("--config=", 0) == 0) return a.substr(9);
  }
  return {};
}

}  // namespace

int main(int argc, char** argv) {
  using seedsim::rig::RigInputs;
  RigInputs in;
  std::string config = find_config(argc, argv);
  try {
    if (!config.empty()) in = seedsim::rig::load_toml(config, in);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "contact_rig: error: %s\n", e.what());
    return 2;
  }
  std::string path_text = join(in.path_mm);
  std::string csv = "rig.csv", png = "rig.png", title;

  CLI::App app{
      "contact_rig: drive ONE contact (sphere-wall or sphere-sphere) through a prescribed\n"
      "overlap history, quasi-statically (no velocity: no damping, no friction), and write\n"
      "overlap, force and branch as CSV plus a PNG of the force-overlap loop (Thakur et al.\n"
      "2014 Fig. 10b for your own parameters).\n\n"
      "Parameters are given either physically (moduli, radii, surface energy, plasticity\n"
      "ratio) or directly (--k1, --k-adh, --pull-off-force). Lengths on the command line are\n"
      "in mm; everything else is SI. The CSV is SI throughout."};
  app.footer(
      "Examples:\n"
      "  contact_rig --law eepa --youngs-modulus 10e6 --poisson-ratio 0.3 --radius-mm 1 \\\n"
      "      --plasticity-ratio 0.6 --surface-energy 5 --pull-off-force -2e-3 \\\n"
      "      --path 0,0.05,0.02,0.07,0 --csv loop.csv --png loop.png\n"
      "  contact_rig --k1 1e5 --k-adh 2e5 --plasticity-ratio 0.7 --pull-off-force -1e-4 \\\n"
      "      --slope-exponent 1 --tensile-exponent 1 --path 0,0.2,0,0.3,0\n"
      "  contact_rig --config my_law.toml --png ''   (TOML keys = the option names with _)");
  app.get_formatter()->column_width(38);

  app.add_option("--config", config,
                 "TOML file of parameters; its keys are the long option "
                 "names with '_' (path_mm is an array). Flags override it");
  app.add_option("--law", in.law, "Normal contact law: eepa or hertz-mindlin")
      ->check(CLI::IsMember({"eepa", "hertz-mindlin"}))
      ->capture_default_str();
  app.add_option("--contact", in.contact, "Geometry: sphere-wall or sphere-sphere")
      ->check(CLI::IsMember({"sphere-wall", "sphere-sphere"}))
      ->capture_default_str();
  auto* e = app.add_option("--youngs-modulus", in.youngs_modulus, "E of sphere i (unit: Pa)")
                ->capture_default_str();
  auto* g = app.add_option("--shear-modulus", in.shear_modulus,
                           "G of sphere i (unit: Pa), EDEM's input; replaces E (E = 2G(1+nu))");
  e->excludes(g);
  app.add_option("--poisson-ratio", in.poisson_ratio, "nu of sphere i (unit: -), in (-1, 0.5)")
      ->capture_default_str();
  auto* ej = app.add_option("--youngs-modulus-j", in.youngs_modulus_j,
                            "E of body j (unit: Pa). Default: same as sphere i for "
                            "sphere-sphere, a rigid wall for sphere-wall");
  auto* gj = app.add_option("--shear-modulus-j", in.shear_modulus_j,
                            "G of body j (unit: Pa), replaces --youngs-modulus-j");
  ej->excludes(gj);
  app.add_option("--poisson-ratio-j", in.poisson_ratio_j,
                 "nu of body j (unit: -). Default: same as sphere i");
  app.add_option("--radius-mm", in.radius_mm, "R_i, radius of sphere i (unit: mm)")
      ->capture_default_str();
  app.add_option("--radius-j-mm", in.radius_j_mm,
                 "R_j (unit: mm), sphere-sphere only. Default: R_i");
  app.add_option("--plasticity-ratio", in.plasticity_ratio,
                 "EEPA lambda_p = 1 - k1/k2 (unit: -), in [0, 1)")
      ->capture_default_str();
  app.add_option("--surface-energy", in.surface_energy,
                 "EEPA surface energy Delta-gamma (unit: J/m^2); F_a = 1.5 pi Dg sqrt(2 R* dp)")
      ->capture_default_str();
  app.add_option("--pull-off-force", in.pull_off_force,
                 "EEPA f0, signed: negative is attractive (unit: N)")
      ->capture_default_str();
  app.add_option("--slope-exponent", in.slope_exponent, "EEPA n (unit: -)")->capture_default_str();
  app.add_option("--tensile-exponent", in.tensile_exponent, "EEPA chi (unit: -)")
      ->capture_default_str();
  app.add_option("--k1", in.k1,
                 "EEPA virgin loading stiffness, direct (unit: N/m^n); 0 = (4/3) E* R*^(2-n)")
      ->capture_default_str();
  app.add_option("--k-adh", in.k_adh,
                 "EEPA adhesive stiffness, direct (unit: N/m^chi); replaces --surface-energy")
      ->capture_default_str();
  app.add_option("--path", path_text,
                 "Overlap waypoints (unit: mm), comma separated; <= 0 means out of contact")
      ->capture_default_str();
  app.add_option("--step-mm", in.step_mm,
                 "Largest overlap step (unit: mm); 0 = 1/2000 of the deepest waypoint")
      ->capture_default_str();
  app.add_option("--csv", csv, "CSV output file")->capture_default_str();
#ifdef SEEDSIM_RIG_HAVE_PNG
  app.add_option("--png", png, "PNG plot of the loop; '' = none")->capture_default_str();
  app.add_option("--title", title, "Plot title. Default: the law's parameters");
#endif
  CLI11_PARSE(app, argc, argv);

  try {
    in.path_mm = seedsim::rig::parse_list(path_text, "path (--path)");
    const seedsim::rig::RigResult r = seedsim::rig::run(in);
    seedsim::rig::write_csv(csv, r);
    std::printf("contact_rig: %s\n", r.description.c_str());
    double f_min = 0.0, f_max = 0.0;
    for (const auto& row : r.rows) {
      f_min = std::min(f_min, row.force);
      f_max = std::max(f_max, row.force);
    }
    std::printf("  %zu rows -> %s; force range [%g, %g] N; dissipated %g J\n", r.rows.size(),
                csv.c_str(), f_min, f_max, r.rows.back().dissipated);
#ifdef SEEDSIM_RIG_HAVE_PNG
    if (!png.empty()) {
      seedsim::rig::write_loop_png(png, r, title.empty() ? r.title : title);
      std::printf("  plot -> %s\n", png.c_str());
    }
#endif
  } catch (const std::exception& ex) {
    std::fprintf(stderr, "contact_rig: error: %s\n", ex.what());
    return 2;
  }
  return 0;
}
