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

#ifdef _OPENMP
#include <omp.h>
#endif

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
  long long bullet_queries = 0;
  double contact_evaluations = 0.0;  ///< summed over all steps
  double sphere_steps_per_second() const { return spheres * static_cast<double>(steps) / seconds; }
};

double peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;
}

Figures run_case(const SettleCase& c, ContactMode mode, long steps, const std::string& name,
                 double skin, int threads) {
  WorldConfig cfg = settle_config(c, mode);
  cfg.skin = skin;
  cfg.threads = threads;
  World w(cfg);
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
    f.contact_evaluations += static_cast<double>(w.contact_count());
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
  f.bullet_queries = w.candidate_rebuilds();
  return f;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "bench: the settle-N case of benchmark.md, in one run: (a) the per-step Bullet path, "
      "(b) the neighbour-list (skin) path on one thread, (c) the skin path on all cores, "
      "(d) Bullet's default contacts, with Hertz-Mindlin, and the skin path with EEPA. Prints "
      "sphere-steps per second with ratios against (a), contacts per sphere, Bullet queries, "
      "cost per sphere-step and per contact, final kinetic energy and mean height."};
  std::vector<int> layer_list{2};
  long steps = 20000;
  std::string json_path;
  bool skip_bullet = false, skip_per_step = false;
  bool eepa = true;
  double skin = 0.4;
  app.add_option("--layers", layer_list,
                 "lattice layers, one or more: 2 = settle-1k, 22 = settle-10k, 103 = settle-50k")
      ->check(CLI::Range(1, 200))
      ->delimiter(',');
  app.add_option("--steps", steps, "time steps of 1e-5 s (benchmark: 20000)")
      ->check(CLI::PositiveNumber);
  app.add_option("--skin", skin, "neighbour-list skin as a fraction of the sphere radius")
      ->check(CLI::PositiveNumber);
  app.add_option("--json", json_path, "also write the figures to this JSON file");
  app.add_flag("--no-bullet", skip_bullet, "skip Bullet's default contacts (d)");
  app.add_flag("--no-per-step", skip_per_step, "skip the per-step Bullet path (a)");
  app.add_flag("--eepa,!--no-eepa", eepa,
               "also run EEPA (plasticity 0.5, surface energy 0.5 J/m^2) on the skin path");
  CLI11_PARSE(app, argc, argv);

  int cores = 1;
#ifdef _OPENMP
  cores = omp_get_max_threads();
#endif
  nlohmann::json j;
  for (int layers : layer_list) {
    SettleCase c;
    c.layers = layers;
    std::printf("\nsettle-N: %d layers (%d spheres), %ld steps of %.1e s, lattice seed %llu\n",
                layers, 484 * layers, steps, c.dt, static_cast<unsigned long long>(c.seed));
    std::vector<Figures> all;
    if (!skip_per_step) {
      all.push_back(run_case(c, ContactMode::dem, steps, "(a) per-step Bullet path", 0.0, 1));
    }
    all.push_back(run_case(c, ContactMode::dem, steps, "(b) skin path, 1 thread", skin, 1));
    if (cores > 1) {
      all.push_back(run_case(c, ContactMode::dem, steps,
                             "(c) skin path, " + std::to_string(cores) + " threads", skin, cores));
    }
    if (!skip_bullet) {
      all.push_back(run_case(c, ContactMode::bullet, steps, "(d) Bullet default contacts", 0.0, 1));
    }
    if (eepa) {
      SettleCase e = c;
      e.normal = law::NormalModel::eepa;
      all.push_back(run_case(e, ContactMode::dem, steps, "EEPA, skin path, 1 thread", skin, 1));
    }
    std::printf("%-30s %10s %13s %7s %9s %9s %10s %10s %10s %8s\n", "case", "seconds",
                "sphere-step/s", "ratio", "contact/s", "queries", "ns/sph-st", "ns/contact",
                "KE (J)", "z (mm)");
    for (const Figures& f : all) {
      const double sps = f.sphere_steps_per_second();
      std::printf("%-30s %10.3f %13.4g %7.2f %9.3f %9lld %10.1f %10.1f %10.3e %8.4f\n",
                  f.name.c_str(), f.seconds, sps, sps / all[0].sphere_steps_per_second(),
                  f.contacts_per_sphere, f.bullet_queries, 1e9 / sps,
                  1e9 * f.seconds / std::max(1.0, f.contact_evaluations), f.kinetic_energy,
                  f.mean_height * 1e3);
      j["cases"].push_back(
          {{"layers", layers},
           {"name", f.name},
           {"spheres", f.spheres},
           {"steps", f.steps},
           {"seconds", f.seconds},
           {"sphere_steps_per_second", sps},
           {"ratio_to_first", sps / all[0].sphere_steps_per_second()},
           {"contacts_per_sphere", f.contacts_per_sphere},
           {"bullet_queries", f.bullet_queries},
           {"ns_per_sphere_step", 1e9 / sps},
           {"ns_per_contact_evaluation", 1e9 * f.seconds / std::max(1.0, f.contact_evaluations)},
           {"kinetic_energy_J", f.kinetic_energy},
           {"mean_height_m", f.mean_height}});
    }
  }
  std::printf("peak resident memory: %.1f MB\n", peak_rss_mb());
  j["peak_rss_MB"] = peak_rss_mb();
  j["lattice_seed"] = SettleCase{}.seed;
  if (!json_path.empty()) std::ofstream(json_path) << j.dump(2) << "\n";
  return 0;
}
