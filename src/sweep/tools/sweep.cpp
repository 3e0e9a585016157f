// sweep: run a scenario at every point of a design file, with replicates, on local cores or
// under mpirun, results in one HDF5 file that a rerun of the same command resumes.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <thread>

#include "calibration/design_csv.h"
#include "sweep/mpi.h"
#include "sweep/runner.h"
#include "sweep/scenarios.h"

using namespace seedsim;

namespace {

int show(const std::filesystem::path& file) {
  const sweep::SweepFile f = sweep::SweepFile::read(file);
  const auto names = f.response_names();
  std::printf("%s: scenario %s, preset %s, %zu points x %zu replicates, %zu done, %zu failed\n",
              file.c_str(), f.spec().scenario.name.c_str(), f.spec().scenario.preset.c_str(),
              static_cast<std::size_t>(f.spec().points.rows()), f.spec().replicates,
              f.count(sweep::Status::done), f.count(sweep::Status::failed));
  for (std::size_t i = 0; i < f.results().size(); ++i) {
    const auto& r = f.results()[i];
    std::printf("run %zu point %zu rep %zu: %s", i, f.spec().point_of(i), f.spec().replicate_of(i),
                r.status == sweep::Status::done     ? "done"
                : r.status == sweep::Status::failed ? "FAILED"
                                                    : "pending");
    if (r.status == sweep::Status::failed) std::printf(" (%s)", r.error.c_str());
    std::printf("\n");
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    sweep::MpiSession mpi(argc, argv);
    if (mpi.is_worker()) return mpi.serve();
    CLI::App app{
        "sweep - run a scenario at every point of a design file (factor names are config keys,\n"
        "e.g. seed_soil.static_friction), with replicates by seed, in parallel child processes\n"
        "(-j) and across MPI ranks (mpirun -np N sweep ...). Results go to one HDF5 file as each\n"
        "run finishes; the same command resumes a killed sweep and recomputes nothing."};
    std::string design, scenario_name, exe, preset = "ci", params, contacts, seed_key = "auto", out,
                                            work, cache_dir, show_file;
    std::vector<std::string> sets, compare, ignore{"wall_time_s"};
    std::size_t replicates = 1, jobs = 0;
    std::int64_t seed = 1;
    int threads = 1;
    bool keep = false, retry = false, quiet = false;
    app.add_option("-d,--design", design, "design CSV (doe's format)");
    app.add_option("-s,--scenario", scenario_name,
                   "repose | slide | drop | compression | settle | identity | an executable");
    app.add_option("--exe", exe, "the scenario's executable (default: this build's)");
    app.add_option("--preset", preset, "the scenario's --preset")->capture_default_str();
    app.add_option("--params", params, "the scenario's --params");
    app.add_option("--contacts", contacts, "the scenario's --contacts");
    app.add_option("--set", sets, "fixed override of every run, key=value");
    app.add_option("-r,--replicates", replicates, "runs per design point (distinct seeds)")
        ->capture_default_str()
        ->check(CLI::PositiveNumber);
    app.add_option("--seed", seed, "seed of run 0; run i gets seed + i")->capture_default_str();
    app.add_option("--seed-key", seed_key,
                   "config key taking the run's seed (auto: repose.fill_seed for repose, "
                   "identity.seed for identity, none otherwise; 'none' for none)")
        ->capture_default_str();
    app.add_option("-o,--out", out, "the sweep's HDF5 file");
    app.add_option("--work", work, "run directories (default <out>.runs)");
    app.add_option("--cache-dir", cache_dir, "the scenarios' --cache-dir");
    app.add_option("-j,--jobs", jobs,
                   "parallel runs on this machine (default: all cores; 1 per rank under mpirun)");
    app.add_option("--threads", threads, "OpenMP threads per run")->capture_default_str();
    app.add_flag("--keep-runs", keep, "keep every run's directory (trajectories, figures)");
    app.add_flag("--retry-failed", retry, "run the failed runs of a resumed sweep again");
    app.add_flag("-q,--quiet", quiet, "no progress line");
    app.add_option("--show", show_file, "print the runs of a sweep file and exit");
    app.add_option("--compare", compare, "compare the results of two sweep files and exit")
        ->expected(2);
    app.add_option("--ignore", ignore, "responses --compare leaves out")->capture_default_str();
    CLI11_PARSE(app, argc, argv);

    if (!show_file.empty()) return show(show_file);
    if (!compare.empty()) {
      const auto diff = sweep::compare_results(sweep::SweepFile::read(compare[0]),
                                               sweep::SweepFile::read(compare[1]), ignore);
      for (const auto& d : diff) std::printf("%s\n", d.c_str());
      std::printf("%s\n", diff.empty() ? "same results" : "results differ");
      return diff.empty() ? 0 : 1;
    }
    if (design.empty() || scenario_name.empty() || out.empty())
      throw std::invalid_argument("--design, --scenario and --out are required (see --help)");
    const calibration::Design d = calibration::read_design_csv(design);
    sweep::SweepSpec spec;
    spec.scenario.name = scenario_name;
    spec.scenario.exe =
        exe.empty() ? sweep::scenario_executable(scenario_name) : std::filesystem::path(exe);
    spec.scenario.preset = preset;
    spec.scenario.params = params;
    spec.scenario.contacts = contacts;
    spec.scenario.sets = sets;
    spec.scenario.cache_dir = cache_dir;
    spec.scenario.seed_key = seed_key == "auto"   ? sweep::default_seed_key(scenario_name)
                             : seed_key == "none" ? std::string()
                                                  : seed_key;
    spec.replicates = replicates;
    spec.base_seed = seed;
    spec.label = d.kind() + " from " + design;
    const auto real = d.real_factors();
    const Eigen::MatrixXd actual = d.actual();
    spec.points.resize(actual.rows(), static_cast<Eigen::Index>(real.size()));
    for (std::size_t j = 0; j < real.size(); ++j) {
      spec.factor_keys.push_back(d.factors()[real[j]].name);
      spec.points.col(static_cast<Eigen::Index>(j)) =
          actual.col(static_cast<Eigen::Index>(real[j]));
    }
    sweep::SweepFile file = sweep::SweepFile::open(out, spec);
    sweep::RunOptions o;
    o.work_dir = work.empty() ? std::filesystem::path(out + ".runs") : std::filesystem::path(work);
    o.keep_run_dirs = keep;
    o.retry_failed = retry;
    o.progress = !quiet;
    o.threads_per_run = threads;
    o.label = "sweep " + scenario_name;
    const std::size_t local =
        jobs > 0 ? jobs : (mpi.active() ? 1 : std::max(1u, std::thread::hardware_concurrency()));
    auto exec = mpi.executor(local);
    const sweep::RunStats st = sweep::run_sweep(file, *exec, o);
    std::printf(
        "%s: %zu runs: %zu done before, %zu run now (%zu done, %zu failed); %zu failed in all\n",
        out.c_str(), st.total, st.done_before, st.started, st.done, st.failed,
        file.count(sweep::Status::failed));
    return file.count(sweep::Status::failed) > 0 ? 3 : 0;
  } catch (const sweep::Interrupted& e) {
    std::fprintf(stderr, "sweep: %s\n", e.what());
    return 130;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sweep: %s\n", e.what());
    return 1;
  }
}
