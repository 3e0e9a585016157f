// make_meshes: writes the parametric seed and soil meshes (binary STL, millimetres) and prints
// the README table of dimensions, volume and density. See shapes/README.md.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "common/error.h"
#include "shapes/mass_properties.h"
#include "shapes/parametric.h"

int main(int argc, char** argv) {
  using namespace seedsim::shapes;
  CLI::App app{
      "make_meshes: generate the four maize seed meshes (paper Figure 2) and the three\n"
      "soil particle meshes (Figure 3) as binary STL in millimetres."};
  std::string dir = "meshes";
  double seed_mass_g = 0.31, soil_density = 2650, soil_diameter_mm = 2.0;
  app.add_option("-o,--output-dir", dir, "directory for the STL files");
  app.add_option("--seed-mass", seed_mass_g, "seed mass for the implied density, g");
  app.add_option("--soil-density", soil_density, "soil particle density, kg/m^3");
  app.add_option("--soil-diameter", soil_diameter_mm,
                 "diameter of the soil sphere, mm; the other soil shapes have its volume");
  CLI11_PARSE(app, argc, argv);
  try {
    std::filesystem::create_directories(dir);
    auto row = [&](const std::string& name, const TriMesh& m, double mass_g, double density) {
      const auto mp = compute_mass_properties(m);
      const Eigen::Vector3d e = m.bbox_max() - m.bbox_min();
      const double v_mm3 = mp.volume;  // mesh in mm
      if (density <= 0) density = mass_g * 1e-3 / (v_mm3 * 1e-9);
      if (mass_g <= 0) mass_g = density * v_mm3 * 1e-9 * 1e3;
      std::printf("| %s | %.3f x %.3f x %.3f | %.2f | %.4f | %.0f | %zu |\n", name.c_str(), e.x(),
                  e.y(), e.z(), v_mm3, mass_g, density, m.triangles.size());
      write_stl_binary(std::filesystem::path(dir) / (name + ".stl"), m, "seedsim " + name + " mm");
    };
    std::printf(
        "| shape | width x height x thickness mm | volume mm^3 | mass g | density "
        "kg/m^3 | triangles |\n|---|---|---|---|---|---|\n");
    for (auto s : all_seed_shapes()) row(to_string(s), make_seed(s), seed_mass_g, 0);
    const double r = 0.5 * soil_diameter_mm;
    const double v = 4.0 / 3.0 * std::numbers::pi * r * r * r;
    // Equal-volume soil shapes: same mass per particle, so a shape effect is not a size effect.
    const double cyl_d = std::cbrt(4 * v / std::numbers::pi);  // d = L
    const double tet_a = std::cbrt(6 * std::sqrt(2.0) * v);
    row("soil_sphere", make_sphere(r, 48, 96), 0, soil_density);
    row("soil_cylinder", make_cylinder(0.5 * cyl_d, cyl_d, 96), 0, soil_density);
    row("soil_tetrahedron", make_regular_tetrahedron(tet_a), 0, soil_density);
  } catch (const seedsim::InputError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
