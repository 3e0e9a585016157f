// clump: mesh in, clump file (TOML) and three-view PNG out. See shapes/README.md.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <sstream>

#include "common/error.h"
#include "shapes/clump_fit.h"
#include "shapes/mass_properties.h"
#include "shapes/mesh_io.h"
#include "shapes/render.h"
#include "shapes/sha256.h"

namespace {

using namespace seedsim::shapes;

void print_fidelity(const Clump& c) {
  const Fidelity& f = c.fidelity;
  std::printf("%s: %d spheres (%s)\n", c.name.c_str(), f.sphere_count, c.method.c_str());
  std::printf("  mesh volume     %.6g mm^3, mass %.6g g, density %.6g kg/m^3\n",
              f.mesh_volume * 1e9, c.mass * 1e3, c.density);
  std::printf("  union volume    %.6g mm^3 (%+.2f %%)\n", f.union_volume * 1e9,
              100 * f.volume_error);
  std::printf("  surface dev.    mean %.4f mm, max %.4f mm (%d samples)\n",
              f.mean_surface_deviation * 1e3, f.max_surface_deviation * 1e3, f.surface_samples);
  std::printf("  max protrusion  %.4f mm\n", f.max_protrusion * 1e3);
  std::printf("  bbox mesh       %.4f x %.4f x %.4f mm\n", f.mesh_bbox.x() * 1e3,
              f.mesh_bbox.y() * 1e3, f.mesh_bbox.z() * 1e3);
  std::printf("  bbox union      %.4f x %.4f x %.4f mm (worst axis %.4f mm)\n",
              f.union_bbox.x() * 1e3, f.union_bbox.y() * 1e3, f.union_bbox.z() * 1e3,
              f.max_bbox_error() * 1e3);
  std::printf("  moments mesh    %.6g %.6g %.6g kg m^2\n", f.mesh_principal_moments.x(),
              f.mesh_principal_moments.y(), f.mesh_principal_moments.z());
  std::printf("  moments union   %.6g %.6g %.6g kg m^2 (worst |error| %.2f %%)\n",
              f.union_principal_moments.x(), f.union_principal_moments.y(),
              f.union_principal_moments.z(), 100 * f.max_moment_error());
}

std::vector<int> parse_list(const std::string& text) {
  std::vector<int> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(std::stoi(item));
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "clump: turn a closed triangle mesh (OBJ, STL, PLY) into a multi-sphere clump.\n"
      "Writes a TOML clump file (spheres in the body frame, mass, principal moments and frame\n"
      "from the mesh, fidelity figures, the mesh's SHA-256) and a three-view PNG."};
  std::string mesh_path, unit_text, out_path, png_path, name, method_text = "optimized", study;
  double mass_g = 0, density = 0;
  int spheres = 20, max_spheres = 64;
  bool repair = false, to_target = false;
  FidelityTarget target;
  double target_volume_pct = 5, target_mean_mm = 0.15, target_bbox_mm = 0.3;
  FitOptions fit;
  FidelityOptions fid;
  app.add_option("mesh", mesh_path, "input mesh (.obj, .stl ASCII or binary, .ply)")->required();
  app.add_option("--unit", unit_text, "length unit of the mesh file: mm or m (required)")
      ->required();
  auto* mass_opt = app.add_option("--mass", mass_g, "mass of the particle, g");
  auto* dens_opt = app.add_option("--density", density, "density of the particle, kg/m^3");
  mass_opt->excludes(dens_opt);
  app.add_option("-n,--spheres", spheres, "number of spheres N")->check(CLI::Range(1, 10000));
  app.add_flag("--to-target", to_target,
               "use the smallest N (up to --max-spheres) meeting the fidelity target");
  app.add_option("--max-spheres", max_spheres, "largest N tried by --to-target");
  app.add_option("--target-volume", target_volume_pct, "target |union - mesh| volume, %");
  app.add_option("--target-mean-dev", target_mean_mm, "target mean surface deviation, mm");
  app.add_option("--target-bbox", target_bbox_mm, "target bounding-box error per axis, mm");
  app.add_option("--method", method_text,
                 "optimized (default) | edt_greedy | favier | ferellec_mcdowell");
  app.add_option("--protrusion", fit.protrusion_fraction,
                 "allowed sphere reach beyond the mesh, fraction of the smallest extent");
  app.add_option("--fit-samples", fit.fit_samples, "surface points the optimiser fits");
  app.add_option("--check-samples", fid.surface_samples, "surface points for the fidelity");
  app.add_option("--voxels", fid.voxels_along_longest,
                 "voxels along the longest axis for the "
                 "union volume");
  app.add_flag("--repair", repair,
               "merge near-duplicate vertices, drop degenerate faces, fix orientation");
  app.add_option("-o,--output", out_path, "clump file (default: <mesh>.clump.toml)");
  app.add_option("--png", png_path, "three-view PNG (default: <mesh>.clump.png; 'none' to skip)");
  app.add_option("--name", name, "clump name (default: the mesh file's stem)");
  app.add_option("--study", study,
                 "comma-separated N list: print a markdown table of every method at each N "
                 "and write nothing");
  CLI11_PARSE(app, argc, argv);
  try {
    ReadOptions ro;
    ro.unit = parse_length_unit(unit_text);
    ro.repair = repair;
    const std::filesystem::path input(mesh_path);
    const ReadResult read = read_mesh(input, ro);
    if (read.repair) std::printf("repair: %s\n", read.repair->summary().c_str());
    ClumpRequest req;
    req.name = name.empty() ? input.stem().string() : name;
    if (mass_g > 0) {
      req.mass = mass_g * 1e-3;
    } else if (density > 0) {
      req.density = density;
    } else {
      throw std::invalid_argument("give --mass (g) or --density (kg/m^3): no default is assumed");
    }
    fit.method = parse_clump_method(method_text);
    fit.spheres = spheres;
    req.fit = fit;
    req.fidelity = fid;
    if (!study.empty()) {
      std::printf(
          "| N | method | union vol. err. %% | mean dev. mm | max dev. mm | bbox err. mm "
          "| max protrusion mm | worst abs. moment err. %% |\n|---|---|---|---|---|---|---|---|\n");
      for (int n : parse_list(study)) {
        for (auto m : {ClumpMethod::favier, ClumpMethod::edt_greedy, ClumpMethod::ferellec_mcdowell,
                       ClumpMethod::optimized}) {
          req.fit.spheres = n;
          req.fit.method = m;
          const Clump c = make_clump(read.mesh, req);
          const Fidelity& f = c.fidelity;
          std::printf("| %d | %s | %+.2f | %.3f | %.3f | %.3f | %.3f | %.2f |\n", n,
                      to_string(m).c_str(), 100 * f.volume_error, f.mean_surface_deviation * 1e3,
                      f.max_surface_deviation * 1e3, f.max_bbox_error() * 1e3,
                      f.max_protrusion * 1e3, 100 * f.max_moment_error());
          std::fflush(stdout);
        }
      }
      return 0;
    }
    Clump clump;
    if (to_target) {
      target.max_volume_error = target_volume_pct / 100;
      target.max_mean_deviation = target_mean_mm * 1e-3;
      target.max_bbox_error = target_bbox_mm * 1e-3;
      clump = make_clump_to_target(read.mesh, req, target, max_spheres);
      if (!target.met(clump.fidelity)) {
        std::printf("warning: no N up to %d meets the target; writing N = %d\n", max_spheres,
                    max_spheres);
      }
    } else {
      clump = make_clump(read.mesh, req);
    }
    clump.source_mesh = mesh_path;
    clump.source_sha256 = sha256_file(input);
    clump.source_unit = ro.unit == LengthUnit::metre ? "m" : "mm";
    std::filesystem::path out = out_path.empty()
                                    ? std::filesystem::path(input).replace_extension(".clump.toml")
                                    : std::filesystem::path(out_path);
    write_clump_file(out, clump);
    print_fidelity(clump);
    std::printf("wrote %s\n", out.string().c_str());
    if (png_path != "none") {
      std::filesystem::path png = png_path.empty()
                                      ? std::filesystem::path(input).replace_extension(".clump.png")
                                      : std::filesystem::path(png_path);
      TriMesh body = read.mesh;
      body.transform(clump.rotation_mesh_to_body,
                     -clump.rotation_mesh_to_body * clump.com_in_mesh_frame);
      render_clump_png(png, body, clump);
      std::printf("wrote %s\n", png.string().c_str());
    }
  } catch (const seedsim::InputError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
  return 0;
}
