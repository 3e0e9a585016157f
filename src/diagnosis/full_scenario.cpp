#include "diagnosis/full_scenario.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "io/csv.h"

namespace seedsim::diag {

namespace {

std::string shell_quoted(const std::string& s) {
  std::string q = "'";
  for (char ch : s) q += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
  return q + "'";
}

const char* executable_of(Kind k) {
  switch (k) {
    case Kind::compression:
      return "compression/compression";
    case Kind::drop:
      return "drop/drop";
    case Kind::slide:
      return "slide/slide";
    case Kind::repose:
      break;
  }
  throw std::invalid_argument("no full scenario for repose recordings here");
}

std::string tail_of(const std::filesystem::path& log, std::size_t lines) {
  std::ifstream in(log);
  std::vector<std::string> all;
  for (std::string l; std::getline(in, l);) all.push_back(l);
  std::string out;
  for (std::size_t i = all.size() > lines ? all.size() - lines : 0; i < all.size(); ++i)
    out += "\n  " + all[i];
  return out;
}

std::string set_number(const std::string& key, double v) {
  return key + "=" + io::format_double(v);
}

}  // namespace

std::vector<RecordingSet> run_scenarios(const ScenarioRunner& r,
                                        const std::vector<ScenarioRun>& runs,
                                        std::vector<std::string>* failures) {
  std::vector<RecordingSet> out(runs.size());
  std::vector<std::string> errors(runs.size());
  std::atomic<std::size_t> next{0};
  std::mutex progress_lock;
  std::size_t done = 0;
  auto worker = [&] {
    for (std::size_t i = next++; i < runs.size(); i = next++) {
      const ScenarioRun& run = runs[i];
      const std::filesystem::path dir = r.work / run.tag;
      std::filesystem::create_directories(dir);
      const std::filesystem::path exe = r.bin_dir / executable_of(run.kind);
      std::string cmd = shell_quoted(exe.string()) + " --preset " + shell_quoted(r.preset) +
                        " --params " + shell_quoted(r.params) + " --out " +
                        shell_quoted(dir.string()) + " --quiet";
      if (!r.cache_dir.empty()) cmd += " --cache-dir " + shell_quoted(r.cache_dir.string());
      for (const std::string& s : run.sets) cmd += " --set " + shell_quoted(s);
      const std::filesystem::path log = dir / "log.txt";
      { std::ofstream(dir / "command.txt") << cmd << "\n"; }
      const int status = std::system((cmd + " > " + shell_quoted(log.string()) + " 2>&1").c_str());
      if (status != 0) {
        errors[i] = "full scenario run '" + run.tag + "' failed (status " + std::to_string(status) +
                    "; " + log.string() + "):" + tail_of(log, 6);
      } else {
        try {
          out[i] = read_recording_set(dir / "recording");
        } catch (const std::exception& e) {
          errors[i] = "full scenario run '" + run.tag + "': " + e.what();
        }
      }
      std::lock_guard<std::mutex> g(progress_lock);
      ++done;
      if (r.progress)
        r.progress("full scenario " + run.tag + (errors[i].empty() ? " done" : " FAILED") + " (" +
                   std::to_string(done) + "/" + std::to_string(runs.size()) + ")");
    }
  };
  if (!std::filesystem::exists(r.bin_dir /
                               executable_of(runs.empty() ? Kind::compression : runs.front().kind)))
    throw std::runtime_error("scenario executables not found in " + r.bin_dir.string() +
                             " (build compression, drop and slide, or set SEEDSIM_SCENARIO_BIN)");
  std::vector<std::thread> pool;
  const int n = std::max(1, std::min<int>(r.jobs, static_cast<int>(runs.size())));
  for (int k = 0; k < n; ++k) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  if (failures) {
    *failures = errors;
    return out;
  }
  for (const std::string& e : errors)
    if (!e.empty()) throw std::runtime_error(e);
  return out;
}

std::vector<std::string> scenario_overrides(const ModelParams& p) {
  return {set_number("seed_soil.surface_energy", p.surface_energy),
          set_number("seed_soil.plasticity_ratio", p.plasticity_ratio),
          set_number("seed_soil.restitution", p.restitution),
          set_number("seed_soil.static_friction", p.static_friction),
          set_number("seed_soil.rolling_friction", p.rolling_friction),
          set_number("seed_soil.tangential_multiplier", p.tangential_multiplier)};
}

std::vector<std::string> without_counterpart(const ModelParams& p) {
  std::vector<std::string> v;
  if (p.viscous_time != 0) v.push_back("viscous_time");
  if (p.drag_area != 0) v.push_back("drag_area");
  return v;
}

std::filesystem::path default_scenario_bin() {
  if (const char* e = std::getenv("SEEDSIM_SCENARIO_BIN"); e && *e) return e;
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) return "build/scenarios";
  // <build>/src/diagnosis/<exe> or <build>/tests/diagnosis/<exe>
  return self.parent_path().parent_path().parent_path() / "scenarios";
}

std::vector<ScenarioRun> condition_runs(const FeatureSet& fs, const ModelParams& p,
                                        const std::string& tag) {
  std::vector<ScenarioRun> runs;
  const std::vector<std::string> params = scenario_overrides(p);
  for (std::size_t i = 0; i < fs.conditions.size(); ++i) {
    const Condition& c = fs.conditions[i];
    const Recording& r = *c.fit.front();
    ScenarioRun run;
    run.kind = c.kind;
    run.tag = tag + "_" + std::to_string(i + 1) + "_" + to_string(c.kind);
    run.sets = params;
    if (c.kind == Kind::compression) {
      const double rate = r.time.size() > 1 ? static_cast<double>(r.time.size() - 1) /
                                                  (r.time.back() - r.time.front())
                                            : 1000.0;
      run.sets.push_back(set_number("compression.max_depth_mm", r.max_depth_mm));
      run.sets.push_back(set_number("compression.probe_speed_mm_s", r.probe_speed_mm_s));
      run.sets.push_back(set_number("compression.sample_rate_hz", std::round(rate)));
    } else if (c.kind == Kind::drop) {
      run.sets.push_back(set_number("drop.height_mm", r.drop_height_mm));
      run.sets.push_back(set_number("drop.duration_s", r.time.back()));
      run.sets.push_back(set_number("drop.frame_rate_hz", r.frame_rate_hz));
    } else if (c.kind == Kind::slide) {
      run.sets.push_back(set_number("slide.tilt_rate_deg_s", r.tilt_rate_deg_s));
    } else {
      continue;
    }
    runs.push_back(std::move(run));
  }
  return runs;
}

}  // namespace seedsim::diag

namespace seedsim::diag {

FullSide full_side(const FeatureSet& fs, const std::vector<double>& sim,
                   const std::vector<double>& reduced) {
  FullSide s;
  s.sim = sim;
  for (Kind k : {Kind::compression, Kind::drop, Kind::slide}) {
    FullKindFit kf;
    kf.kind = k;
    bool any = false;
    for (std::size_t i = 0; i < fs.features.size(); ++i) {
      const Feature& f = fs.features[i];
      if (f.kind != k) continue;
      any = true;
      if (!std::isfinite(sim[i])) {
        ++kf.n_missing;
        continue;
      }
      const double zf = (f.observed - sim[i]) / f.sigma;
      kf.chi2_fit += zf * zf;
      ++kf.n_fit;
      const double zr = (f.observed - reduced[i]) / f.sigma;
      kf.chi2_reduced_fit += std::isfinite(zr) ? zr * zr : 0.0;
      const double zd = (sim[i] - reduced[i]) / f.sigma;
      kf.chi2_full_vs_reduced += std::isfinite(zd) ? zd * zd : 0.0;
      if (f.n_holdout > 0) {
        const double zh = (f.observed_holdout - sim[i]) / f.sigma_holdout;
        kf.chi2_holdout += zh * zh;
        ++kf.n_holdout;
        const double zrh = (f.observed_holdout - reduced[i]) / f.sigma_holdout;
        kf.chi2_reduced_holdout += std::isfinite(zrh) ? zrh * zrh : 0.0;
      }
    }
    if (!any) continue;
    s.chi2_fit += kf.chi2_fit;
    s.chi2_holdout += kf.chi2_holdout;
    s.n_fit += kf.n_fit;
    s.n_holdout += kf.n_holdout;
    s.kinds.push_back(kf);
  }
  return s;
}

void check_with_full_scenarios(Diagnosis& d, const ScenarioRunner& r, const FeatureSet* original,
                               const std::vector<double>* delta) {
  const FeatureSet& compare = original ? *original : d.features;
  const auto t0 = std::chrono::steady_clock::now();
  FullCheck& c = d.full;
  c = FullCheck{};
  c.preset = r.preset;
  c.params = r.params;
  const Fit& base = d.rounds.front().base;
  const Fit& fin = d.final_fit;
  std::vector<ScenarioRun> runs = condition_runs(d.features, base.model.params, "baseline");
  const std::size_t n_base = runs.size();
  // Nothing accepted: the final model is the baseline, whose runs serve both sides.
  if (!d.accepted.empty())
    for (ScenarioRun& x : condition_runs(d.features, fin.model.params, "final"))
      runs.push_back(std::move(x));
  std::vector<std::string> failed;
  const std::vector<RecordingSet> sims = run_scenarios(r, runs, &failed);
  c.runs = static_cast<int>(runs.size());
  for (const std::string& f : failed)
    if (!f.empty()) {
      std::string head = f.substr(0, f.find('\n'));
      if (!head.empty() && head.back() == ':') head.pop_back();
      c.notes.push_back(head + "; its features are missing");
    }
  auto side = [&](std::size_t first, const Fit& f, FullSide& out) {
    std::vector<const Recording*> per;
    for (std::size_t i = 0; i < n_base; ++i) {
      const RecordingSet& s = sims[first + i];
      per.push_back(s.recordings.empty() ? nullptr : &s.recordings.front());
    }
    std::vector<double> reduced = f.sim;
    if (delta)
      for (std::size_t i = 0; i < reduced.size() && i < delta->size(); ++i)
        reduced[i] += (*delta)[i];
    out = full_side(compare, features_from_recordings(d.features, per), reduced);
    out.overrides = scenario_overrides(f.model.params);
    for (const FullKindFit& k : out.kinds)
      if (k.n_missing > 0)
        c.notes.push_back(std::to_string(k.n_missing) + " " + to_string(k.kind) +
                          " feature(s) not produced by the full scenario (" +
                          (&out == &c.baseline ? "baseline" : "final") + ")");
  };
  side(0, base, c.baseline);
  side(d.accepted.empty() ? 0 : n_base, fin, c.final_side);
  for (const std::string& p : without_counterpart(fin.model.params))
    c.notes.push_back(p + " has no full-scenario counterpart and is left out of the runs");
  c.notes.push_back(
      "effective_modulus (reduced model) has no counterpart: the scenarios keep the moduli of "
      "parameter set " +
      r.params);
  c.fit_improved = c.final_side.chi2_fit < c.baseline.chi2_fit;
  c.holdout_improved =
      c.final_side.n_holdout == 0 || c.final_side.chi2_holdout < c.baseline.chi2_holdout;
  auto f3 = [](double v) { return io::format_double(std::round(v * 10) / 10); };
  c.sentence = std::string("full scenarios (") + r.preset + ", " + r.params + "): chi2 fitted " +
               f3(c.baseline.chi2_fit) + " -> " + f3(c.final_side.chi2_fit) + " (" +
               std::to_string(c.final_side.n_fit) + " features), held-out " +
               f3(c.baseline.chi2_holdout) + " -> " + f3(c.final_side.chi2_holdout) + " (" +
               std::to_string(c.final_side.n_holdout) + "): " +
               (d.accepted.empty()
                    ? (c.fit_improved ? "the diagnosis changed nothing, yet the full fit moved"
                                      : "nothing to confirm")
                    : (c.fit_improved && c.holdout_improved ? "the fit improves (confirmed)"
                                                            : "the fit does NOT improve (not "
                                                              "confirmed)"));
  c.done = true;
  c.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

bool faithful(const FullKindFit& k) {
  const double n = std::max(k.n_fit, 1);
  return k.chi2_full_vs_reduced < n + 3.0 * std::sqrt(2.0 * n);
}

FeatureSet corrected_for_full_scenarios(const Diagnosis& d, std::vector<double>* delta) {
  if (!d.full.done) throw std::logic_error("corrected_for_full_scenarios: no full check");
  FeatureSet fs = d.features;
  const std::vector<double>& full = d.full.baseline.sim;
  const std::vector<double>& red = d.rounds.front().base.sim;
  std::vector<double> dl(fs.features.size(), 0.0);
  for (std::size_t i = 0; i < fs.features.size(); ++i) {
    Feature& f = fs.features[i];
    if (!std::isfinite(full[i]) || !std::isfinite(red[i])) continue;
    dl[i] = full[i] - red[i];
    f.observed -= dl[i];
    f.observed_holdout -= dl[i];
    f.sigma = std::hypot(f.sigma, f.sigma_single);
    if (f.n_holdout > 0) f.sigma_holdout = std::hypot(f.sigma_holdout, f.sigma_single);
    f.sigma_single = std::hypot(f.sigma_single, f.sigma_single);
  }
  fs.notes.push_back(
      "features corrected for the reduced model's discrepancy from the full scenarios at the "
      "baseline fit (observed - (full - reduced)); sigmas include one replicate's scatter");
  if (delta) *delta = dl;
  return fs;
}

}  // namespace seedsim::diag
