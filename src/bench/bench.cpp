// bench: the settle-N case of ../shared/reference/benchmark.md with our laws and with Bullet's
// default contacts, in one run on one machine, so every figure is a ratio against a baseline
// measured in the same invocation. It prints figures; it never fails on time.
#include <sys/resource.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>

#include "engine/settle_case.h"

using namespace seedsim;

namespace {

struct Figures {
  std::string name;
  std::size_t spheres = 0;
  long steps = 0;
  double seconds = 0.0;
  double contacts_per_sphere = 0.0;
  double kinetic_energy = 0.0;
  double mean_height = 0.0;
  double sphere_steps_per_second() const { return spheres * static_cast<double>(steps) / seconds; }
};

double peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;
}

Figures run_case(const SettleCase& c, ContactMode mode, long steps, const std::string& name) {
  World w(settle_config(c, mode));
  build_settle_case(w, c);
  w.initialize();
  Figures f;
  f.name = name;
  f.spheres = w.sphere_count();
  f.steps = steps;
  double contacts = 0.0;
  long counted = 0;
  const long report = std::max(1L, steps / 10);
  const auto t0 = std::chrono::steady_clock::now();
  for (long k = 0; k < steps; ++k) {
    w.step();
    if (k >= steps - 1000) {
      contacts += static_cast<double>(w.contact_count());
      ++counted;
    }
    if ((k + 1) % report == 0) {
      std::fprintf(stderr, "\r  %-28s %3ld%%", name.c_str(), 100 * (k + 1) / steps);
    }
  }
  f.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::fprintf(stderr, "\n");
  f.contacts_per_sphere = 2.0 * contacts / std::max(1L, counted) / static_cast<double>(f.spheres);
  f.kinetic_energy = w.kinetic_energy();
  f.mean_height = mean_height(w);
  return f;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "bench: settle-N (benchmark.md) with seedsim's DEM laws and with Bullet's default "
      "contacts in the same run. Prints sphere-steps per second, contacts per sphere, final "
      "kinetic energy and mean height, and ratios against the first case."};
  int layers = 2;
  long steps = 20000;
  std::string json_path;
  bool skip_bullet = false;
  bool eepa = true;
  app.add_option("--layers", layers,
                 "lattice layers: 2 = settle-1k, 22 = settle-10k, 103 = settle-50k")
      ->check(CLI::Range(1, 200));
  app.add_option("--steps", steps, "time steps of 1e-5 s (benchmark: 20000)")
      ->check(CLI::PositiveNumber);
  app.add_option("--json", json_path, "also write the figures to this JSON file");
  app.add_flag("--no-bullet", skip_bullet, "skip Bullet's default contacts");
  app.add_flag("--eepa,!--no-eepa", eepa,
               "also run EEPA (plasticity 0.5, surface energy 0.5 J/m^2)");
  CLI11_PARSE(app, argc, argv);

  SettleCase c;
  c.layers = layers;
  std::printf("settle-N: %d layers, %ld steps of %.1e s, lattice seed %llu, 1 thread\n", layers,
              steps, c.dt, static_cast<unsigned long long>(c.seed));
  std::vector<Figures> all;
  all.push_back(run_case(c, ContactMode::dem, steps, "seedsim Hertz-Mindlin"));
  if (eepa) {
    SettleCase e = c;
    e.normal = law::NormalModel::eepa;
    all.push_back(run_case(e, ContactMode::dem, steps, "seedsim EEPA"));
  }
  if (!skip_bullet)
    all.push_back(run_case(c, ContactMode::bullet, steps, "Bullet default contacts"));

  std::printf("\n%-26s %8s %10s %14s %8s %12s %10s %8s\n", "case", "spheres", "seconds",
              "sphere-steps/s", "ratio", "contacts/sph", "KE (J)", "z (mm)");
  nlohmann::json j;
  for (const Figures& f : all) {
    std::printf("%-26s %8zu %10.3f %14.4g %8.3f %12.3f %10.3e %8.4f\n", f.name.c_str(), f.spheres,
                f.seconds, f.sphere_steps_per_second(),
                f.sphere_steps_per_second() / all[0].sphere_steps_per_second(),
                f.contacts_per_sphere, f.kinetic_energy, f.mean_height * 1e3);
    j["cases"].push_back(
        {{"name", f.name},
         {"spheres", f.spheres},
         {"steps", f.steps},
         {"seconds", f.seconds},
         {"sphere_steps_per_second", f.sphere_steps_per_second()},
         {"ratio_to_first", f.sphere_steps_per_second() / all[0].sphere_steps_per_second()},
         {"contacts_per_sphere", f.contacts_per_sphere},
         {"kinetic_energy_J", f.kinetic_energy},
         {"mean_height_m", f.mean_height}});
  }
  std::printf("peak resident memory: %.1f MB\n", peak_rss_mb());
  j["peak_rss_MB"] = peak_rss_mb();
  j["lattice_seed"] = c.seed;
  if (!json_path.empty()) std::ofstream(json_path) << j.dump(2) << "\n";
  return 0;
}
