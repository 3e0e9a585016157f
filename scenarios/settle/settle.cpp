// settle: the bundled default run. Spheres rained into the settle-N box (benchmark.md) come
// to rest under seedsim's laws; the run writes an HDF5 trajectory with an XDMF file for
// ParaView, an energy-balance plot and a JSON summary.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "common/error.h"
#include "engine/output.h"
#include "engine/settle_case.h"
#include "io/plot.h"

using namespace seedsim;

int main(int argc, char** argv) {
  CLI::App app{
      "settle: spheres settling in a 50 mm box under seedsim's DEM contact laws "
      "(or Bullet's default contacts). Writes <out>/settle.h5 (+ .xdmf for ParaView), "
      "<out>/settle_energy.png and <out>/settle_summary.json."};
  int layers = 2;
  double duration = 0.2;
  int frames = 50;
  std::string out = "out";
  std::string law = "hertz-mindlin";
  std::string mode = "dem";
  bool contacts = false;
  app.add_option("--layers", layers, "lattice layers of 484 spheres (2 = settle-1k)")
      ->check(CLI::Range(1, 200));
  app.add_option("--duration", duration, "simulated time (s)")->check(CLI::PositiveNumber);
  app.add_option("--frames", frames, "frames written to HDF5")->check(CLI::Range(1, 100000));
  app.add_option("--out", out, "output directory");
  app.add_option("--law", law, "normal law")->check(CLI::IsMember({"hertz-mindlin", "eepa"}));
  app.add_option("--contacts", mode, "dem: seedsim's laws; bullet: Bullet's default contacts")
      ->check(CLI::IsMember({"dem", "bullet"}));
  app.add_flag("--write-contacts", contacts, "also write every contact force per frame");
  CLI11_PARSE(app, argc, argv);
  try {
    std::filesystem::create_directories(out);
    SettleCase c;
    c.layers = layers;
    c.normal = law == "eepa" ? law::NormalModel::eepa : law::NormalModel::hertz_mindlin;
    World w(settle_config(c, mode == "dem" ? ContactMode::dem : ContactMode::bullet));
    build_settle_case(w, c);
    w.initialize();
    const long steps = static_cast<long>(std::llround(duration / w.dt()));
    const long every = std::max(1L, steps / frames);
    std::printf(
        "settle: %zu spheres, %s contacts (%s), dt = %.3g s (%.3f of the Rayleigh step), %ld "
        "steps\n",
        w.sphere_count(), mode.c_str(), law.c_str(), w.dt(), w.dt() / w.rayleigh_time_step(),
        steps);
    const std::filesystem::path h5 = std::filesystem::path(out) / "settle.h5";
    RunWriter writer(h5, w, contacts);
    writer.write_frame(w);
    io::Series ke{"kinetic", {}, {}}, diss{"dissipated", {}, {}},
        pot{"potential - initial", {}, {}}, bal{"balance error", {}, {}};
    const double e0 = w.energy().balance(), p0 = w.energy().potential;
    for (long k = 1; k <= steps; ++k) {
      w.step();
      if (k % every == 0 || k == steps) {
        writer.write_frame(w);
        const EnergyTally e = w.energy();
        for (io::Series* s : {&ke, &diss, &pot, &bal}) s->x.push_back(w.time());
        ke.y.push_back(e.kinetic * 1e6);
        diss.y.push_back(e.dissipated() * 1e6);
        pot.y.push_back((e.potential - p0) * 1e6);
        bal.y.push_back((e.balance() - e0) * 1e6);
        std::fprintf(stderr, "\r  t = %.4f s  %3ld%%  contacts %zu  KE %.3e J", w.time(),
                     100 * k / steps, w.contact_count(), e.kinetic);
      }
    }
    std::fprintf(stderr, "\n");
    writer.close();
    io::PlotSpec spec;
    spec.title = "settle: energy of " + std::to_string(w.sphere_count()) + " spheres (" + law +
                 ", " + mode + ")";
    spec.x_label = "time (s)";
    spec.y_label = "energy (uJ)";
    spec.series = {ke, diss, pot, bal};
    const std::filesystem::path png = std::filesystem::path(out) / "settle_energy.png";
    io::write_plot_png(png, spec);
    const EnergyTally e = w.energy();
    nlohmann::ordered_json j;
    j["spheres"] = w.sphere_count();
    j["contact_mode"] = mode;
    j["normal_law"] = law;
    j["time_step_s"] = w.dt();
    j["simulated_time_s"] = w.time();
    j["final_kinetic_energy_J"] = e.kinetic;
    j["mean_height_m"] = mean_height(w);
    j["contacts_per_sphere"] =
        2.0 * static_cast<double>(w.contact_count()) / static_cast<double>(w.sphere_count());
    j["energy_balance_error_J"] = e.balance() - e0;
    j["potential_energy_released_J"] = p0 - e.potential;
    j["dissipated_J"] = {{"normal_damping", e.normal_damping},
                         {"tangential_damping", e.tangential_damping},
                         {"sliding", e.sliding},
                         {"rolling", e.rolling},
                         {"hysteresis", e.hysteresis}};
    std::ofstream(std::filesystem::path(out) / "settle_summary.json") << j.dump(2) << "\n";
    std::printf("wrote %s (+ .xdmf), %s, %s/settle_summary.json\n", h5.c_str(), png.c_str(),
                out.c_str());
    std::printf(
        "final KE %.3e J, mean height %.4f mm, %.2f contacts per sphere, energy balance error %.2e "
        "of the potential energy released\n",
        e.kinetic, mean_height(w) * 1e3, j["contacts_per_sphere"].get<double>(),
        (e.balance() - e0) / (p0 - e.potential));
    return 0;
  } catch (const std::exception& ex) {
    std::fprintf(stderr, "settle: %s\n", ex.what());
    return 1;
  }
}
