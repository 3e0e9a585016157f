// bench: the settle-N case of ../shared/reference/benchmark.md with our laws, with Bullet's
// default contacts and (when it is installed) in LIGGGHTS, in one run on one machine, so every
// figure is a ratio against a baseline measured in the same invocation. It prints figures; it
// never fails on time.
//
// Every case runs in a child process of its own (fork; LIGGGHTS by exec), so each case's peak
// resident memory is its own (the child's VmHWM, or wait4's ru_maxrss for LIGGGHTS) and not
// the largest of all cases run so far. The parent never starts an OpenMP thread, so the
// children fork from a process without a thread pool.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <regex>
#include <sstream>

#include "engine/settle_case.h"

#ifdef _OPENMP
#include <omp.h>
#endif

#ifndef SEEDSIM_BENCH_DIR
#define SEEDSIM_BENCH_DIR "."
#endif

using namespace seedsim;

namespace {

struct Figures {
  std::string name;
  std::size_t spheres = 0;
  long steps = 0;
  double seconds = 0.0;
  /// CPU time of the stepping loop (user + system, all threads of the case's process): less
  /// sensitive than `seconds` to other processes on a shared machine (unit: s).
  double cpu_seconds = 0.0;
  /// Mean contacts a sphere has (pair contacts count for both spheres, wall contacts for one),
  /// over the last 1000 steps.
  double contacts_per_sphere = 0.0;
  /// Sphere-sphere contacts per sphere (2 pairs / N), over the last 1000 steps: LIGGGHTS'
  /// contact/atom counts these only.
  double coordination = 0.0;
  double kinetic_energy = 0.0;  ///< translational + rotational (unit: J)
  double mean_height = 0.0;     ///< (unit: m)
  long long bullet_queries = 0;
  long long partial_queries = 0;     ///< of those, partial rebuilds (WorldConfig::partial_rebuild)
  long long refreshed_bodies = 0;    ///< bodies the partial rebuilds asked for, summed
  long long tree_builds = 0;         ///< Bullet's AABB tree built anew (WorldConfig::tree_refit)
  double contact_evaluations = 0.0;  ///< summed over all steps
  double peak_rss_mb = 0.0;          ///< the case's process (VmHWM / ru_maxrss)
  double growth_mb = 0.0;            ///< VmHWM minus the resident memory before the world was built
  bool ok = true;
  std::string error;
  /// --stages: per-thread, per-stage wall seconds and thread CPU seconds (World::stage_profile).
  nlohmann::json stages;
  double sphere_steps_per_second() const { return spheres * static_cast<double>(steps) / seconds; }
};

nlohmann::json to_json(const Figures& f) {
  return {{"name", f.name},
          {"spheres", f.spheres},
          {"steps", f.steps},
          {"seconds", f.seconds},
          {"cpu_seconds", f.cpu_seconds},
          {"contacts_per_sphere", f.contacts_per_sphere},
          {"coordination", f.coordination},
          {"kinetic_energy_J", f.kinetic_energy},
          {"mean_height_m", f.mean_height},
          {"bullet_queries", f.bullet_queries},
          {"partial_queries", f.partial_queries},
          {"refreshed_bodies", f.refreshed_bodies},
          {"tree_builds", f.tree_builds},
          {"contact_evaluations", f.contact_evaluations},
          {"peak_rss_MB", f.peak_rss_mb},
          {"memory_growth_MB", f.growth_mb},
          {"ok", f.ok},
          {"error", f.error},
          {"stages", f.stages}};
}

Figures from_json(const nlohmann::json& j) {
  Figures f;
  f.name = j.at("name");
  f.spheres = j.at("spheres");
  f.steps = j.at("steps");
  f.seconds = j.at("seconds");
  f.cpu_seconds = j.at("cpu_seconds");
  f.contacts_per_sphere = j.at("contacts_per_sphere");
  f.coordination = j.at("coordination");
  f.kinetic_energy = j.at("kinetic_energy_J");
  f.mean_height = j.at("mean_height_m");
  f.bullet_queries = j.at("bullet_queries");
  f.partial_queries = j.at("partial_queries");
  f.refreshed_bodies = j.at("refreshed_bodies");
  f.tree_builds = j.at("tree_builds");
  f.contact_evaluations = j.at("contact_evaluations");
  f.peak_rss_mb = j.at("peak_rss_MB");
  f.growth_mb = j.at("memory_growth_MB");
  f.ok = j.at("ok");
  f.error = j.at("error");
  f.stages = j.at("stages");
  return f;
}

/// A field of /proc/self/status in MB (VmRSS, VmHWM), 0 if unavailable.
double cpu_seconds_now() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

double proc_status_mb(const std::string& field) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(field + ":", 0) == 0) return std::atof(line.c_str() + field.size() + 1) / 1024.0;
  }
  return 0.0;
}

/// How a case finds its contacts: the WorldConfig switches the cases differ by.
struct Path {
  bool bullet_narrowphase = false;  ///< (a)
  bool partial_rebuild = true;      ///< false: (b0)
  bool tree_refit = true;           ///< false: (b1)
  bool drift_staleness = true;      ///< false: (b2)
};

Figures run_case(const SettleCase& c, ContactMode mode, long steps, const std::string& name,
                 double skin, int threads, bool stages, const Path& path) {
  const double rss0 = proc_status_mb("VmRSS");
  WorldConfig cfg = settle_config(c, mode);
  cfg.skin = skin;
  cfg.threads = threads;
  cfg.bullet_narrowphase = path.bullet_narrowphase;
  cfg.partial_rebuild = path.partial_rebuild;
  cfg.tree_refit = path.tree_refit;
  cfg.drift_staleness = path.drift_staleness;
  cfg.profile_stages = stages && mode == ContactMode::dem;
  World w(cfg);
  build_settle_case(w, c);
  w.initialize();
  Figures f;
  f.name = name;
  f.spheres = w.sphere_count();
  f.steps = steps;
  double contacts = 0.0, pairs = 0.0;
  long counted = 0;
  const long report = std::max(1L, steps / 10);
  const auto t0 = std::chrono::steady_clock::now();
  const double cpu0 = cpu_seconds_now();
  for (long k = 0; k < steps; ++k) {
    w.step();
    f.contact_evaluations += static_cast<double>(w.contact_count());
    if (k >= steps - 1000) {
      std::size_t p = 0;  // by key: building the contact records would cost their memory
      for (std::size_t i = 0; i < w.contact_count(); ++i) p += w.contact_key(i).is_wall() ? 0 : 1;
      contacts += static_cast<double>(w.contact_count());
      pairs += static_cast<double>(p);
      ++counted;
    }
    if ((k + 1) % report == 0) {
      std::fprintf(stderr, "\r  %-30s %3ld%%", name.c_str(), 100 * (k + 1) / steps);
    }
  }
  f.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  f.cpu_seconds = cpu_seconds_now() - cpu0;
  std::fprintf(stderr, "\n");
  const double n = static_cast<double>(f.spheres), m = static_cast<double>(std::max(1L, counted));
  f.contacts_per_sphere = (contacts + pairs) / m / n;  // a pair counts for both of its spheres
  f.coordination = 2.0 * pairs / m / n;
  f.kinetic_energy = w.kinetic_energy();
  f.mean_height = mean_height(w);
  f.bullet_queries = w.candidate_rebuilds();
  f.partial_queries = w.partial_rebuilds();
  f.refreshed_bodies = w.refreshed_bodies();
  f.tree_builds = w.tree_builds();
  f.peak_rss_mb = proc_status_mb("VmHWM");
  f.growth_mb = f.peak_rss_mb - rss0;
  if (cfg.profile_stages) {
    const StageProfile& p = w.stage_profile();
    nlohmann::json names = nlohmann::json::array();
    for (int k = 0; k < StageProfile::count; ++k) names.push_back(StageProfile::name(k));
    nlohmann::json seconds = nlohmann::json::array(), cpu = nlohmann::json::array();
    nlohmann::json stage_cpu = nlohmann::json::array();
    for (std::size_t t = 0; t < p.seconds.size(); ++t) {
      nlohmann::json row = nlohmann::json::array(), cpu_row = nlohmann::json::array();
      for (double v : p.seconds[t]) row.push_back(v);
      for (double v : p.cpu[t]) cpu_row.push_back(v);
      seconds.push_back(row);
      stage_cpu.push_back(cpu_row);
      cpu.push_back(p.cpu_seconds[t]);
    }
    f.stages = nlohmann::json::object();
    f.stages["names"] = names;
    f.stages["seconds"] = seconds;
    f.stages["cpu_seconds"] = cpu;
    f.stages["stage_cpu_seconds"] = stage_cpu;
    f.stages["steps"] = p.steps;
  }
  return f;
}

/// --stages: microseconds per step of each stage on each thread.
void print_stages(const Figures& f) {
  if (f.stages.is_null()) return;
  const auto& sec = f.stages.at("seconds");
  const auto& cpu = f.stages.at("stage_cpu_seconds");
  const double steps = std::max(1.0, f.stages.at("steps").get<double>());
  std::printf(
      "\n%s: microseconds per step of each stage, wall clock and thread CPU per thread (a "
      "wait is at the barrier after its stage)\n%-14s",
      f.name.c_str(), "stage");
  for (std::size_t t = 0; t < sec.size(); ++t) std::printf("  wall %zu   cpu %zu", t, t);
  std::printf("\n");
  const auto& names = f.stages.at("names");
  std::vector<double> total(sec.size(), 0.0);
  for (std::size_t k = 0; k < names.size(); ++k) {
    std::printf("%-14s", names[k].get<std::string>().c_str());
    for (std::size_t t = 0; t < sec.size(); ++t) {
      const double v = sec[t][k].get<double>() / steps * 1e6;
      total[t] += v;
      std::printf(" %7.1f %7.1f", v, cpu[t][k].get<double>() / steps * 1e6);
    }
    std::printf("\n");
  }
  std::printf("%-14s", "sum");
  for (std::size_t t = 0; t < total.size(); ++t)
    std::printf(" %7.1f %7.1f", total[t],
                f.stages.at("cpu_seconds")[t].get<double>() / steps * 1e6);
  std::printf("\n");
}

/// Runs `body` in a child process and returns what it wrote to the pipe as JSON.
template <class Body>
Figures in_child(const std::string& name, Body body) {
  std::fflush(stdout);
  std::fflush(stderr);
  int fd[2];
  if (pipe(fd) != 0) throw std::runtime_error("pipe failed");
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    close(fd[0]);
    Figures f;
    try {
      f = body();
    } catch (const std::exception& e) {
      f.name = name;
      f.ok = false;
      f.error = e.what();
    }
    const std::string s = to_json(f).dump();
    std::size_t off = 0;
    while (off < s.size()) {
      const ssize_t k = write(fd[1], s.data() + off, s.size() - off);
      if (k <= 0) break;
      off += static_cast<std::size_t>(k);
    }
    close(fd[1]);
    std::fflush(stderr);
    _exit(0);
  }
  close(fd[1]);
  std::string s;
  char buf[4096];
  for (ssize_t k; (k = read(fd[0], buf, sizeof buf)) > 0;)
    s.append(buf, static_cast<std::size_t>(k));
  close(fd[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  if (s.empty()) {
    Figures f;
    f.name = name;
    f.ok = false;
    f.error = "the case's process died (status " + std::to_string(status) + ")";
    return f;
  }
  return from_json(nlohmann::json::parse(s));
}

// ---- (e) LIGGGHTS ------------------------------------------------------------------------------

std::optional<std::filesystem::path> find_in_path(const std::string& exe) {
  if (exe.find('/') != std::string::npos) {
    if (access(exe.c_str(), X_OK) == 0) return std::filesystem::path(exe);
    return std::nullopt;
  }
  const char* path = std::getenv("PATH");
  std::stringstream ss(path ? path : "");
  std::string dir;
  while (std::getline(ss, dir, ':')) {
    const std::filesystem::path p = std::filesystem::path(dir) / exe;
    if (access(p.c_str(), X_OK) == 0) return p;
  }
  return std::nullopt;
}

/// LIGGGHTS' data file of the case's start: the same jittered lattice seedsim builds.
double write_liggghts_data(const SettleCase& c, const std::filesystem::path& file) {
  World w(settle_config(c, ContactMode::dem));
  build_settle_case(w, c);
  double z_top = 0.0;
  std::ofstream out(file);
  out.precision(17);
  out << "settle-N start, seedsim bench, lattice seed " << c.seed << "\n\n"
      << w.body_count() << " atoms\n1 atom types\n\n0 0.05 xlo xhi\n0 0.05 ylo yhi\n";
  for (std::size_t b = 0; b < w.body_count(); ++b)
    z_top = std::max(z_top, w.position(static_cast<int>(b)).z() + 2e-3);
  out << "0 " << z_top << " zlo zhi\n\nAtoms\n\n";
  for (std::size_t b = 0; b < w.body_count(); ++b) {
    const Vec3& x = w.position(static_cast<int>(b));
    const double r = w.sphere_radius(w.first_sphere(static_cast<int>(b)));
    const double density = w.mass(static_cast<int>(b)) / (4.0 / 3.0 * M_PI * r * r * r);
    out << b + 1 << " 1 " << 2 * r << " " << density << " " << x.x() << " " << x.y() << " " << x.z()
        << "\n";
  }
  return z_top;
}

Figures run_liggghts(const std::filesystem::path& exe, const std::filesystem::path& script,
                     const SettleCase& c, long steps, const std::filesystem::path& dir) {
  Figures f;
  f.name = "(e) LIGGGHTS 3.8, 1 process";
  f.steps = steps;
  f.spheres = static_cast<std::size_t>(484 * c.layers);
  std::filesystem::create_directories(dir);
  const std::string tag = std::to_string(c.layers) + "_" + std::to_string(c.seed) + "_mur" +
                          std::to_string(c.rolling_friction);
  const std::filesystem::path data = dir / ("settle_" + tag + ".data");
  const std::filesystem::path log = dir / ("settle_" + tag + ".log");
  const double z_top = write_liggghts_data(c, data);
  // The box is open at the top for the physics; LIGGGHTS needs a finite box, so it reaches
  // well above the start (spheres only fall).
  const std::string zhi = std::to_string(2.0 * z_top + 0.01);
  const std::string steps_s = std::to_string(steps);
  std::vector<std::string> args{
      exe.string(), "-in",  script.string(), "-var", "data", data.string(), "-var",    "steps",
      steps_s,      "-var", "zhi",           zhi,    "-log", log.string(),  "-screen", "none"};
  args.insert(args.end() - 4, {"-var", "rolling", std::to_string(c.rolling_friction)});
  std::fflush(stdout);
  std::fflush(stderr);
  std::fprintf(stderr, "  %-30s running\n", f.name.c_str());
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    chdir(dir.c_str());
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  int status = 0;
  rusage u{};
  wait4(pid, &status, 0, &u);
  f.peak_rss_mb = static_cast<double>(u.ru_maxrss) / 1024.0;
  // Its whole process, set-up included (LIGGGHTS' own loop time excludes it).
  f.cpu_seconds = static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
                  1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
  std::ifstream in(log);
  std::string line, last_thermo;
  bool in_thermo = false, timed = false;
  const std::regex loop(R"(Loop time of ([0-9.eE+-]+) on \d+ procs for (\d+) steps with (\d+))");
  while (std::getline(in, line)) {
    std::smatch m;
    if (line.find("Step") != std::string::npos && line.find("Atoms") != std::string::npos) {
      in_thermo = true;
      continue;
    }
    if (std::regex_search(line, m, loop)) {
      f.seconds = std::stod(m[1]);
      f.steps = std::stol(m[2]);
      in_thermo = false;
      timed = true;
      continue;
    }
    if (in_thermo) last_thermo = line;
  }
  if (!timed || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    f.ok = false;
    f.error = "LIGGGHTS failed (exit status " + std::to_string(status) + "), see " + log.string();
    return f;
  }
  // thermo_style custom step atoms c_ke c_erot c_zm f_cavg (settle.in)
  std::istringstream th(last_thermo);
  long step = 0, atoms = 0;
  double ke = 0, erot = 0, zm = 0, cn = 0;
  th >> step >> atoms >> ke >> erot >> zm >> cn;
  if (static_cast<std::size_t>(atoms) != f.spheres) {
    f.error = "LIGGGHTS lost " + std::to_string(static_cast<long>(f.spheres) - atoms) + " atoms";
  }
  f.kinetic_energy = ke + erot;
  f.mean_height = zm;
  f.coordination = cn;
  f.contacts_per_sphere = 0.0;  // wall contacts are not counted by the script
  return f;
}

}  // namespace

int main(int argc, char** argv) {
#ifdef _OPENMP
  // GNU OpenMP's threads spin at every barrier before they sleep. On a machine shared with other
  // processes a spinning thread holds the core its partner needs, and the 2-thread case ran 20
  // to 40 times slower than one thread (measured on settle-1k with the load average at 5; with
  // passive waiting it ran at 0.8 to 1.2 times). The policy is read when libgomp loads, so
  // bench sets it and runs itself again, unless the caller chose one (or a spin count, which
  // libgomp reads only when no policy is set).
  if (!std::getenv("OMP_WAIT_POLICY") && !std::getenv("GOMP_SPINCOUNT")) {
    setenv("OMP_WAIT_POLICY", "passive", 1);
    execv("/proc/self/exe", argv);
  }
#endif
  CLI::App app{
      "bench: the settle-N case of benchmark.md, in one run: (a) the naive use of Bullet (its "
      "narrowphase and manifolds every step, our laws at the contacts they find), (a') "
      "Bullet's broadphase every step with seedsim's exact sphere geometry, "
      "(b) the neighbour-list (skin) path on one thread, (c) the skin path on all cores, "
      "(d) Bullet's default contacts, with Hertz-Mindlin, the skin path with EEPA, and (e) "
      "LIGGGHTS when it is installed. Prints sphere-steps per second with ratios against the "
      "first case, contacts per sphere, Bullet queries, cost per sphere-step and per contact, "
      "peak memory per case, final kinetic energy and mean height."};
  std::vector<int> layer_list{2};
  long steps = 20000, per_step_steps = 0, bullet_steps = 0;
  std::string json_path, liggghts_exe = "liggghts";
  std::string liggghts_script = std::string(SEEDSIM_BENCH_DIR) + "/liggghts/settle.in";
  std::string work_dir = (std::filesystem::temp_directory_path() / "seedsim_bench").string();
  bool skip_bullet = false, skip_per_step = false, skip_liggghts = false, skip_threads = false;
  bool eepa = true, stages = false, whole_rebuilds = false, leaf_moves = false;
  bool fastest_sphere = false;
  double skin = 0.4;
  double rolling_friction = SettleCase{}.rolling_friction;
  std::string rolling_model = "constant_torque";
  std::vector<std::uint64_t> seeds{SettleCase{}.seed};
  app.add_option("--layers", layer_list,
                 "lattice layers, one or more: 2 = settle-1k, 22 = settle-10k, 103 = settle-50k")
      ->check(CLI::Range(1, 200))
      ->delimiter(',');
  app.add_option("--steps", steps, "time steps of 1e-5 s (benchmark: 20000)")
      ->check(CLI::PositiveNumber);
  app.add_option("--per-step-steps", per_step_steps,
                 "steps of the per-step paths (a) and (a') when fewer than --steps (0: --steps)");
  app.add_option("--bullet-steps", bullet_steps,
                 "steps of Bullet's default contacts (d) when fewer than --steps (0: --steps); "
                 "its rate is then that of the first steps, while the spheres fall");
  app.add_option("--skin", skin, "neighbour-list skin as a fraction of the sphere radius")
      ->check(CLI::PositiveNumber);
  app.add_option("--seeds", seeds, "lattice jitter seeds, one or more (cross-check scatter)")
      ->delimiter(',');
  app.add_option("--rolling-friction", rolling_friction,
                 "rolling friction coefficient of every contact (benchmark.md: 0.05)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--rolling-model", rolling_model,
                 "rolling model of every contact: constant_torque (EDEM, each body's own omega; "
                 "benchmark.md), relative_cdt (LIGGGHTS' cdt, the relative omega), epsd, none")
      ->check(CLI::IsMember({"constant_torque", "relative_cdt", "epsd", "none"}));
  app.add_option("--json", json_path, "also write the figures to this JSON file");
  app.add_option("--liggghts", liggghts_exe, "LIGGGHTS executable (name in PATH or a path)");
  app.add_option("--liggghts-script", liggghts_script, "LIGGGHTS input script of the case");
  app.add_option("--work-dir", work_dir, "where LIGGGHTS' data files and logs go");
  app.add_flag("--no-bullet", skip_bullet, "skip Bullet's default contacts (d)");
  app.add_flag("--no-per-step", skip_per_step, "skip the per-step Bullet paths (a) and (a')");
  app.add_flag("--no-threads", skip_threads, "skip the skin path on all cores (c)");
  app.add_flag("--no-liggghts", skip_liggghts, "skip LIGGGHTS (e) even when installed");
  app.add_flag("--eepa,!--no-eepa", eepa,
               "also run EEPA (plasticity 0.5, surface energy 0.5 J/m^2) on the skin path");
  app.add_flag("--whole-rebuilds", whole_rebuilds,
               "also run (b0): the skin path rebuilding the whole list every time (no partial "
               "rebuild), the baseline of the partial rebuild in the same run");
  app.add_flag("--leaf-moves", leaf_moves,
               "also run (b1): the skin path with each whole rebuild moving every leaf of Bullet's "
               "AABB tree that left its volume, as btDbvtBroadphase does, instead of refitting the "
               "tree (WorldConfig::tree_refit), the baseline of the refit in the same run");
  app.add_flag("--fastest-sphere", fastest_sphere,
               "also run (b2): the skin path asking Bullet again once any sphere has moved half "
               "the skin, without the drift criterion (WorldConfig::drift_staleness), the "
               "baseline of that criterion in the same run");
  app.add_flag("--stages", stages,
               "time each stage of the step on each thread and print the microseconds per step "
               "(costs a clock read per stage)");
  CLI11_PARSE(app, argc, argv);
  if (per_step_steps <= 0) per_step_steps = steps;
  if (bullet_steps <= 0) bullet_steps = steps;

  int cores = 1;
#ifdef _OPENMP
  cores = omp_get_num_procs();
  if (const char* env = std::getenv("OMP_NUM_THREADS")) cores = std::max(1, std::atoi(env));
#endif
  std::optional<std::filesystem::path> liggghts;
  if (!skip_liggghts) liggghts = find_in_path(liggghts_exe);
  if (!skip_liggghts && !liggghts) {
    std::printf("(e) LIGGGHTS: '%s' not found, case skipped (apt-get install liggghts)\n",
                liggghts_exe.c_str());
  }
  const char* wait_policy = std::getenv("OMP_WAIT_POLICY");
  const char* spin = std::getenv("GOMP_SPINCOUNT");
  std::printf("cores %d, OMP_WAIT_POLICY=%s, GOMP_SPINCOUNT=%s\n", cores,
              wait_policy ? wait_policy : "(unset)", spin ? spin : "(unset)");
  nlohmann::json j;
  j["omp_wait_policy"] = wait_policy ? wait_policy : "";
  j["lattice_seeds"] = seeds;
  j["cores"] = cores;
  for (int layers : layer_list) {
    for (std::uint64_t seed : seeds) {
      SettleCase c;
      c.layers = layers;
      c.seed = seed;
      c.rolling_friction = rolling_friction;
      c.rolling = rolling_model == "relative_cdt" ? law::RollingModel::relative_cdt
                  : rolling_model == "epsd"       ? law::RollingModel::epsd
                  : rolling_model == "none"       ? law::RollingModel::none
                                                  : law::RollingModel::constant_torque;
      std::printf(
          "\nsettle-N: %d layers (%d spheres), %ld steps of %.1e s, lattice seed %llu, rolling "
          "friction %g (%s)\n",
          layers, 484 * layers, steps, c.dt, static_cast<unsigned long long>(c.seed),
          c.rolling_friction, law::to_string(c.rolling));
      std::vector<Figures> all;
      auto dem = [&](ContactMode mode, long n, const std::string& name, double sk, int threads,
                     const SettleCase& sc, const Path& path = {}) {
        all.push_back(
            in_child(name, [&] { return run_case(sc, mode, n, name, sk, threads, stages, path); }));
      };
      if (!skip_per_step) {
        dem(ContactMode::dem, per_step_steps, "(a) naive: Bullet narrowphase", 0.0, 1, c,
            {.bullet_narrowphase = true});
        dem(ContactMode::dem, per_step_steps, "(a') per-step broadphase", 0.0, 1, c);
      }
      if (whole_rebuilds)
        dem(ContactMode::dem, steps, "(b0) skin path, whole rebuilds", skin, 1, c,
            {.partial_rebuild = false});
      if (leaf_moves)
        dem(ContactMode::dem, steps, "(b1) skin path, leaves moved", skin, 1, c,
            {.tree_refit = false});
      if (fastest_sphere)
        dem(ContactMode::dem, steps, "(b2) skin path, fastest sphere", skin, 1, c,
            {.drift_staleness = false});
      dem(ContactMode::dem, steps, "(b) skin path, 1 thread", skin, 1, c);
      if (cores > 1 && !skip_threads) {
        dem(ContactMode::dem, steps, "(c) skin path, " + std::to_string(cores) + " threads", skin,
            cores, c);
      }
      if (!skip_bullet) {
        dem(ContactMode::bullet, bullet_steps, "(d) Bullet default contacts", 0.0, 1, c);
      }
      if (eepa) {
        SettleCase e = c;
        e.normal = law::NormalModel::eepa;
        dem(ContactMode::dem, steps, "EEPA, skin path, 1 thread", skin, 1, e);
      }
      if (liggghts) all.push_back(run_liggghts(*liggghts, liggghts_script, c, steps, work_dir));

      std::printf("%-30s %8s %8s %8s %10s %6s %7s %6s %8s %7s %9s %9s %10s %8s %7s %6s\n", "case",
                  "steps", "seconds", "cpu s", "sph-step/s", "ratio", "cont/sph", "coord",
                  "queries", "partial", "ns/sph-st", "ns/contact", "KE (J)", "z (mm)", "MB",
                  "B/sph");
      const double base = all.empty() ? 1.0 : all[0].sphere_steps_per_second();
      for (const Figures& f : all) {
        if (!f.ok) {
          std::printf("%-30s failed: %s\n", f.name.c_str(), f.error.c_str());
          j["cases"].push_back(to_json(f));
          continue;
        }
        const double sps = f.sphere_steps_per_second();
        const double ns_contact =
            f.contact_evaluations > 0 ? 1e9 * f.seconds / f.contact_evaluations : 0.0;
        const double bytes_per_sphere = f.growth_mb * 1048576.0 / static_cast<double>(f.spheres);
        std::printf(
            "%-30s %8ld %8.2f %8.2f %10.4g %6.2f %7.3f %6.3f %8lld %7lld %9.1f %9.1f %10.3e "
            "%8.4f %7.1f %6.0f\n",
            f.name.c_str(), f.steps, f.seconds, f.cpu_seconds, sps, sps / base,
            f.contacts_per_sphere, f.coordination, f.bullet_queries, f.partial_queries, 1e9 / sps,
            ns_contact, f.kinetic_energy, f.mean_height * 1e3, f.peak_rss_mb, bytes_per_sphere);
        if (!f.error.empty()) std::printf("%-30s note: %s\n", "", f.error.c_str());
        if (f.tree_builds > 1)  // the first is the world's own
          std::printf("%-30s note: Bullet's AABB tree built anew %lld times after the first\n", "",
                      f.tree_builds - 1);
        nlohmann::json jc = to_json(f);
        jc["layers"] = layers;
        jc["seed"] = seed;
        jc["rolling_friction"] = c.rolling_friction;
        jc["rolling_model"] = law::to_string(c.rolling);
        jc["sphere_steps_per_second"] = sps;
        jc["sphere_steps_per_cpu_second"] =
            f.cpu_seconds > 0
                ? static_cast<double>(f.spheres) * static_cast<double>(f.steps) / f.cpu_seconds
                : 0.0;
        jc["ratio_to_first"] = sps / base;
        jc["ns_per_sphere_step"] = 1e9 / sps;
        jc["ns_per_contact_evaluation"] = ns_contact;
        jc["bytes_per_sphere"] = bytes_per_sphere;
        j["cases"].push_back(jc);
      }
      for (const Figures& f : all) print_stages(f);
    }
  }
  std::printf(
      "\ncont/sph: contacts per sphere (walls included), coord: sphere-sphere contacts per "
      "sphere, both over the last 1000 steps; queries: list rebuilds (Bullet asked), of which "
      "partial: for the bodies that moved alone; MB: the case's peak resident memory; B/sph: "
      "its growth over the process before the world was built, per sphere\n");
  if (!json_path.empty()) std::ofstream(json_path) << j.dump(2) << "\n";
  return 0;
}
