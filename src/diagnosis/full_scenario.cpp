#include "diagnosis/full_scenario.h"

#include <unistd.h>

#include <Eigen/Dense>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "diagnosis/mechanisms.h"
#include "diagnosis/stats.h"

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
      return "repose/repose";
  }
  throw std::invalid_argument("unknown recording kind");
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

/// A slide run in which no seed slipped writes no row, only "# trial k: no slip up to X deg"
/// comments; its slip angle is then censored at X (the tilt it held to), so that a parameter
/// set that holds every seed still gives a (lower-bound) value instead of no feature. Pooled
/// with runs whose seeds slipped, a censored run is left out (features_of_runs), as a held
/// seed has no row in a recording (FORMAT.md: "the tilt at which the seed first slides, one
/// row per trial") and in a run of several seeds.
void censor_slide(RecordingSet& set, const std::filesystem::path& dir) {
  for (Recording& rec : set.recordings) {
    if (rec.kind != Kind::slide || !rec.angle_deg.empty()) continue;
    std::ifstream in(dir / rec.file);
    const std::string tag = ": no slip up to ";
    for (std::string l; std::getline(in, l);) {
      const std::size_t at = l.find(tag);
      if (l.rfind('#', 0) != 0 || at == std::string::npos) continue;
      rec.angle_deg.push_back(std::stod(l.substr(at + tag.size())));
      rec.censored = true;
    }
  }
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
      const std::filesystem::path dir = r.work / (run.dir.empty() ? run.tag : run.dir);
      std::filesystem::create_directories(dir);
      if (!run.dir.empty()) std::ofstream(dir / "tag.txt") << run.tag << "\n";
      const std::filesystem::path exe = r.bin_dir / executable_of(run.kind);
      std::string cmd = shell_quoted(exe.string()) + " --preset " + shell_quoted(r.preset) +
                        " --params " + shell_quoted(r.params) + " --out " +
                        shell_quoted(dir.string()) + " --quiet";
      if (!r.cache_dir.empty()) cmd += " --cache-dir " + shell_quoted(r.cache_dir.string());
      for (const std::string& s : run.sets) cmd += " --set " + shell_quoted(s);
      const std::filesystem::path log = dir / "log.txt";
      // A run whose folder holds the same command and a success mark is not run again (the
      // scenarios are deterministic for a given command and build): a repeated diagnosis with the
      // same --work reuses its runs.
      int status = -1;
      {
        std::ifstream prev_cmd(dir / "command.txt"), prev_status(dir / "status.txt");
        std::string pc, ps;
        std::getline(prev_cmd, pc);
        std::getline(prev_status, ps);
        if (pc == cmd && ps == "0" && std::filesystem::exists(dir / "recording")) status = 0;
      }
      if (status != 0) {
        { std::ofstream(dir / "command.txt") << cmd << "\n"; }
        std::filesystem::remove(dir / "status.txt");
        status = std::system((cmd + " > " + shell_quoted(log.string()) + " 2>&1").c_str());
        std::ofstream(dir / "status.txt") << status << "\n";
      }
      bool censored = false;
      if (status != 0) {
        errors[i] = "full scenario run '" + run.tag + "' failed (status " + std::to_string(status) +
                    "; " + log.string() + "):" + tail_of(log, 6);
      } else {
        try {
          out[i] = read_recording_set(dir / "recording");
          censor_slide(out[i], dir / "recording");
        } catch (const std::exception& e) {
          // A single-seed slide run whose seed held writes no data row (the reader refuses an
          // empty slide file, as it should for lab data): censored at the tilt it held to.
          if (run.kind == Kind::slide) {
            RecordingSet cs;
            cs.dir = dir / "recording";
            Recording rec;
            rec.kind = Kind::slide;
            rec.file = "slide.csv";
            cs.recordings.push_back(rec);
            censor_slide(cs, cs.dir);
            if (!cs.recordings.front().angle_deg.empty()) {
              out[i] = std::move(cs);
              censored = true;
            }
          }
          if (!censored) errors[i] = "full scenario run '" + run.tag + "': " + e.what();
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
    throw std::runtime_error(
        "scenario executables not found in " + r.bin_dir.string() +
        " (build compression, drop, slide and repose, or set SEEDSIM_SCENARIO_BIN)");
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
                                        const std::string& tag, int bed) {
  std::vector<ScenarioRun> runs;
  std::vector<std::string> params = scenario_overrides(p);
  if (bed > 0) params.push_back("bed.seed=" + std::to_string(bed));
  const std::string bed_tag = bed > 0 ? "_bed" + std::to_string(bed) : "";
  for (std::size_t i = 0; i < fs.conditions.size(); ++i) {
    const Condition& c = fs.conditions[i];
    const Recording& r = c.template_recording();
    ScenarioRun run;
    run.kind = c.kind;
    run.tag = tag + "_" + std::to_string(i + 1) + "_" + to_string(c.kind) + bed_tag;
    run.sets = params;
    run.condition = static_cast<int>(i);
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
      // one seed per run (see kSlideYawsDeg), in the middle of the uniform plane
      for (std::size_t k = 0; k < std::size(kSlideYawsDeg); ++k) {
        ScenarioRun one = run;
        one.tag += "_" + std::to_string(k + 1);
        one.sets.push_back("slide.spots_x_mm=[0]");
        one.sets.push_back("slide.spots_y_mm=[0]");
        one.sets.push_back("slide.spots_yaw_deg=[" + io::format_double(kSlideYawsDeg[k]) + "]");
        runs.push_back(std::move(one));
      }
      continue;
    } else {
      continue;
    }
    runs.push_back(std::move(run));
  }
  return runs;
}

std::vector<double> features_of_runs(const FeatureSet& fs, const std::vector<ScenarioRun>& runs,
                                     const std::vector<RecordingSet>& sims) {
  if (runs.size() != sims.size())
    throw std::invalid_argument("features_of_runs: one result per run");
  std::vector<Recording> pooled(fs.conditions.size());
  std::vector<char> have(fs.conditions.size(), 0);
  // a slide condition's held seeds' tilts, used only when no seed of the condition slipped
  std::vector<std::vector<double>> held(fs.conditions.size());
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const std::size_t ci = static_cast<std::size_t>(runs[i].condition);
    if (runs[i].condition < 0 || ci >= fs.conditions.size())
      throw std::invalid_argument("features_of_runs: run '" + runs[i].tag + "' has no condition");
    if (sims[i].recordings.empty()) continue;  // a failed run: its trials are missing
    const Recording& r = sims[i].recordings.front();
    if (r.kind == Kind::slide && r.censored) {
      held[ci].insert(held[ci].end(), r.angle_deg.begin(), r.angle_deg.end());
      if (!have[ci]) {
        pooled[ci] = r;
        pooled[ci].angle_deg.clear();
        pooled[ci].censored = false;
        have[ci] = 1;
      }
    } else if (!have[ci]) {
      pooled[ci] = r;
      have[ci] = 1;
    } else if (r.kind == Kind::slide) {
      pooled[ci].angle_deg.insert(pooled[ci].angle_deg.end(), r.angle_deg.begin(),
                                  r.angle_deg.end());
    } else {
      throw std::invalid_argument("features_of_runs: two runs of condition " +
                                  fs.conditions[ci].label);
    }
  }
  std::vector<const Recording*> per;
  for (std::size_t ci = 0; ci < fs.conditions.size(); ++ci) {
    if (have[ci] && pooled[ci].angle_deg.empty() && !held[ci].empty()) {
      pooled[ci].angle_deg = held[ci];  // every seed held: the lower bound
      pooled[ci].censored = true;
    }
    per.push_back(have[ci] ? &pooled[ci] : nullptr);
  }
  return features_from_recordings(fs, per);
}

}  // namespace seedsim::diag

namespace seedsim::diag {

int runs_in_mean(Kind kind, int beds) {
  return kind == Kind::slide ? 1 : std::max(beds, 1);
}

FeatureSet averaged_over_runs(const FeatureSet& fs, int runs, const std::vector<char>* same,
                              int from) {
  if (runs < 1) throw std::invalid_argument("averaged_over_runs: runs must be at least 1");
  if (same && same->size() != fs.features.size())
    throw std::invalid_argument("averaged_over_runs: one flag per feature");
  FeatureSet out = fs;
  for (std::size_t i = 0; i < out.features.size(); ++i) {
    Feature& f = out.features[i];
    const bool one = same && (*same)[i];
    const int a = runs_in_mean(f.kind, from), b = one ? a : runs;
    // of the run's variance, the part averaged away (negative: added back)
    const double keep = 1.0 / a - 1.0 / b;
    const double s2 = f.sigma_single * f.sigma_single;
    f.sigma = std::sqrt(std::max(f.sigma * f.sigma - keep * s2, 0.0));
    if (f.n_holdout > 0)
      f.sigma_holdout = std::sqrt(std::max(f.sigma_holdout * f.sigma_holdout - keep * s2, 0.0));
  }
  return out;
}

std::vector<double> mean_of_runs(const std::vector<std::vector<double>>& per_run) {
  if (per_run.empty()) return {};
  std::vector<double> m(per_run.front().size(), 0.0);
  for (const std::vector<double>& v : per_run) {
    if (v.size() != m.size()) throw std::invalid_argument("mean_of_runs: runs of unequal length");
    for (std::size_t f = 0; f < m.size(); ++f) m[f] += v[f];  // a NaN stays NaN
  }
  for (double& x : m) x /= static_cast<double>(per_run.size());
  return m;
}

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
  std::vector<ScenarioRun> runs = condition_runs(d.features, base.model.params, "baseline", r.bed);
  const std::size_t n_base = runs.size();
  // Nothing accepted: the final model is the baseline, whose runs serve both sides.
  if (!d.accepted.empty())
    for (ScenarioRun& x : condition_runs(d.features, fin.model.params, "final", r.bed))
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
    const auto at = static_cast<std::ptrdiff_t>(first), n = static_cast<std::ptrdiff_t>(n_base);
    const std::vector<ScenarioRun> rs(runs.begin() + at, runs.begin() + at + n);
    const std::vector<RecordingSet> ss(sims.begin() + at, sims.begin() + at + n);
    std::vector<double> reduced = f.sim;
    if (delta)
      for (std::size_t i = 0; i < reduced.size() && i < delta->size(); ++i)
        reduced[i] += (*delta)[i];
    out = full_side(compare, features_of_runs(d.features, rs, ss), reduced);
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

namespace {

// The parameters both models share, i.e. those the full stage can give a full-scenario slope.
bool has_counterpart(const std::string& name) {
  return name == "restitution" || name == "static_friction" || name == "plasticity_ratio" ||
         name == "surface_energy" || name == "rolling_friction" || name == "tangential_multiplier";
}

const ParameterInfo& info_of(const std::string& name) {
  for (const ParameterInfo& i : baseline_parameters())
    if (i.name == name) return i;
  for (const Mechanism& m : mechanisms())
    if (m.parameter.name == name) return m.parameter;
  throw std::invalid_argument("unknown parameter " + name);
}

/// The parameters with a full-scenario counterpart (baseline and mechanisms).
std::vector<const ParameterInfo*> shared_parameters() {
  std::vector<const ParameterInfo*> v;
  for (const ParameterInfo& i : baseline_parameters())
    if (has_counterpart(i.name)) v.push_back(&i);
  for (const Mechanism& m : mechanisms())
    if (has_counterpart(m.parameter.name)) v.push_back(&m.parameter);
  return v;
}

/// chi^2 of `sim` against the recordings over the fitted (or held-out) features that `sim` and
/// every vector in `also` produced: points are compared on the features both have (a failed
/// slide run leaves its feature out of the comparison instead of penalising one side).
double chi2_against(const FeatureSet& fs, const std::vector<double>& sim, bool holdout,
                    const std::vector<const std::vector<double>*>& also = {}) {
  double c = 0;
  for (std::size_t f = 0; f < fs.features.size(); ++f) {
    const Feature& ft = fs.features[f];
    if (holdout ? ft.n_holdout == 0 : ft.n_fit == 0) continue;
    bool all = std::isfinite(sim[f]);
    for (const std::vector<double>* a : also) all = all && std::isfinite((*a)[f]);
    if (!all) continue;
    const double z = holdout ? (ft.observed_holdout - sim[f]) / ft.sigma_holdout
                             : (ft.observed - sim[f]) / ft.sigma;
    c += z * z;
  }
  return c;
}

/// chi2_against(fs, sim, false, also), or NaN where `sim` lost a fitted feature that `ref` has:
/// a run that failed where the reference did not is not compared with it (the refits and the
/// polish keep their own reference point's features).
double comparable_chi2(const FeatureSet& fs, const std::vector<double>& sim,
                       const std::vector<double>& ref,
                       const std::vector<const std::vector<double>*>& also) {
  for (std::size_t f = 0; f < sim.size(); ++f)
    if (fs.features[f].n_fit > 0 && std::isfinite(ref[f]) && !std::isfinite(sim[f]))
      return std::numeric_limits<double>::quiet_NaN();
  return chi2_against(fs, sim, false, also);
}

/// The finite-difference point of `p` in parameter `i`: `step` of its normalised range up, or
/// down where up would leave the range. The scan's Jacobian and the iterations' linearisation
/// both take it, so their runs at the same centre are the same (cached) runs.
ModelParams finite_difference_point(const ModelParams& p, const ParameterInfo& i, double step) {
  const double u = to_unit(i, p.*(i.field));
  ModelParams q = p;
  q.*(i.field) = from_unit(i, u + step <= 1.0 ? u + step : u - step);
  return q;
}

std::string key_of(const ModelParams& p) {
  std::string k;
  for (const std::string& s : scenario_overrides(p)) k += s + ";";
  return k;
}

/// 64-bit FNV-1a of `s` as 16 hex digits: the same on every build and machine (std::hash is
/// not), so a work folder named by it is found again.
std::string key_hash(const std::string& s) {
  std::uint64_t h = 14695981039346656037ull;
  for (const unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char out[17];
  std::snprintf(out, sizeof out, "%016llx", static_cast<unsigned long long>(h));
  return out;
}

/// `each` holds `beds` consecutive runs per point: the mean of each point's.
std::vector<std::vector<double>> means_per_point(const std::vector<std::vector<double>>& each,
                                                 std::size_t points, int beds) {
  std::vector<std::vector<double>> out;
  for (std::size_t i = 0; i < points; ++i)
    out.push_back(mean_of_runs(std::vector<std::vector<double>>(
        each.begin() + static_cast<std::ptrdiff_t>(i) * beds,
        each.begin() + static_cast<std::ptrdiff_t>(i + 1) * beds)));
  return out;
}

/// Each experiment's event-driven slopes in one direction (event_driven features of one kind,
/// `noise_sd` per feature) shrunk as one pool by shrink_noisy_slopes, in place; returns each
/// kind's factor.
std::vector<std::pair<Kind, double>> shrink_event_slopes(const FeatureSet& fs,
                                                         std::vector<double>& slope,
                                                         const std::vector<double>& noise_sd) {
  std::vector<std::pair<Kind, double>> factors;
  for (const Kind kd : {Kind::compression, Kind::drop, Kind::slide, Kind::repose}) {
    std::vector<double> ev, noise;
    std::vector<std::size_t> at;
    for (std::size_t f = 0; f < fs.features.size(); ++f)
      if (fs.features[f].kind == kd && event_driven(fs.features[f])) {
        at.push_back(f);
        ev.push_back(slope[f]);
        noise.push_back(noise_sd[f]);
      }
    if (at.empty()) continue;
    factors.push_back({kd, shrink_noisy_slopes(ev, noise)});
    for (std::size_t a = 0; a < at.size(); ++a) slope[at[a]] = ev[a];
  }
  return factors;
}

// Full-scenario features per parameter set, each set run once (keyed by its overrides).
class FullEvaluator {
 public:
  FullEvaluator(const FeatureSet& fs, const ScenarioRunner& r, int beds = 1)
      : fs_(fs), r_(r), beds_(std::max(beds, 1)) {}
  void seed(const ModelParams& p, const std::vector<double>& feat) {
    cache_[key_of(p)] = feat;
    params_[key_of(p)] = p;
  }
  /// Features of each of `ps` (runs what is not cached, all conditions of all points at once).
  std::vector<std::vector<double>> operator()(const std::vector<ModelParams>& ps,
                                              const std::string& tag) {
    // each new point on beds_ beds (the search bed on), their mean cached as the point's
    std::vector<std::pair<ModelParams, int>> at;
    std::vector<std::string> fresh;
    for (const ModelParams& p : ps) {
      const std::string k = key_of(p);
      if (cache_.count(k) || std::find(fresh.begin(), fresh.end(), k) != fresh.end()) continue;
      fresh.push_back(k);
      params_[k] = p;
      for (int b = 0; b < beds_; ++b) at.push_back({p, r_.bed + b});
    }
    const std::vector<std::vector<double>> m =
        means_per_point(run(at, tag, search_cache_), fresh.size(), beds_);
    for (std::size_t i = 0; i < fresh.size(); ++i) cache_[fresh[i]] = m[i];
    std::vector<std::vector<double>> out;
    for (const ModelParams& p : ps) out.push_back(cache_.at(key_of(p)));
    return out;
  }
  /// Features of each of `ps`, the mean of its runs on `beds` fresh soil beds (kTestBedSeed on),
  /// all run at once; kept apart from the search bed's (cache()).
  /// `same` (when given): per feature, whether every run of every point gave it bit for bit
  /// (a feature no bed seed changes). `runs` (when given): every run, `beds` per point.
  std::vector<std::vector<double>> on_beds(const std::vector<ModelParams>& ps, int beds,
                                           const std::string& tag,
                                           std::vector<char>* same = nullptr,
                                           std::vector<std::vector<double>>* runs = nullptr) {
    std::vector<std::pair<ModelParams, int>> at;
    for (const ModelParams& p : ps)
      for (int b = 0; b < beds; ++b) at.push_back({p, kTestBedSeed + b});
    const std::vector<std::vector<double>> each = run(at, tag, bed_cache_);
    if (runs) *runs = each;
    std::vector<std::vector<double>> out = means_per_point(each, ps.size(), beds);
    if (same) {
      same->assign(fs_.features.size(), beds > 1 ? 1 : 0);
      for (std::size_t i = 0; i < ps.size(); ++i)
        for (int b = 1; b < beds; ++b)
          for (std::size_t f = 0; f < same->size(); ++f)
            if (!(each[i * beds + b][f] == each[i * beds][f])) (*same)[f] = 0;
    }
    return out;
  }
  int runs() const { return runs_; }
  /// Every evaluated point and its features.
  const std::map<std::string, std::vector<double>>& cache() const { return cache_; }
  /// The parameter set of an evaluated point, by its key.
  const ModelParams& params(const std::string& key) const { return params_.at(key); }
  std::vector<std::string> notes;

 private:
  using Cache = std::map<std::string, std::vector<double>>;
  std::vector<std::vector<double>> run(const std::vector<std::pair<ModelParams, int>>& at,
                                       const std::string& tag, Cache& cache) {
    auto key = [](const ModelParams& p, int bed) {
      return key_of(p) + (bed > 0 ? "bed.seed=" + std::to_string(bed) + ";" : "");
    };
    std::vector<ScenarioRun> runs;
    std::vector<std::string> keys;
    std::vector<std::size_t> first;
    std::map<std::string, int> number;  // a point's runs on several beds share its number
    for (const auto& [p, bed] : at) {
      const std::string k = key(p, bed);
      if (cache.count(k) || std::find(keys.begin(), keys.end(), k) != keys.end()) continue;
      if (bed == 0) params_[k] = p;
      keys.push_back(k);
      first.push_back(runs.size());
      const auto [it, fresh] = number.try_emplace(key_of(p), points_ + 1);
      if (fresh) ++points_;
      // Its folders are named by the parameter set (a hash of its key), not by its number in
      // this diagnosis: a run is reused by a later diagnosis with the same --work whichever
      // stage or option asks for it first (the folder's command.txt must still match). The
      // readable tag (stage and number) names it in the progress and in tag.txt.
      const std::string folder = "p" + key_hash(key_of(p));
      for (ScenarioRun& x : condition_runs(fs_, p, folder, bed > 0 ? bed : r_.bed)) {
        x.dir = x.tag;
        x.tag = tag + "_p" + std::to_string(it->second) + x.tag.substr(folder.size());
        runs.push_back(std::move(x));
      }
    }
    if (!runs.empty()) {
      std::vector<std::string> failed;
      const std::vector<RecordingSet> sims = run_scenarios(r_, runs, &failed);
      runs_ += static_cast<int>(runs.size());
      for (const std::string& f : failed)
        if (!f.empty()) notes.push_back(f.substr(0, f.find('\n')));
      first.push_back(runs.size());
      for (std::size_t k = 0; k < keys.size(); ++k) {
        const auto a = static_cast<std::ptrdiff_t>(first[k]);
        const auto b = static_cast<std::ptrdiff_t>(first[k + 1]);
        cache[keys[k]] =
            features_of_runs(fs_, std::vector<ScenarioRun>(runs.begin() + a, runs.begin() + b),
                             std::vector<RecordingSet>(sims.begin() + a, sims.begin() + b));
      }
    }
    std::vector<std::vector<double>> out;
    for (const auto& [p, bed] : at) out.push_back(cache.at(key(p, bed)));
    return out;
  }
  const FeatureSet& fs_;
  const ScenarioRunner& r_;
  Cache cache_, bed_cache_, search_cache_;
  std::map<std::string, ModelParams> params_;
  int beds_ = 1;
  int runs_ = 0, points_ = 0;
};

}  // namespace

AxisScans scan_mechanism_axes(const FeatureSet& fs, const Round& r0, const ModelParams& centre,
                              const FullFeatures& full,
                              const std::function<void(const std::string&)>& say, double step) {
  // Why every candidate and not the one the reduced stage favoured: the full stage runs because
  // the reduced model is not faithful to the full scenarios, so its choice of axis is not to be
  // trusted either. On the full twin with 5 replicates per condition the reduced stage screened
  // rolling_resistance (z 11) and tangential_stiffness (z -12) and left normal_adhesion (the
  // truth) at z -2.6; the scan of rolling friction alone made the full chi^2 worse (163.8 ->
  // 319) and adhesion was never run on the full scenarios.
  //
  // Each scan: the mechanism's value doubled four times from the reduced refit's (a single
  // contact sees a many-contact mechanism at a fraction of its size: adhesion at a tenth on the
  // full twin). At each value the other parameters start from the baseline fit with the
  // reduced stage's compensation undone in proportion, and are then profiled (below). Not from
  // the previous value's profiled point: on the shipped full twin the profile at 0.53 J/m^2
  // (75.0) kept friction nearly where it was, and the start at 1.06 built on it fitted at 79.6
  // against 30.1 on the straight line, so the scan stopped there.
  struct Axis {
    const Mechanism* m = nullptr;
    const Candidate* c = nullptr;
    double ref = 1;           // the mechanism step the compensation was computed for
    std::vector<double> phi;  // the scan's values after the baseline, in order
  };
  constexpr double kScanMargin = 0.05;
  std::vector<Axis> axes;
  for (const Mechanism& m : mechanisms()) {
    const Candidate* c = nullptr;
    for (const Candidate& x : r0.candidates)
      if (x.name == m.name) c = &x;
    if (!c || !c->skipped.empty() || !has_counterpart(m.parameter.name)) continue;
    if (!(std::isfinite(c->mde) && std::isfinite(c->estimate))) continue;
    // The step from the null: the reduced refit's, else the one-step estimate (signed, for a
    // mechanism that may move either way) or the smallest detectable effect if larger.
    double st =
        m.on_boundary
            ? std::max(c->estimate, c->mde)
            : (std::abs(c->estimate) >= c->mde ? c->estimate : std::copysign(c->mde, c->estimate));
    for (const Refit& rf : r0.refits)
      if (rf.name == m.name && rf.phi != m.null_value) st = rf.phi - m.null_value;
    Axis ax;
    ax.m = &m;
    ax.c = c;
    // the compensation was computed for this step of the mechanism (diagnose.cpp, phi_ref)
    ax.ref = std::max(std::max(c->estimate, c->mde), 1e-300);
    for (int k = 1; k <= 4; ++k) {
      const double phi =
          std::clamp(m.null_value + st * std::pow(2.0, k), m.parameter.lower, m.parameter.upper);
      // a value at the mechanism's bound repeats the last one: the scan ends there
      if ((ax.phi.empty() ? m.null_value : ax.phi.back()) == phi) break;
      ax.phi.push_back(phi);
    }
    if (!ax.phi.empty()) axes.push_back(std::move(ax));
  }
  AxisScans out;
  out.centre = centre;
  if (axes.empty()) return out;

  // A scan point's start: the baseline fit, the mechanism at its value, and the compensation
  // undone in proportion along its own direction and only as far as the ranges allow (to
  // kScanMargin of a range from its bound): one factor t <= 1 for all the parameters, not a clamp
  // per parameter. Extrapolated linearly from the reduced Name step, it put friction at its bound
  // 0.02 and restitution at 0.99 from 1.14 J/m^2 on (the full twin), and a clamp of one parameter
  // but not the others changes the direction, so every larger scan point was the same bound corner.
  auto start_of = [&](const Axis& ax, double phi) {
    ModelParams q = centre;
    q.*(ax.m->parameter.field) = phi;
    double t = 1.0;
    std::vector<std::pair<const ParameterInfo*, double>> shifts;
    for (const Compensation& cp : ax.c->compensation)
      for (const ParameterInfo& pi : baseline_parameters())
        if (pi.name == cp.parameter && has_counterpart(pi.name)) {
          const double d = -cp.shift * (phi - ax.m->null_value) / ax.ref;
          const double v0 = q.*(pi.field), span = pi.upper - pi.lower;
          const double lo = pi.lower + kScanMargin * span, hi = pi.upper - kScanMargin * span;
          // already at its margin in that direction: it stays, and does not hold the others back
          if ((d < 0 && v0 <= lo) || (d > 0 && v0 >= hi)) continue;
          if (d < 0 && v0 + d < lo) t = std::min(t, (v0 - lo) / -d);
          if (d > 0 && v0 + d > hi) t = std::min(t, (hi - v0) / d);
          shifts.push_back({&pi, d});
        }
    for (const auto& [pi, d] : shifts)
      q.*(pi->field) = std::clamp(q.*(pi->field) + t * d, pi->lower, pi->upper);
    return q;
  };

  // The profile. The compensation the reduced model measured is a single contact's; along a
  // mechanism's axis on the full scenarios the other parameters must follow the full
  // scenarios' own trade-off (on the 5-replicate full twin the straight line stopped when
  // restitution reached its margin, 0.943, and friction stayed at 0.399 against a truth of
  // 0.10, so no scan point came near the truth). So the parameters the reduced stage fitted
  // that have a counterpart (restitution, friction, plasticity) are differentiated once, on the
  // full scenarios, at the baseline fit (a step of `step` of each range, the iterations' own
  // finite differences there, reused when the unprofiled baseline stays the centre), and at
  // every scan value one Gauss-Newton step with that Jacobian, bounded to the ranges' margins
  // (bounded_least_squares, exact), moves them from the start towards their best fit at that
  // value; the profiled point runs too and the better of the two stands for the value.
  std::vector<const ParameterInfo*> theta;
  for (const std::string& n : r0.base.free)
    if (has_counterpart(n)) theta.push_back(&info_of(n));
  std::vector<ModelParams> jac_points;
  std::vector<double> jac_du;
  for (const ParameterInfo* pi : theta) {
    jac_points.push_back(finite_difference_point(centre, *pi, step));
    jac_du.push_back(to_unit(*pi, jac_points.back().*(pi->field)) -
                     to_unit(*pi, centre.*(pi->field)));
  }
  std::vector<std::vector<double>> jac_feat;  // at jac_points
  struct Ran {
    ModelParams start, q;            // the start and the point standing for the value
    std::vector<double> f_start, f;  // their features
    bool profiled = false;           // q is the profiled point
  };
  // the baseline fit (start; its features are the Jacobian's base, run with the first values)
  // and its profiled point
  Ran base;
  std::vector<std::vector<Ran>> ran(axes.size());
  // The profiled point from a start q whose features are f, or q itself when the step is
  // negligible (a thousandth of every range) or nothing is differentiated.
  auto profiled_of = [&](const ModelParams& q, const std::vector<double>& f) {
    if (theta.empty()) return q;
    std::vector<double> a, r;
    for (std::size_t i = 0; i < fs.features.size(); ++i) {
      const Feature& ft = fs.features[i];
      bool ok = ft.n_fit > 0 && std::isfinite(f[i]) && std::isfinite(base.f_start[i]);
      for (const std::vector<double>& fj : jac_feat) ok = ok && std::isfinite(fj[i]);
      if (!ok) continue;
      r.push_back((ft.observed - f[i]) / ft.sigma);
      for (std::size_t j = 0; j < theta.size(); ++j)
        a.push_back((jac_feat[j][i] - base.f_start[i]) / jac_du[j] / ft.sigma);
    }
    std::vector<double> lo, hi, u;
    for (const ParameterInfo* pi : theta) {
      u.push_back(to_unit(*pi, q.*(pi->field)));
      lo.push_back(std::min(kScanMargin, u.back()) - u.back());
      hi.push_back(std::max(1.0 - kScanMargin, u.back()) - u.back());
    }
    if (r.empty()) return q;
    const std::vector<double> d = bounded_least_squares(a, r, lo, hi);
    double moved = 0;
    for (double x : d) moved = std::max(moved, std::abs(x));
    if (!(moved > 1e-3)) return q;
    ModelParams p = q;
    for (std::size_t j = 0; j < theta.size(); ++j)
      p.*(theta[j]->field) = from_unit(*theta[j], u[j] + d[j]);
    return p;
  };
  {
    std::string names, prof;
    for (const Axis& ax : axes)
      names += (names.empty() ? "" : ", ") + ax.m->parameter.name + " (" + ax.m->name + ")";
    for (const ParameterInfo* pi : theta) prof += (prof.empty() ? "" : ", ") + pi->name;
    if (say)
      say("full-scenario stage: scanning " + names + " at up to 4 values each, " +
          (theta.empty() ? std::string("their compensation undone")
                         : "each value's " + prof + " profiled on the full scenarios"));
  }
  // The scans run side by side, one value of each per batch (the runs of a call go out
  // together: the starts, then the profiled points); a scan stops once its chi^2 has risen from
  // its previous point (on the features both have) twice in a row: the curve has turned, and
  // its further values are the costliest runs of all. Not at the first rise: a concealed
  // mechanism's curve can rise before it falls (on a 5-replicate full twin, adhesion at 0.365
  // J/m^2 with the friction standing in for it lowered in proportion fitted worse than the
  // baseline, 169.3 against 163.8, the truth being 2.7 J/m^2).
  std::vector<char> active(axes.size(), 1);
  std::vector<int> rises(axes.size(), 0);
  for (std::size_t k = 0;; ++k) {
    std::vector<ModelParams> pts;
    std::vector<std::size_t> who;
    for (std::size_t a = 0; a < axes.size(); ++a) {
      if (!active[a]) continue;
      if (k >= axes[a].phi.size()) {
        active[a] = 0;
        continue;
      }
      pts.push_back(start_of(axes[a], axes[a].phi[k]));
      who.push_back(a);
    }
    if (pts.empty()) break;
    const std::size_t lead = k == 0 ? 1 + jac_points.size() : 0;
    if (k == 0) {
      pts.insert(pts.begin(), jac_points.begin(), jac_points.end());
      pts.insert(pts.begin(), centre);
    }
    std::vector<std::vector<double>> fp = full(pts, "scan");
    std::vector<Ran> now(who.size());
    std::vector<Ran*> todo;  // the points to profile: the baseline at k == 0, then this batch's
    if (k == 0) {
      // the baseline is profiled too (the mechanism at its null): the reduced baseline fit is
      // not the full scenarios' best fit without the mechanism, and a scan point must not win
      // the first centre by the profile alone (on the 5-replicate full twin the profile took
      // every first scan point from 171.7 to about 61, whatever the mechanism)
      base.start = base.q = centre;
      base.f_start = base.f = fp.front();
      jac_feat.assign(fp.begin() + 1, fp.begin() + static_cast<std::ptrdiff_t>(lead));
      out.null_point = centre;
      out.null_features = fp.front();
      for (const ParameterInfo* pi : theta) out.null_directions.push_back(pi->name);
      out.null_steps = jac_points;
      out.null_step_features = jac_feat;
      todo.push_back(&base);
    }
    for (std::size_t i = 0; i < who.size(); ++i) {
      now[i].start = now[i].q = pts[lead + i];
      now[i].f_start = now[i].f = fp[lead + i];
      todo.push_back(&now[i]);
    }
    std::vector<ModelParams> prof;
    std::vector<Ran*> prof_of;
    for (Ran* x : todo) {
      const ModelParams p = profiled_of(x->start, x->f_start);
      if (key_of(p) != key_of(x->start)) {
        prof.push_back(p);
        prof_of.push_back(x);
      }
    }
    if (!prof.empty()) {
      const std::vector<std::vector<double>> fq = full(prof, "scan_profile");
      for (std::size_t j = 0; j < prof.size(); ++j) {
        Ran& x = *prof_of[j];
        if (chi2_against(fs, fq[j], false, {&x.f_start}) <
            chi2_against(fs, x.f_start, false, {&fq[j]})) {
          x.q = prof[j];
          x.f = fq[j];
          x.profiled = true;
        }
      }
    }
    for (std::size_t i = 0; i < who.size(); ++i) {
      const std::size_t a = who[i];
      const std::vector<double>& prev = k == 0 ? base.f : ran[a].back().f;
      const bool rose =
          chi2_against(fs, now[i].f, false, {&prev}) > chi2_against(fs, prev, false, {&now[i].f});
      rises[a] = rose ? rises[a] + 1 : 0;
      if (rises[a] >= 2) active[a] = 0;
      ran[a].push_back(std::move(now[i]));  // after the last use of prev, which it may move
    }
  }
  // every point on the features every point (start or profiled) has
  std::vector<const std::vector<double>*> all = {&base.f_start, &base.f};
  for (const auto& ra : ran)
    for (const Ran& x : ra) {
      all.push_back(&x.f_start);
      all.push_back(&x.f);
    }
  const double chi2_0 = chi2_against(fs, base.f, false, all);
  constexpr double kCentreGain = 1.0;
  double lowest = chi2_0;
  out.centre = base.q;
  for (std::size_t a = 0; a < axes.size(); ++a) {
    FullAxisScan s;
    s.mechanism = axes[a].m->name;
    s.parameter = axes[a].m->parameter.name;
    for (const ParameterInfo* pi : theta) s.profiled_parameters.push_back(pi->name);
    // why it ended before its fourth value: values left (its chi^2 rose twice), or none were
    // left (its value reached its bound)
    const std::size_t done = ran[a].size(), made = axes[a].phi.size();
    s.stopped = done < made ? "chi2 rose twice" : made < 4 ? "at its bound" : "";
    FullScanPoint p0;
    p0.params = base.q;
    p0.chi2 = chi2_0;
    p0.profiled = base.profiled;
    p0.start = centre;
    p0.chi2_start = chi2_against(fs, base.f_start, false, all);
    s.points.push_back(p0);
    s.best = 0;
    for (std::size_t k = 0; k < ran[a].size(); ++k) {
      const Ran& x = ran[a][k];
      FullScanPoint p;
      p.params = x.q;
      p.chi2 = chi2_against(fs, x.f, false, all);
      p.profiled = x.profiled;
      p.start = x.start;
      p.chi2_start = chi2_against(fs, x.f_start, false, all);
      s.points.push_back(p);
      if (p.chi2 < s.points[static_cast<std::size_t>(s.best)].chi2)
        s.best = static_cast<int>(k + 1);
    }
    const FullScanPoint& b = s.points[static_cast<std::size_t>(s.best)];
    // A scan point replaces the baseline fit as the first centre only if it fits better by
    // more than 1 (the iterations' rule for a next centre): on the null twin the tangential
    // multiplier at 4.06 scored 7.2 against the baseline's 7.3, a difference of noise.
    if (b.chi2 < lowest && b.chi2 < chi2_0 - kCentreGain) {
      lowest = b.chi2;
      out.chosen = static_cast<int>(a);
      out.centre = b.params;
    }
    if (say) {
      std::string line = "full-scenario stage: scan of " + s.mechanism + ", chi2";
      for (const FullScanPoint& sp : s.points)
        line +=
            " " +
            io::format_double(std::round(sp.params.*(axes[a].m->parameter.field) * 1000) / 1000) +
            ":" + io::format_double(std::round(sp.chi2 * 10) / 10) +
            (sp.profiled ? " (profiled; start " +
                               io::format_double(std::round(sp.chi2_start * 10) / 10) + ")"
                         : std::string());
      say(line + (s.stopped.empty() ? std::string() : " (stopped: " + s.stopped + ")"));
    }
    out.scans.push_back(std::move(s));
  }
  if (say)
    say("full-scenario stage: first centre " +
        (out.chosen < 0 ? std::string(base.profiled ? "the reduced baseline fit, profiled"
                                                    : "the reduced baseline fit")
                        : "the lowest point of the " +
                              out.scans[static_cast<std::size_t>(out.chosen)].mechanism + " scan") +
        ", full chi2 " + io::format_double(std::round(lowest * 10) / 10));
  return out;
}

bool event_driven(const Feature& f) {
  return f.kind == Kind::drop || f.kind == Kind::slide;
}

double shrink_noisy_slopes(std::vector<double>& slope, const std::vector<double>& noise_sd) {
  std::vector<std::size_t> pool;
  double sum_z2 = 0.0;
  for (std::size_t i = 0; i < slope.size(); ++i)
    if (noise_sd[i] > 0 && std::isfinite(slope[i])) {
      pool.push_back(i);
      sum_z2 += (slope[i] / noise_sd[i]) * (slope[i] / noise_sd[i]);
    }
  if (pool.size() >= 3) {
    const double c =
        sum_z2 > 0 ? std::max(0.0, 1.0 - static_cast<double>(pool.size() - 2) / sum_z2) : 0.0;
    for (std::size_t i : pool) slope[i] *= c;
    return c;
  }
  double c = 1.0;
  for (std::size_t i : pool) {
    const double z2 = (slope[i] / noise_sd[i]) * (slope[i] / noise_sd[i]);
    c = z2 > 1.0 ? 1.0 - 1.0 / z2 : 0.0;
    slope[i] *= c;
  }
  return pool.size() == 2 ? std::numeric_limits<double>::quiet_NaN() : c;
}

namespace {

/// The mechanisms the user's model (`user_on`) leaves off that are away from their null at q.
std::vector<std::string> added_mechanisms(const ModelParams& q,
                                          const std::vector<std::string>& user_on) {
  std::vector<std::string> away;
  for (const Mechanism& m : mechanisms())
    if (std::find(user_on.begin(), user_on.end(), m.name) == user_on.end() &&
        q.*(m.parameter.field) != m.null_value)
      away.push_back(m.name);
  return away;
}

}  // namespace

std::string mechanism_the_full_runs_show(const std::vector<std::pair<ModelParams, double>>& points,
                                         const std::vector<std::string>& user_on, double alpha) {
  const double inf = std::numeric_limits<double>::infinity();
  double none = inf;
  std::map<std::string, double> best;  // per mechanism away from its null, the others at theirs
  for (const auto& [q, chi2] : points) {
    if (!std::isfinite(chi2)) continue;
    const std::vector<std::string> away = added_mechanisms(q, user_on);
    if (away.empty()) none = std::min(none, chi2);
    if (away.size() == 1) {
      const auto [it, fresh] = best.try_emplace(away.front(), chi2);
      if (!fresh) it->second = std::min(it->second, chi2);
    }
  }
  std::string named;
  double lowest = inf;
  for (const auto& [name, chi2] : best) {
    if (!std::isfinite(none)) break;
    const double lrt = std::max(none - chi2, 0.0);
    const double p = mechanism(name).on_boundary ? chibar2_p(lrt) : chi2_upper(lrt, 1.0);
    if (p < alpha && chi2 < lowest) {
      lowest = chi2;
      named = name;
    }
  }
  return named;
}

std::vector<double> search_noise_covariance(const FeatureSet& sur, const FeatureSet& recorded,
                                            const std::vector<std::vector<double>>& each, int beds,
                                            int search_beds, BedEffect& e) {
  const std::size_t nf = sur.features.size();
  if (beds < 2 || each.empty() || each.size() % static_cast<std::size_t>(beds) != 0 ||
      recorded.features.size() != nf || search_beds < 1)
    throw std::invalid_argument("search_noise_covariance: needs two or more runs per point (" +
                                std::to_string(beds) + " for " + std::to_string(each.size()) +
                                " runs), one recorded feature per feature and search_beds >= 1");
  e.beds = beds;
  e.points = static_cast<int>(each.size()) / beds;
  e.dof = e.points * (beds - 1);
  const double t = student_quantile(0.95, e.dof) / normal_quantile(0.975);
  e.inflation = t * t;
  e.features_left_out = 0;
  std::vector<char> usable(nf, 1);
  for (std::size_t f = 0; f < nf; ++f) {
    for (const std::vector<double>& run : each)
      if (!std::isfinite(run[f])) usable[f] = 0;
    if (!usable[f] && sur.features[f].n_fit > 0) ++e.features_left_out;
  }
  // the runs' covariance in units of each feature's sigma, pooled over the points
  std::vector<double> s(nf * nf, 0.0);
  const auto b = static_cast<std::size_t>(beds);
  const std::vector<std::vector<double>> means =
      means_per_point(each, static_cast<std::size_t>(e.points), beds);
  for (std::size_t p = 0; p < means.size(); ++p) {
    for (std::size_t r = p * b; r < (p + 1) * b; ++r) {
      std::vector<double> dev(nf, 0.0);
      for (std::size_t f = 0; f < nf; ++f)
        if (usable[f]) dev[f] = (each[r][f] - means[p][f]) / sur.features[f].sigma;
      for (std::size_t i = 0; i < nf; ++i)
        for (std::size_t j = 0; j < nf; ++j) s[i * nf + j] += dev[i] * dev[j];
    }
  }
  // the recordings' part with their replicate correlation, and the search's mean of runs
  const std::vector<double> rc = feature_correlation(recorded);
  std::vector<double> noise(nf * nf);
  for (std::size_t i = 0; i < nf; ++i)
    for (std::size_t j = 0; j < nf; ++j) {
      const double di = recorded.features[i].sigma / sur.features[i].sigma;
      const double dj = recorded.features[j].sigma / sur.features[j].sigma;
      noise[i * nf + j] =
          di * dj * rc[i * nf + j] + e.inflation * s[i * nf + j] / e.dof / search_beds;
    }
  return noise;
}

int ScatterCheck::widened() const {
  return static_cast<int>(
      std::count_if(rows.begin(), rows.end(), [](const Row& r) { return r.factor > 1.0; }));
}

int ScatterCheck::flagged(double alpha) const {
  return static_cast<int>(
      std::count_if(rows.begin(), rows.end(), [alpha](const Row& r) { return r.p_holm < alpha; }));
}

ScatterCheck check_scatter(const FeatureSet& fs, const std::vector<std::vector<double>>& each,
                           int beds) {
  if (beds < 2 || each.empty() || each.size() % static_cast<std::size_t>(beds) != 0)
    throw std::invalid_argument("check_scatter: needs two or more runs per point (" +
                                std::to_string(beds) + " for " + std::to_string(each.size()) +
                                " runs)");
  ScatterCheck c;
  c.beds = beds;
  c.points = static_cast<int>(each.size()) / beds;
  c.dof_runs = c.points * (beds - 1);
  const auto b = static_cast<std::size_t>(beds);
  const std::vector<std::vector<double>> means =
      means_per_point(each, static_cast<std::size_t>(c.points), beds);
  std::vector<double> p;
  for (std::size_t f = 0; f < fs.features.size(); ++f) {
    const Feature& ft = fs.features[f];
    const double nu = ft.scatter_dof;
    if ((ft.n_fit == 0 && ft.n_holdout == 0) || !(nu > 2.0) || !(ft.sigma_single > 0.0)) continue;
    double ss = 0;
    bool all = true;
    for (std::size_t r = 0; r < each.size(); ++r) {
      const double dev = each[r][f] - means[r / b][f];
      all = all && std::isfinite(dev);
      ss += dev * dev;
    }
    if (!all) continue;
    ScatterCheck::Row row;
    row.feature = f;
    row.dof_recorded = nu;
    // sigma_single^2 carries the t factor nu / (nu - 2) (assign_scatter)
    const double s2_rec = ft.sigma_single * ft.sigma_single * (nu - 2.0) / nu;
    const double s2_run = ss / c.dof_runs;
    row.sd_recorded = std::sqrt(s2_rec);
    row.sd_runs = std::sqrt(s2_run);
    row.p = f_upper(s2_run / s2_rec, c.dof_runs, nu);
    if (s2_run > s2_rec) {
      const double n = nu + c.dof_runs;
      const double pooled = (nu * s2_rec + c.dof_runs * s2_run) / n * n / (n - 2.0);
      row.factor = std::max(std::sqrt(pooled) / ft.sigma_single, 1.0);
    }
    c.rows.push_back(row);
    p.push_back(row.p);
  }
  const std::vector<double> ph = holm(p);
  for (std::size_t i = 0; i < c.rows.size(); ++i) c.rows[i].p_holm = ph[i];
  c.done = true;
  return c;
}

void widen_scatter(FeatureSet& fs, const ScatterCheck& c) {
  for (const ScatterCheck::Row& r : c.rows) {
    if (r.feature >= fs.features.size())
      throw std::invalid_argument("widen_scatter: the check has more features than the set");
    Feature& f = fs.features[r.feature];
    f.sigma *= r.factor;
    f.sigma_single *= r.factor;
    f.sigma_holdout *= r.factor;
  }
}

double own_scatter_deviance(const FeatureSet& test, const FeatureSet& recorded,
                            const std::vector<std::vector<double>>& runs,
                            const std::vector<const std::vector<double>*>& also) {
  if (recorded.features.size() != test.features.size())
    throw std::invalid_argument("own_scatter_deviance: one recorded feature per feature");
  FeatureSet own = test;
  widen_scatter(own, check_scatter(recorded, runs, static_cast<int>(runs.size())));
  const std::vector<double> m = mean_of_runs(runs);
  double dev = 0;
  for (std::size_t f = 0; f < own.features.size(); ++f) {
    const Feature& ft = own.features[f];
    bool all = ft.n_fit > 0 && std::isfinite(m[f]) && ft.sigma > 0.0;
    for (const std::vector<double>* a : also) all = all && std::isfinite((*a)[f]);
    if (!all) continue;
    const double z = (ft.observed - m[f]) / ft.sigma;
    dev += z * z + 2.0 * std::log(ft.sigma / test.features[f].sigma);
  }
  return dev;
}

BedEffect bed_effect(const FeatureSet& sur, const FeatureSet& recorded, const Fit& fit,
                     const std::vector<std::vector<double>>& each, int beds, int search_beds,
                     std::vector<double>* noise_cov) {
  BedEffect e;
  const std::vector<double> noise =
      search_noise_covariance(sur, recorded, each, beds, search_beds, e);
  if (noise_cov) *noise_cov = noise;
  e.free = fit.free;
  e.value = fit.value;
  e.lo = fit.ci_lo;
  e.hi = fit.ci_hi;
  e.scale = interval_scale(sur, fit, noise);
  const Fit w = widened(fit, e.scale);
  e.lo_bed = w.ci_lo;
  e.hi_bed = w.ci_hi;
  e.done = true;
  return e;
}

namespace {

/// The full scenarios' Jacobian at a point in the directions of `free` (normalised units, in
/// sur's sigmas, over the fitted features `idx`), from steps on the same beds as the point's
/// runs: the reduced model's slope plus the mean full-minus-reduced slope over the beds, the
/// event slopes shrunk by their measured paired noise (full_intervals, gauss_newton_step).
struct FullJacobian {
  std::vector<std::size_t> idx;            ///< the fitted features, rows of jac
  std::vector<double> jac;                 ///< idx.size() x k, row-major
  std::vector<double> u;                   ///< the point, normalised
  std::vector<const ParameterInfo*> info;  ///< per direction
  std::vector<double> slope_factor;        ///< per direction, the smallest shrinkage
};

FullJacobian full_jacobian(const char* who, const FeatureSet& sur, const FeatureSet& reduced,
                           const std::vector<std::string>& free, const ModelParams& point,
                           const std::vector<std::vector<double>>& point_runs,
                           const std::vector<ModelParams>& steps,
                           const std::vector<std::vector<double>>& step_runs) {
  const std::size_t nf = sur.features.size(), k = free.size();
  const std::size_t beds = point_runs.size();
  if (beds < 2 || steps.size() != k || step_runs.size() != k * beds ||
      reduced.features.size() != nf)
    throw std::invalid_argument(
        std::string(who) + ": needs two or more runs at the point, one step per free parameter (" +
        std::to_string(steps.size()) + " for " + std::to_string(k) + ") with as many runs each (" +
        std::to_string(step_runs.size()) + " for " + std::to_string(k * beds) + ")");
  FullJacobian out;
  std::vector<std::size_t>& idx = out.idx;
  for (std::size_t f = 0; f < nf; ++f)
    if (sur.features[f].n_fit > 0) idx.push_back(f);
  const std::vector<double> r0 = reduced.simulate(point);
  std::vector<double>& jac = out.jac;
  std::vector<double>& u = out.u;
  jac.assign(idx.size() * k, 0.0);
  u.assign(k, 0.0);
  std::vector<const ParameterInfo*>& info = out.info;
  for (std::size_t c = 0; c < k; ++c) {
    const ParameterInfo& pi = info_of(free[c]);
    info.push_back(&pi);
    u[c] = to_unit(pi, point.*(pi.field));
    const double h = to_unit(pi, steps[c].*(pi.field)) - u[c];
    if (h == 0.0)
      throw std::invalid_argument(std::string(who) + ": the step in " + free[c] +
                                  " does not move it");
    const std::vector<double> rk = reduced.simulate(steps[c]);
    // full minus reduced slope per feature and its noise from the beds' paired differences
    std::vector<double> sl(nf, 0.0), sd(nf, 0.0);
    for (std::size_t f = 0; f < nf; ++f) {
      std::vector<double> d;
      for (std::size_t b = 0; b < beds; ++b) {
        const double x = step_runs[c * beds + b][f] - point_runs[b][f];
        if (std::isfinite(x)) d.push_back(x);
      }
      if (d.size() < 2 || !std::isfinite(rk[f] - r0[f])) continue;
      double m = 0, v = 0;
      for (double x : d) m += x / static_cast<double>(d.size());
      for (double x : d) v += (x - m) * (x - m) / static_cast<double>(d.size() - 1);
      sl[f] = (m - (rk[f] - r0[f])) / h;
      // scatter below 1e-9 sigma is rounding, not a bed's: such a slope is exact
      const double se = std::sqrt(v / static_cast<double>(d.size()));
      sd[f] = se > 1e-9 * sur.features[f].sigma ? se / std::abs(h) : 0.0;
    }
    double smallest = 1.0;
    for (const auto& [kind, factor] : shrink_event_slopes(sur, sl, sd))
      smallest = std::min(smallest, factor);
    out.slope_factor.push_back(smallest);
    for (std::size_t i = 0; i < idx.size(); ++i) {
      const std::size_t f = idx[i];
      const double red = std::isfinite(rk[f] - r0[f]) ? (rk[f] - r0[f]) / h : 0.0;
      const double d = (red + sl[f]) / sur.features[f].sigma;
      jac[i * k + c] = std::isfinite(d) ? d : 0.0;
    }
  }
  return out;
}

}  // namespace

ModelParams gauss_newton_step(const FeatureSet& sur, const FeatureSet& reduced,
                              const std::vector<std::string>& free, const ModelParams& point,
                              const std::vector<std::vector<double>>& point_runs,
                              const std::vector<ModelParams>& steps,
                              const std::vector<std::vector<double>>& step_runs,
                              const ModelParams* from,
                              const std::vector<std::vector<double>>* from_runs, double damping) {
  if ((from == nullptr) != (from_runs == nullptr) || (from_runs && from_runs->empty()))
    throw std::invalid_argument("gauss_newton_step: a start other than the point needs its runs");
  if (!(damping >= 0.0) || !std::isfinite(damping))
    throw std::invalid_argument("gauss_newton_step: the damping must be finite and >= 0, not " +
                                io::format_double(damping));
  const FullJacobian fj =
      full_jacobian("gauss_newton_step", sur, reduced, free, point, point_runs, steps, step_runs);
  const ModelParams& start = from ? *from : point;
  const std::vector<double> m = mean_of_runs(from_runs ? *from_runs : point_runs);
  const auto k = static_cast<Eigen::Index>(free.size());
  std::vector<Eigen::Index> rows;
  for (std::size_t i = 0; i < fj.idx.size(); ++i)
    if (std::isfinite(m[fj.idx[i]])) rows.push_back(static_cast<Eigen::Index>(i));
  Eigen::MatrixXd j(static_cast<Eigen::Index>(rows.size()), k);
  Eigen::VectorXd r(static_cast<Eigen::Index>(rows.size()));
  for (std::size_t a = 0; a < rows.size(); ++a) {
    const auto i = static_cast<std::size_t>(rows[a]);
    const Feature& ft = sur.features[fj.idx[i]];
    r(static_cast<Eigen::Index>(a)) = (ft.observed - m[fj.idx[i]]) / ft.sigma;
    for (Eigen::Index c = 0; c < k; ++c)
      j(static_cast<Eigen::Index>(a), c) = fj.jac[i * free.size() + static_cast<std::size_t>(c)];
  }
  Eigen::VectorXd du;
  if (damping == 0.0) {
    du = j.colPivHouseholderQr().solve(r);
  } else {
    // Marquardt: min |J du - r|^2 + damping * sum_c |J_c|^2 du_c^2, as the least squares of J
    // stacked over the scaled diagonal (the normal equations' conditioning is not squared)
    const auto nr = static_cast<Eigen::Index>(rows.size());
    Eigen::MatrixXd a = Eigen::MatrixXd::Zero(nr + k, k);
    Eigen::VectorXd b = Eigen::VectorXd::Zero(nr + k);
    a.topRows(nr) = j;
    b.head(nr) = r;
    for (Eigen::Index c = 0; c < k; ++c) a(nr + c, c) = std::sqrt(damping) * j.col(c).norm();
    du = a.colPivHouseholderQr().solve(b);
  }
  ModelParams q = start;
  for (Eigen::Index c = 0; c < k; ++c) {
    const ParameterInfo& pi = *fj.info[static_cast<std::size_t>(c)];
    q.*(pi.field) = from_unit(pi, to_unit(pi, start.*(pi.field)) + du(c));
  }
  return q;
}

FullInterval full_intervals(const FeatureSet& sur, const FeatureSet& reduced,
                            const std::vector<std::string>& free, const ModelParams& point,
                            const std::vector<std::vector<double>>& point_runs,
                            const std::vector<ModelParams>& steps,
                            const std::vector<std::vector<double>>& step_runs,
                            const std::vector<double>& noise_cov) {
  const std::size_t nf = sur.features.size(), k = free.size();
  if (noise_cov.size() != nf * nf)
    throw std::invalid_argument("full_intervals: needs a noise covariance over the features");
  const FullJacobian fj =
      full_jacobian("full_intervals", sur, reduced, free, point, point_runs, steps, step_runs);
  const std::vector<std::size_t>& idx = fj.idx;
  const std::vector<double>& jac = fj.jac;
  const std::vector<double>& u = fj.u;
  const std::vector<const ParameterInfo*>& info = fj.info;
  FullInterval out;
  out.beds = static_cast<int>(point_runs.size());
  out.slope_factor = fj.slope_factor;
  const LeastSquaresCovariance cov =
      least_squares_covariance(jac, idx.size(), k, principal_block(noise_cov, nf, idx));
  out.free = free;
  out.unit_value = u;
  out.cov_naive = cov.naive;
  out.cov_sandwich = cov.sandwich;
  out.correlation.assign(k * k, 0.0);
  for (std::size_t c = 0; c < k; ++c) {
    const double vn = cov.naive[c * k + c], vs = std::max(cov.sandwich[c * k + c], 0.0);
    out.value.push_back(point.*(info[c]->field));
    out.scale.push_back(vn > 0 ? std::sqrt(vs / vn) : 1.0);
    const double se = std::sqrt(vs);
    const double z = normal_quantile(0.975);
    out.lo.push_back(from_unit(*info[c], u[c] - z * se));
    out.hi.push_back(from_unit(*info[c], u[c] + z * se));
    for (std::size_t e = 0; e < k; ++e) {
      const double den = std::sqrt(vs * std::max(cov.sandwich[e * k + e], 0.0));
      out.correlation[c * k + e] = c == e ? 1.0 : (den > 0 ? cov.sandwich[c * k + e] / den : 0.0);
    }
  }
  out.done = true;
  return out;
}

ModelParams evaluation_point(const Model& m) {
  ModelParams q = m.params;
  for (const Mechanism& mech : mechanisms())
    if (std::find(m.on.begin(), m.on.end(), mech.name) == m.on.end())
      q.*(mech.parameter.field) = mech.null_value;
  return q;
}

namespace {

/// How far the path of `r` goes from the tested point on `side` (-1, +1) with every free
/// parameter inside its range (normalised units, >= 0).
double path_reach(const FullRidge& r, int side) {
  double reach = std::numeric_limits<double>::infinity();
  for (std::size_t c = 0; c < r.direction.size(); ++c) {
    const double d = side * r.direction[c], u = r.unit_value[c];
    if (d > 0) reach = std::min(reach, (1.0 - u) / d);
    if (d < 0) reach = std::min(reach, -u / d);
  }
  return std::max(reach, 0.0);
}

/// The point of the path of `r` at offset t: `point` with each free parameter moved.
ModelParams path_point(const FullRidge& r, const ModelParams& point, double t) {
  ModelParams q = point;
  for (std::size_t c = 0; c < r.free.size(); ++c) {
    const ParameterInfo& pi = info_of(r.free[c]);
    q.*(pi.field) = from_unit(pi, r.unit_value[c] + t * r.direction[c]);
  }
  return q;
}

}  // namespace

FullRidge ridge_plan(const FullInterval& iv, const std::string& parameter, double reach) {
  const std::size_t k = iv.free.size();
  if (!iv.done || k == 0 || iv.cov_naive.size() != k * k || iv.cov_sandwich.size() != k * k ||
      iv.unit_value.size() != k || !(reach > 1.0))
    throw std::invalid_argument(
        "ridge_plan: needs a done FullInterval with its covariances, and a reach above 1");
  FullRidge r;
  r.parameter = parameter;
  r.beds = iv.beds;
  r.free = iv.free;
  r.unit_value = iv.unit_value;
  r.wald_lo = iv.lo;
  r.wald_hi = iv.hi;
  const auto kk = static_cast<Eigen::Index>(k);
  const Eigen::MatrixXd naive = Eigen::Map<const Eigen::MatrixXd>(iv.cov_naive.data(), kk, kk);
  const Eigen::MatrixXd sand = Eigen::Map<const Eigen::MatrixXd>(iv.cov_sandwich.data(), kk, kk);
  Eigen::VectorXd v;
  double vs = 0;
  if (parameter.empty()) {
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (naive + naive.transpose()));
    v = es.eigenvectors().col(kk - 1);  // the largest eigenvalue: ascending order
    Eigen::Index big = 0;
    v.cwiseAbs().maxCoeff(&big);
    if (v(big) < 0) v = -v;
    r.naive_variance = v.dot(naive * v);
    vs = std::max(v.dot(0.5 * (sand + sand.transpose()) * v), 0.0);
  } else {
    const auto it = std::find(iv.free.begin(), iv.free.end(), parameter);
    if (it == iv.free.end()) {
      std::string names;
      for (const std::string& n : iv.free) names += (names.empty() ? "" : ", ") + n;
      throw std::invalid_argument("profile of " + parameter +
                                  ": not a fitted parameter of the tested point (" + names + ")");
    }
    const auto c = static_cast<Eigen::Index>(it - iv.free.begin());
    // the linearised optimum of the others for each value of it: its column of the covariance
    v = naive.col(c);
    if (!(v.norm() > 0) || !(naive(c, c) > 0))
      throw std::invalid_argument("profile of " + parameter + ": no variance");
    v /= v.norm();
    r.naive_variance = naive(c, c) / (v(c) * v(c));
    vs = std::max(sand(c, c), 0.0) / (v(c) * v(c));
  }
  r.direction.assign(v.data(), v.data() + kk);
  r.sd = std::sqrt(vs);
  r.scale = r.naive_variance > 0 ? std::sqrt(vs / r.naive_variance) : 1.0;
  const double z = normal_quantile(0.975);
  r.threshold = z * z * r.scale * r.scale;
  const double up = path_reach(r, +1), down = path_reach(r, -1);
  r.t = {0.0};
  const double a = z * r.sd;
  for (const double m : {-reach, -1.0, 1.0, reach}) {
    const double t = m < 0 ? -std::min(-m * a, down) : std::min(m * a, up);
    if (std::abs(t) < 1e-9 || !std::isfinite(t)) continue;
    bool dup = false;
    for (const double x : r.t) dup = dup || std::abs(x - t) < 1e-9;
    if (!dup) r.t.push_back(t);
  }
  std::sort(r.t.begin(), r.t.end());
  r.tested = static_cast<std::size_t>(std::find(r.t.begin(), r.t.end(), 0.0) - r.t.begin());
  return r;
}

std::vector<ModelParams> ridge_points(const FullRidge& r, const ModelParams& point) {
  std::vector<ModelParams> out;
  for (const double t : r.t)
    if (t != 0.0) out.push_back(path_point(r, point, t));
  return out;
}

void profile_ridge(FullRidge& r, const std::vector<double>& chi2) {
  const std::size_t n = r.t.size(), k = r.free.size();
  if (chi2.size() != n || n == 0 || r.direction.size() != k || r.wald_lo.size() != k ||
      r.wald_hi.size() != k)
    throw std::invalid_argument("profile_ridge: " + std::to_string(chi2.size()) + " chi2 for " +
                                std::to_string(n) + " offsets, or a plan without its direction");
  r.chi2 = chi2;
  std::size_t best = n;
  for (std::size_t i = 0; i < n; ++i)
    if (std::isfinite(chi2[i]) && (best == n || chi2[i] < chi2[best])) best = i;
  r.chi2_wald.clear();
  for (const double t : r.t) r.chi2_wald.push_back(chi2[r.tested] + t * t / r.naive_variance);
  if (best == n) throw std::invalid_argument("profile_ridge: no finite chi2");
  r.lowest = best;
  auto inside = [&](std::size_t i) {
    return std::isfinite(chi2[i]) && chi2[i] - chi2[best] <= r.threshold;
  };
  // from the lowest point outwards to the first offset above the threshold (`beyond`)
  auto edge = [&](int dir, bool& open, std::size_t& beyond) {
    beyond = n;
    std::size_t i = best;
    for (;;) {
      const bool last = dir > 0 ? i + 1 >= n : i == 0;
      if (last) {
        open = true;
        return r.t[i];
      }
      const std::size_t j = dir > 0 ? i + 1 : i - 1;
      if (!inside(j)) {
        if (!std::isfinite(chi2[j])) return r.t[i];
        beyond = j;
        const double di = chi2[i] - chi2[best], dj = chi2[j] - chi2[best];
        return r.t[i] + (r.threshold - di) / (dj - di) * (r.t[j] - r.t[i]);
      }
      i = j;
    }
  };
  r.open_lo = r.open_hi = false;
  r.t_lo = edge(-1, r.open_lo, r.beyond_lo);
  r.t_hi = edge(+1, r.open_hi, r.beyond_hi);
  r.lo.clear();
  r.hi.clear();
  for (std::size_t c = 0; c < k; ++c) {
    const ParameterInfo& pi = info_of(r.free[c]);
    const double a = from_unit(pi, r.unit_value[c] + r.t_lo * r.direction[c]);
    const double b = from_unit(pi, r.unit_value[c] + r.t_hi * r.direction[c]);
    r.lo.push_back(std::min({r.wald_lo[c], a, b}));
    r.hi.push_back(std::max({r.wald_hi[c], a, b}));
    for (std::size_t i = 0; i < r.refit.size() && i < n; ++i)
      if (r.refit[i].size() == k && inside(i)) {
        r.lo[c] = std::min(r.lo[c], r.refit[i][c]);
        r.hi[c] = std::max(r.hi[c], r.refit[i][c]);
      }
  }
  r.done = true;
}

namespace {

/// `run` of `qs`, split into each point's `beds` runs.
std::vector<std::vector<std::vector<double>>> runs_per_point(const BedRuns& run,
                                                             const std::vector<ModelParams>& qs,
                                                             std::size_t beds, const char* who) {
  const std::vector<std::vector<double>> all = run(qs);
  if (all.size() != qs.size() * beds)
    throw std::logic_error(std::string(who) + ": the runner gave " + std::to_string(all.size()) +
                           " runs for " + std::to_string(qs.size()) + " points");
  std::vector<std::vector<std::vector<double>>> out;
  for (std::size_t i = 0; i < qs.size(); ++i)
    out.emplace_back(all.begin() + static_cast<std::ptrdiff_t>(i * beds),
                     all.begin() + static_cast<std::ptrdiff_t>((i + 1) * beds));
  return out;
}

constexpr double kDamping0 = 0.003;   // gauss_newton_refine's first Marquardt damping
constexpr double kDampingUp = 10.0;   // its rise after a point that fits worse
constexpr double kDampingDown = 3.0;  // and its fall after one that fits better

}  // namespace

GaussNewtonRefit gauss_newton_refine(
    const FeatureSet& sur, const FeatureSet& reduced, const std::vector<std::string>& free,
    const ModelParams& start, const std::vector<std::vector<double>>& runs, double chi2,
    const BedRuns& run, const std::function<double(const std::vector<std::vector<double>>&)>& score,
    int iterations, double step, double small_gain, const std::function<bool(double)>& good_enough,
    int halvings, bool damped) {
  using Runs = std::vector<std::vector<double>>;
  const std::size_t beds = runs.size();
  if (free.empty() || beds < 2 || iterations < 1 || halvings < 1)
    throw std::invalid_argument(
        "gauss_newton_refine: needs free parameters, runs on two or more beds, one or more "
        "iterations and halvings");
  auto each = [&](const std::vector<ModelParams>& qs) {
    return runs_per_point(run, qs, beds, "gauss_newton_refine");
  };
  auto values = [&](const ModelParams& q) {
    std::vector<double> v;
    for (const std::string& n : free) v.push_back(q.*(info_of(n).field));
    return v;
  };
  std::vector<ModelParams> steps;
  for (const std::string& n : free)
    steps.push_back(finite_difference_point(start, info_of(n), step));
  Runs step_runs;
  for (const Runs& x : each(steps)) step_runs.insert(step_runs.end(), x.begin(), x.end());
  GaussNewtonRefit g;
  g.point = start;
  g.runs = runs;
  g.chi2 = chi2;
  double lambda = 0.0;  // the Marquardt damping (damped)
  ModelParams jac_at = start;
  Runs jac_runs = runs;
  for (int it = 0; it < iterations && damped; ++it) {
    if (it > 0) {  // the Jacobian again at the last point
      jac_at = g.point;
      jac_runs = g.runs;
      steps.clear();
      for (const std::string& n : free)
        steps.push_back(finite_difference_point(jac_at, info_of(n), step));
      step_runs.clear();
      for (const Runs& x : each(steps)) step_runs.insert(step_runs.end(), x.begin(), x.end());
    }
    // the step from the last point at the damping; a point that fits worse is tried again at
    // 10 times the damping (from 0.003), up to `halvings` times; after a point that fits
    // better the damping falls by 3 (to 0 below 0.003)
    bool better = false;
    double used = 0.0;
    for (int t = 0; t <= halvings && !better; ++t) {
      const ModelParams q = gauss_newton_step(sur, reduced, free, jac_at, jac_runs, steps,
                                              step_runs, &g.point, &g.runs, lambda);
      if (values(q) == values(g.point)) break;
      Runs q_runs = each({q}).front();
      const double c = score(q_runs);
      used = lambda;
      if (c < g.chi2) {
        better = true;
        const double gain = g.chi2 - c;
        g.point = q;
        g.runs = std::move(q_runs);
        g.chi2 = c;
        ++g.taken;
        lambda = lambda <= kDamping0 ? 0.0 : lambda / kDampingDown;
        if (gain < small_gain && good_enough(g.chi2) && used == 0.0) return g;
      } else {
        lambda = lambda == 0.0 ? kDamping0 : lambda * kDampingUp;
      }
    }
    if (!better) break;
  }
  for (int it = 0; it < iterations && !damped; ++it) {
    ModelParams next =
        gauss_newton_step(sur, reduced, free, start, runs, steps, step_runs, &g.point, &g.runs);
    if (values(next) == values(g.point)) break;
    Runs next_runs = each({next}).front();
    double next_c = score(next_runs);
    if (!(next_c < g.chi2) || (g.chi2 - next_c < small_gain && !good_enough(next_c))) {
      // the step halved, up to `halvings` times while none fits better than the last point
      const ModelParams whole = next;
      double frac = 1.0;
      for (int h = 0; h < halvings; ++h) {
        frac *= 0.5;
        ModelParams half = g.point;
        for (const std::string& n : free) {
          const ParameterInfo& pi = info_of(n);
          half.*(pi.field) = from_unit(pi, (1.0 - frac) * to_unit(pi, g.point.*(pi.field)) +
                                               frac * to_unit(pi, whole.*(pi.field)));
        }
        Runs half_runs = each({half}).front();
        const double half_c = score(half_runs);
        if (half_c < next_c) {
          next = half;
          next_runs = std::move(half_runs);
          next_c = half_c;
        }
        if (next_c < g.chi2) break;
      }
    }
    if (!(next_c < g.chi2)) break;
    const double gain = g.chi2 - next_c;
    g.point = next;
    g.runs = std::move(next_runs);
    g.chi2 = next_c;
    ++g.taken;
    if (gain < small_gain && good_enough(g.chi2)) break;
  }
  return g;
}

void refit_profile(FullRidge& r, std::vector<double>& chi2, const ModelParams& point,
                   const std::vector<std::vector<double>>& along_runs, const FeatureSet& sur,
                   const FeatureSet& reduced,
                   const std::function<double(const std::vector<double>&)>& chi2_of,
                   const BedRuns& run, const ProfileRefitOptions& o,
                   const std::function<void(const std::string&)>& say) {
  const std::size_t beds = static_cast<std::size_t>(std::max(r.beds, 0));
  if (r.parameter.empty() || !r.done || chi2.size() != r.t.size() || beds < 2 ||
      along_runs.size() != (r.t.size() - 1) * beds || o.iterations < 1 || o.beyond < 0)
    throw std::invalid_argument(
        "refit_profile: needs a parameter's done profile, its chi2 and its runs (" +
        std::to_string(along_runs.size()) + " for " + std::to_string(r.t.size()) +
        " offsets), two or more beds, one or more iterations");
  std::vector<std::string> others;
  for (const std::string& n : r.free)
    if (n != r.parameter) others.push_back(n);
  using Runs = std::vector<std::vector<double>>;
  // per offset: the runs of the point that stands for it (the path's, then the refit's), that
  // point, and whether its refit was tried
  std::vector<Runs> at(r.t.size());
  std::vector<ModelParams> stand(r.t.size());
  for (std::size_t i = 0, a = 0; i < r.t.size(); ++i) {
    stand[i] = path_point(r, point, r.t[i]);
    if (i == r.tested) continue;
    at[i].assign(along_runs.begin() + static_cast<std::ptrdiff_t>(a * beds),
                 along_runs.begin() + static_cast<std::ptrdiff_t>((a + 1) * beds));
    ++a;
  }
  std::vector<char> tried(r.t.size(), 0);
  r.chi2_path = chi2;
  r.refit.assign(r.t.size(), {});
  r.refit_steps.assign(r.t.size(), 0);
  r.added_offsets = 0;
  auto each = [&](const std::vector<ModelParams>& qs) {
    return runs_per_point(run, qs, beds, "refit_profile");
  };
  auto score = [&](const Runs& runs) {
    const double c = chi2_of(mean_of_runs(runs));
    return std::isfinite(c) ? c : std::numeric_limits<double>::infinity();
  };
  auto values = [&](const ModelParams& q) {
    std::vector<double> v;
    for (const std::string& n : r.free) v.push_back(q.*(info_of(n).field));
    return v;
  };
  auto offset_text = [](double t) { return io::format_double(std::round(t * 1000) / 1000); };
  // Gauss-Newton steps of the others from the point standing for offset i: the Jacobian from
  // one step each there, then chord steps with it. A step that fits worse, or gains less than
  // a tenth of the threshold and leaves the offset outside, is tried halved too (the better
  // is kept); the refit stops when neither fits better, or when the offset is inside and the
  // last step gained less than a tenth of the threshold.
  auto inside = [&](double c) {
    double lowest = std::numeric_limits<double>::infinity();
    for (const double x : chi2)
      if (std::isfinite(x)) lowest = std::min(lowest, x);
    return c - lowest <= r.threshold;
  };
  auto refine = [&](std::size_t i) {
    tried[i] = 1;
    if (say)
      say("full-scenario test: the profile of " + r.parameter + " refitted at offset " +
          offset_text(r.t[i]) + " (" + std::to_string(others.size()) + " steps, then up to " +
          std::to_string(o.iterations) + " Gauss-Newton points on the same " +
          std::to_string(beds) + " beds)");
    GaussNewtonRefit g =
        gauss_newton_refine(sur, reduced, others, stand[i], at[i], chi2[i], run, score,
                            o.iterations, o.step, 0.1 * r.threshold, inside);
    if (g.taken > 0 && g.chi2 < chi2[i]) {
      chi2[i] = g.chi2;
      r.refit[i] = values(g.point);
      r.refit_steps[i] = g.taken;
      stand[i] = g.point;
      at[i] = std::move(g.runs);
    }
  };
  auto insert = [&](std::size_t pos, double t, const ModelParams& q, const Runs& runs, double c,
                    double c_path) {
    const auto at_pos = [pos](auto& v) { return v.begin() + static_cast<std::ptrdiff_t>(pos); };
    r.t.insert(at_pos(r.t), t);
    chi2.insert(at_pos(chi2), c);
    r.chi2_path.insert(at_pos(r.chi2_path), c_path);
    r.refit.insert(at_pos(r.refit), std::vector<double>{});
    r.refit_steps.insert(at_pos(r.refit_steps), 0);
    tried.insert(at_pos(tried), 0);
    at.insert(at_pos(at), runs);
    stand.insert(at_pos(stand), q);
    if (pos <= r.tested) ++r.tested;
    ++r.added_offsets;
  };
  for (const int side : {-1, +1}) {
    int added = 0;
    for (;;) {
      profile_ridge(r, chi2);
      const std::size_t n = r.t.size();
      const std::size_t beyond = side < 0 ? r.beyond_lo : r.beyond_hi;
      if (beyond < n) {
        if (beyond == r.tested || tried[beyond]) break;  // the tested point is the search's
        refine(beyond);
        continue;
      }
      // open on this side: carry the profile one offset further out, from the point that
      // stands for the outermost offset moved as the path moves
      const std::size_t e = side < 0 ? 0 : n - 1;
      if (!(side < 0 ? r.open_lo : r.open_hi) || e == r.tested || added >= o.beyond) break;
      const std::size_t inner = side < 0 ? e + 1 : e - 1;
      const double reach = path_reach(r, side);
      const double t_new = side * std::min(std::abs(2 * r.t[e] - r.t[inner]), reach);
      if (std::abs(t_new - r.t[e]) < 1e-9) break;  // the range ends there
      const ModelParams straight = path_point(r, point, t_new);
      ModelParams carried = stand[e];
      for (std::size_t c = 0; c < r.free.size(); ++c) {
        const ParameterInfo& pi = info_of(r.free[c]);
        carried.*(pi.field) = r.free[c] == r.parameter
                                  ? straight.*(pi.field)
                                  : from_unit(pi, to_unit(pi, carried.*(pi.field)) +
                                                      (t_new - r.t[e]) * r.direction[c]);
      }
      const bool two = values(carried) != values(straight);
      if (say)
        say("full-scenario test: the profile of " + r.parameter + " carried to offset " +
            offset_text(t_new) + " (the path's point" +
            (two ? " and the last refit moved along it" : "") + " on the same " +
            std::to_string(beds) + " beds)");
      std::vector<ModelParams> starts = {straight};
      if (two) starts.push_back(carried);
      const std::vector<Runs> sr = each(starts);
      const double c_path = score(sr[0]);
      const double c_carried = two ? score(sr[1]) : c_path;
      const std::size_t pos = side < 0 ? 0 : n;
      const bool use_carried = c_carried < c_path;
      insert(pos, t_new, use_carried ? carried : straight, use_carried ? sr[1] : sr[0],
             std::min(c_path, c_carried), c_path);
      if (use_carried) r.refit[pos] = values(carried);
      ++added;
      refine(pos);
    }
  }
  profile_ridge(r, chi2);
}

Diagnosis diagnose_full(const Diagnosis& reduced, const ScenarioRunner& r, const DiagnoseOptions& o,
                        const FullStageOptions& so) {
  const auto t0 = std::chrono::steady_clock::now();
  auto say = [&](const std::string& s) {
    if (o.progress) o.progress(s);
  };
  // The features compared with full runs: the recordings' features, each sigma widened by one
  // replicate's scatter (a full run is one draw of packing and orientation, as a replicate).
  const int beds = std::max(so.search_beds, 1);
  FeatureSet fs = reduced.features;
  fs.discrepancy.reset();
  for (Feature& f : fs.features) {
    const double run = f.sigma_single / std::sqrt(runs_in_mean(f.kind, beds));
    f.sigma = std::hypot(f.sigma, run);
    if (f.n_holdout > 0) f.sigma_holdout = std::hypot(f.sigma_holdout, run);
  }
  fs.notes.push_back(
      beds == 1 ? "full-scenario stage: each feature's sigma includes one replicate's scatter (one "
                  "full run per condition and parameter set)"
                : "full-scenario stage: each feature's sigma includes one replicate's scatter "
                  "divided by sqrt(" +
                      std::to_string(beds) + ") (each parameter set's runs on " +
                      std::to_string(beds) + " soil beds averaged; slides on one plane: 1)");
  FullEvaluator full(fs, r, beds);

  DiagnoseOptions os = o;
  os.exclude.clear();
  for (const Mechanism& m : mechanisms())
    if (!has_counterpart(m.parameter.name)) os.exclude.push_back(m.name);
  os.exclude_reason = "no full-scenario counterpart (the scenarios have no such term)";

  Model user = reduced.initial;
  user.fixed = {"effective_modulus"};
  ModelParams centre = reduced.rounds.front().base.model.params;
  if (reduced.full.done && beds == 1) full.seed(centre, reduced.full.baseline.sim);

  // Full-minus-reduced slopes in one direction from the full runs f0 at a point and fk a step h
  // away and the reduced model's r0 and rk there; each experiment's event-driven slopes (those
  // of event_driven features) shrunk as one pool (shrink_noisy_slopes), the factors appended to
  // `factors` when given.
  auto slopes_of = [&](const std::vector<double>& f0, const std::vector<double>& fk,
                       const std::vector<double>& r0, const std::vector<double>& rk, double h,
                       const std::string& dir, std::vector<FullIteration::SlopeShrink>* factors) {
    std::vector<double> sl(fs.features.size(), 0.0);
    for (std::size_t f = 0; f < fs.features.size(); ++f) {
      const double d = ((fk[f] - f0[f]) - (rk[f] - r0[f])) / h;
      if (std::isfinite(d)) sl[f] = d;
    }
    std::vector<double> noise(fs.features.size());
    for (std::size_t f = 0; f < fs.features.size(); ++f)
      noise[f] = std::sqrt(2.0 / runs_in_mean(fs.features[f].kind, beds)) *
                 fs.features[f].sigma_single / std::abs(h);
    for (const auto& [kind, c] : shrink_event_slopes(fs, sl, noise))
      if (factors) factors->push_back({dir, kind, c});
    return sl;
  };
  std::map<std::string, std::vector<double>> slope_of;  // latest per direction, by name
  // the same slopes without the mechanisms (at the reduced baseline fit, from the scans' runs):
  // the surrogate's cross terms (Discrepancy::slope_null)
  std::map<std::string, std::vector<double>> null_slope_of;
  ModelParams null_point;          // that point
  std::vector<double> null_delta;  // full - reduced there, per feature
  std::vector<Diagnosis> diags;
  FullStage st;

  // The axis scans (scan_mechanism_axes): every candidate with a counterpart, on the full
  // scenarios, from the reduced baseline fit; the lowest point is the first centre.
  {
    const AxisScans sc = scan_mechanism_axes(
        fs, reduced.rounds.front(), centre,
        [&](const std::vector<ModelParams>& ps, const std::string& tag) { return full(ps, tag); },
        say, so.step);
    st.scans = sc.scans;
    st.scan_chosen = sc.chosen;
    centre = sc.centre;
    if (!sc.null_features.empty()) {
      const std::vector<double> r0 = fs.simulate(sc.null_point);
      null_point = sc.null_point;
      null_delta.resize(fs.features.size());
      for (std::size_t f = 0; f < fs.features.size(); ++f)
        null_delta[f] = sc.null_features[f] - r0[f];
      for (std::size_t k = 0; k < sc.null_directions.size(); ++k) {
        const ParameterInfo& i = info_of(sc.null_directions[k]);
        const double h = sc.null_steps[k].*(i.field) - sc.null_point.*(i.field);
        if (h == 0.0) continue;
        null_slope_of[i.name] = slopes_of(sc.null_features, sc.null_step_features[k], r0,
                                          fs.simulate(sc.null_steps[k]), h, i.name, nullptr);
      }
    }
  }
  for (int it = 0; it < so.max_iterations; ++it) {
    FullIteration iter;
    iter.centre = centre;
    const int runs0 = full.runs();
    // directions: the fitted parameters of the user's model and every candidate the first time;
    // later the fitted parameters of the last answer and the mechanisms on at the centre (the
    // other candidates keep their first slope)
    std::vector<std::string> dirs;
    const Model& last = diags.empty() ? user : diags.back().final_fit.model;
    for (const ParameterInfo& i : baseline_parameters())
      if (has_counterpart(i.name)) dirs.push_back(i.name);
    for (const Mechanism& m : mechanisms()) {
      if (!has_counterpart(m.parameter.name)) continue;
      // on in the last answer, or away from its null at this centre (a refit taken as centre)
      const bool on = std::find(last.on.begin(), last.on.end(), m.name) != last.on.end() ||
                      centre.*(m.parameter.field) != m.null_value;
      if (on || it == 0 || !slope_of.count(m.parameter.name)) dirs.push_back(m.parameter.name);
    }
    std::vector<ModelParams> pts = {centre};
    for (const std::string& n : dirs)
      pts.push_back(finite_difference_point(centre, info_of(n), so.step));
    say("full-scenario stage, iteration " + std::to_string(it + 1) +
        ": linearising at the centre in " + std::to_string(dirs.size()) + " directions");
    const std::vector<std::vector<double>> ff = full(pts, "it" + std::to_string(it + 1));
    const std::vector<double> rc = fs.simulate(centre);
    auto dc = std::make_shared<Discrepancy>();
    dc->delta0.assign(fs.features.size(), 0.0);
    std::vector<char> usable(fs.features.size(), 1);
    for (std::size_t f = 0; f < fs.features.size(); ++f) {
      if (std::isfinite(ff[0][f]) && std::isfinite(rc[f]))
        dc->delta0[f] = ff[0][f] - rc[f];
      else
        usable[f] = 0;
    }
    for (std::size_t k = 0; k < dirs.size(); ++k) {
      const ParameterInfo& i = info_of(dirs[k]);
      const double h = pts[k + 1].*(i.field) - centre.*(i.field);
      const std::vector<double> rk = fs.simulate(pts[k + 1]);
      const std::vector<double> sl =
          slopes_of(ff[0], ff[k + 1], rc, rk, h, dirs[k], &iter.event_slope_factor);
      slope_of[i.name] = sl;
    }
    for (const auto& [name, sl] : slope_of) {
      const ParameterInfo& i = info_of(name);
      dc->fields.push_back(i.field);
      dc->centre.push_back(centre.*(i.field));
      dc->slope.push_back(sl);
    }
    // Cross terms with the one mechanism (of those the user's model leaves off) on at the centre:
    // there the slopes are the model's with it, and a first-order surrogate would carry them to
    // its null (on the 5-replicate twin the slide's slope in plasticity, measured at 2.88 J/m^2
    // where plasticity sets the adhesive contact, made plasticity what imitates adhesion on the
    // slide at the baseline without it).
    const Mechanism* on = nullptr;
    int n_on = 0;
    for (const Mechanism& m : mechanisms())
      if (has_counterpart(m.parameter.name) &&
          std::find(user.on.begin(), user.on.end(), m.name) == user.on.end() &&
          centre.*(m.parameter.field) != m.null_value) {
        on = &m;
        ++n_on;
      }
    if (n_on == 1 && !null_delta.empty() && slope_of.count(on->parameter.name)) {
      std::vector<std::vector<double>> there;  // per field of dc, in slope_of's order
      for (const auto& entry : slope_of) {
        const auto found = null_slope_of.find(entry.first);
        there.push_back(found != null_slope_of.end() ? found->second : std::vector<double>{});
      }
      dc->anchor(on->parameter.field, on->null_value, null_point, null_delta, there);
      iter.cross_terms_with = on->name;
    }
    FeatureSet sur = fs;
    int dropped = 0;
    for (std::size_t f = 0; f < sur.features.size(); ++f)
      if (!usable[f]) {
        dropped += sur.features[f].n_fit > 0;
        sur.features[f].n_fit = 0;
        sur.features[f].n_holdout = 0;
      }
    if (dropped)
      sur.notes.push_back(std::to_string(dropped) +
                          " feature(s) left out: the full scenario did not produce them at the "
                          "centre");
    sur.discrepancy = dc;
    sur.notes.push_back(
        "diagnosed on the reduced model corrected to the full scenarios to first "
        "order at iteration " +
        std::to_string(it + 1) + "'s centre" +
        (iter.cross_terms_with.empty()
             ? std::string()
             : ", and anchored without " + iter.cross_terms_with +
                   " at the reduced baseline fit (value and slopes of both points, interpolated "
                   "in its parameter)"));
    iter.chi2_centre = chi2_against(sur, ff[0], false);
    Model mi = user;
    mi.params = centre;
    for (const Mechanism& m : mechanisms())
      if (std::find(mi.on.begin(), mi.on.end(), m.name) == mi.on.end())
        mi.params.*(m.parameter.field) = m.null_value;
    say("full-scenario stage, iteration " + std::to_string(it + 1) + ": full chi2 at the centre " +
        io::format_double(std::round(iter.chi2_centre * 10) / 10) +
        "; diagnosing on the corrected surrogate");
    Diagnosis di = diagnose(sur, mi, os);
    iter.verdict = di.verdict;
    iter.accepted = di.accepted;
    iter.answer = di.final_fit.model.params;
    iter.chi2_surrogate = di.final_fit.chi2;
    // the surrogate's baseline fit (its mechanisms off) runs at every iteration: it is the
    // best candidate for the point without the mechanism in the full-scenario test
    std::vector<ModelParams> at = {iter.answer, di.rounds.front().base.model.params};
    const std::vector<std::vector<double>> fa = full(at, "it" + std::to_string(it + 1) + "_answer");
    iter.chi2_answer = chi2_against(sur, fa[0], false, {&ff[0]});
    iter.chi2_answer_holdout = chi2_against(sur, fa[0], true, {&ff[0]});
    iter.chi2_centre = chi2_against(sur, ff[0], false, {&fa[0]});
    iter.directions = dirs;
    // Nothing accepted, yet a refit whose likelihood ratio passes (unadjusted p < alpha, not
    // pinned): its point runs through the full scenarios too, and becomes the next centre if it
    // fits them better than the answer. Otherwise every centre after a rejection is an answer
    // without the mechanism, and a first-order surrogate linearised there never reaches it.
    ModelParams next = iter.answer;
    double chi2_next = iter.chi2_answer;
    if (di.accepted.empty()) {
      const Refit* bestrf = nullptr;
      for (const Refit& rf : di.rounds.back().refits)
        if (rf.p < o.alpha && !rf.pinned && (!bestrf || rf.lrt > bestrf->lrt)) bestrf = &rf;
      if (bestrf) {
        const std::vector<double> fr =
            full({bestrf->fit.model.params}, "it" + std::to_string(it + 1) + "_refit")[0];
        const double c_r = chi2_against(sur, fr, false, {&ff[0], &fa[0]});
        const double c_a = chi2_against(sur, fa[0], false, {&ff[0], &fr});
        iter.refit_mechanism = bestrf->name;
        iter.refit = bestrf->fit.model.params;
        iter.chi2_refit = c_r;
        if (c_r < c_a) {
          next = bestrf->fit.model.params;
          chi2_next = chi2_against(sur, fr, false, {&ff[0]});
        }
      }
    }
    // Step control (a trust region's rejected step): the surrogate is first-order, and its
    // answer far from the centre can fit the full scenarios worse than the centre (69.0 from a
    // centre at 25.1 on the full twin). Then the point halfway to it (in normalised
    // coordinates) runs too, and is the next centre if it improves on the centre.
    if (!(chi2_next < iter.chi2_centre - 1.0)) {
      ModelParams half = centre;
      for (const ParameterInfo* pi : shared_parameters()) {
        const double a = to_unit(*pi, centre.*(pi->field)), b = to_unit(*pi, next.*(pi->field));
        half.*(pi->field) = from_unit(*pi, 0.5 * (a + b));
      }
      if (key_of(half) != key_of(centre)) {
        const std::vector<double> fh = full({half}, "it" + std::to_string(it + 1) + "_half")[0];
        iter.half = half;
        iter.chi2_half = chi2_against(sur, fh, false, {&ff[0]});
        iter.chi2_centre_half = chi2_against(sur, ff[0], false, {&fh});
        iter.has_half = true;
        if (iter.chi2_half < iter.chi2_centre_half - 1.0) {
          next = half;
          chi2_next = iter.chi2_half;
          iter.chi2_centre = iter.chi2_centre_half;
        }
      }
    }
    iter.runs = full.runs() - runs0;
    say("full-scenario stage, iteration " + std::to_string(it + 1) + ": " + di.verdict +
        "; full chi2 at the answer " + io::format_double(std::round(iter.chi2_answer * 10) / 10) +
        (iter.refit_mechanism.empty()
             ? std::string()
             : "; at the refit with " + iter.refit_mechanism + " " +
                   io::format_double(std::round(iter.chi2_refit * 10) / 10)) +
        (iter.has_half
             ? "; halfway to it " + io::format_double(std::round(iter.chi2_half * 10) / 10)
             : std::string()));
    st.iterations.push_back(iter);
    diags.push_back(std::move(di));
    // The best iteration is the one whose answer fits the full scenarios best (a later one
    // within 1 of it is preferred: it was linearised nearer); the loop goes on while the next
    // centre (the answer, or the refit above) fits them better than this centre by more than 1.
    if (st.best < 0 ||
        iter.chi2_answer < st.iterations[static_cast<std::size_t>(st.best)].chi2_answer + 1.0)
      st.best = it;
    if (!(chi2_next < iter.chi2_centre - 1.0)) break;
    centre = next;
  }
  // A mechanism the surrogate accepted at some iteration is tested on the full scenarios even
  // when the iteration whose answer fits best accepted nothing (the test below compares the
  // best full points with and without it, whichever iteration produced them): the latest such
  // iteration then stands for the stage.
  if (diags[static_cast<std::size_t>(st.best)].accepted.empty())
    for (int k = static_cast<int>(diags.size()) - 1; k >= 0; --k)
      if (!diags[static_cast<std::size_t>(k)].accepted.empty()) {
        st.best = k;
        break;
      }
  const std::size_t b = static_cast<std::size_t>(st.best);
  Diagnosis d = diags[b];
  const FullIteration& bi = st.iterations[b];
  const FeatureSet& sur = d.features;
  // Full-scenario test of what the surrogate accepted: against the best evaluated full point
  // with those mechanisms at their null values.
  st.tested = d.accepted;
  st.n_fit = d.final_fit.n_fit;
  st.n_holdout = d.final_fit.n_holdout;
  st.k_base = static_cast<int>(d.rounds.front().base.free.size());
  // Full-scenario test at the best evaluated full points with and without the accepted
  // mechanisms (the surrogate's answer is one of them, not necessarily the best: its step is
  // first-order, and on the full twin its answer fit at 69.0 where a refit point it was
  // linearised at fit at 25.1). Every evaluated point with the user's mechanisms, the tested
  // ones at their null (without) or away from it (with), and the other candidates at their
  // null counts; ranked by full-scenario chi^2 of the fitted features, among the points that
  // produced every feature the most complete ones did (a failed run does not lower a chi^2).
  const std::vector<double> f_answer = full({bi.answer}, "final")[0];
  auto finite_count = [&](const std::vector<double>& v) {
    int n = 0;
    for (std::size_t f = 0; f < sur.features.size(); ++f)
      n += sur.features[f].n_fit > 0 && std::isfinite(v[f]);
    return n;
  };
  int most = 0;
  for (const auto& [k, v] : full.cache()) most = std::max(most, finite_count(v));
  if (st.tested.empty()) {
    std::vector<std::pair<ModelParams, double>> pts;
    for (const auto& [k, v] : full.cache())
      if (finite_count(v) >= most) pts.push_back({full.params(k), chi2_against(sur, v, false)});
    const std::string m = mechanism_the_full_runs_show(pts, user.on, o.alpha);
    if (!m.empty()) {
      st.tested = {m};
      st.tested_from_full_runs = true;
      say("full-scenario stage: the surrogate named nothing, but the full runs with " + m +
          " fit better than any without it beyond their noise: testing it");
    }
  }
  std::vector<double> f_final = f_answer, f_base;
  st.final_point = bi.answer;
  st.chi2_base = std::numeric_limits<double>::infinity();
  double best_with = std::numeric_limits<double>::infinity();
  if (!st.tested.empty()) {
    for (const auto& [k, v] : full.cache()) {
      if (finite_count(v) < most) continue;
      const ModelParams& q = full.params(k);
      // the tested mechanisms are ones the user's model leaves off (the surrogate's or the full
      // runs' additions), so every added mechanism of q is tested, or q does not count
      const std::vector<std::string> away = added_mechanisms(q, user.on);
      auto is_away = [&](const std::string& n) {
        return std::find(away.begin(), away.end(), n) != away.end();
      };
      const bool others_null = std::all_of(away.begin(), away.end(), [&](const std::string& n) {
        return std::find(st.tested.begin(), st.tested.end(), n) != st.tested.end();
      });
      const bool all_on = std::all_of(st.tested.begin(), st.tested.end(), is_away);
      const bool all_off = std::none_of(st.tested.begin(), st.tested.end(), is_away);
      if (!others_null) continue;
      const double c = chi2_against(sur, v, false);
      if (all_on && c < best_with) {
        best_with = c;
        st.final_point = q;
        f_final = v;
      }
      if (all_off && c < st.chi2_base) {
        st.chi2_base = c;
        st.baseline = q;
        f_base = v;
      }
    }
  }
  st.final_is_answer = key_of(st.final_point) == key_of(bi.answer);
  // The test's runs: both points again on fresh beds, their mean compared with sigmas whose
  // run part is divided by sqrt(beds) (FullStageOptions::test_beds). The search's single runs
  // on the search bed chose them, and stay reported as the search's figures.
  FeatureSet averaged;
  const FeatureSet* ts = &sur;
  if (!st.tested.empty() && !f_base.empty() && so.test_beds > 0) {
    st.chi2_base_search = chi2_against(*ts, f_base, false, {&f_final});
    st.chi2_final_search = chi2_against(*ts, f_final, false, {&f_base});
    say("full-scenario test: the best points with and without " + st.tested.front() +
        " (search chi2 " + io::format_double(std::round(st.chi2_final_search * 10) / 10) + " and " +
        io::format_double(std::round(st.chi2_base_search * 10) / 10) + ") again on " +
        std::to_string(so.test_beds) + " fresh soil beds");
    std::vector<char> same;
    std::vector<std::vector<double>> each;
    std::vector<std::vector<double>> fb =
        full.on_beds({st.baseline, st.final_point}, so.test_beds, "test", &same, &each);
    // the fitted parameters with a full-scenario counterpart: the baseline's and the user's
    // mechanisms', and (with) the tested ones
    auto fitted = [&](bool with) {
      std::vector<std::string> free;
      for (const ParameterInfo& i : baseline_parameters())
        if (has_counterpart(i.name) &&
            std::find(user.fixed.begin(), user.fixed.end(), i.name) == user.fixed.end())
          free.push_back(i.name);
      for (const Mechanism& m : mechanisms())
        if (has_counterpart(m.parameter.name) &&
            (std::find(user.on.begin(), user.on.end(), m.name) != user.on.end() ||
             (with && std::find(st.tested.begin(), st.tested.end(), m.name) != st.tested.end())))
          free.push_back(m.parameter.name);
      return free;
    };
    if (so.polish > 0 && so.test_beds > 1) {
      // Both points polished alike on the test's beds, then run there as the test's points
      // (the same runs: a run's folder is named by its parameter set).
      const auto tb = static_cast<std::ptrdiff_t>(so.test_beds);
      const int before = full.runs();
      FullStage::Polish& pl = st.polish;
      pl.done = true;
      auto on_beds = [&](const std::vector<ModelParams>& qs) {
        std::vector<std::vector<double>> runs;
        full.on_beds(qs, so.test_beds, "test_polish", nullptr, &runs);
        return runs;
      };
      auto polish = [&](ModelParams& q, std::size_t which, bool with,
                        FullStage::Polish::Point& pt) {
        pt.start = q;
        const std::vector<double>& ref = fb[which];
        auto score = [&](const std::vector<std::vector<double>>& runs) {
          const double c = comparable_chi2(sur, mean_of_runs(runs), ref, {&ref});
          return std::isfinite(c) ? c : std::numeric_limits<double>::infinity();
        };
        const std::vector<std::vector<double>> q_runs(
            each.begin() + static_cast<std::ptrdiff_t>(which) * tb,
            each.begin() + static_cast<std::ptrdiff_t>(which + 1) * tb);
        pt.from = score(q_runs);
        const std::vector<std::string> free = fitted(with);
        say("full-scenario test: the point " + std::string(with ? "with " : "without ") +
            st.tested.front() + " polished on the same " + std::to_string(so.test_beds) +
            " beds (" + std::to_string(free.size()) + " steps, up to " + std::to_string(so.polish) +
            " chord points, then up to " + std::to_string(so.polish) +
            " Levenberg-Marquardt points, " + std::to_string(free.size()) +
            " steps at each; and Levenberg-Marquardt alone)");
        // Two paths from the start, the better kept: chord steps (one Jacobian; they go far
        // along a straight valley) and then Levenberg-Marquardt from where they stop (a
        // Jacobian at each point; it follows a bend the chord leaves), and Levenberg-Marquardt
        // alone (the landscape can hold more than one valley, and the two paths end in
        // different ones: on the 3-replicate full twin the point without adhesion reached 48.1
        // by the first and 27.4 by the second)
        auto yes = [](double) { return true; };
        const GaussNewtonRefit chord = gauss_newton_refine(
            sur, fs, free, q, q_runs, pt.from, on_beds, score, so.polish, so.step, 0.5, yes, 3);
        const GaussNewtonRefit then =
            gauss_newton_refine(sur, fs, free, chord.point, chord.runs, chord.chi2, on_beds, score,
                                so.polish, so.step, 0.5, yes, 3, true);
        const GaussNewtonRefit alone =
            gauss_newton_refine(sur, fs, free, q, q_runs, pt.from, on_beds, score, so.polish,
                                so.step, 0.5, yes, 3, true);
        pt.damped_only = alone.chi2 < then.chi2;
        const GaussNewtonRefit& g = pt.damped_only ? alone : then;
        pt.to = g.chi2;
        pt.taken = pt.damped_only ? alone.taken : chord.taken + then.taken;
        pt.taken_lm = g.taken;
        if (pt.taken > 0) q = g.point;
      };
      polish(st.baseline, 0, false, pl.base);
      polish(st.final_point, 1, true, pl.with);
      pl.runs = full.runs() - before;
      auto r1 = [](double v) { return io::format_double(std::round(v * 10) / 10); };
      say("full-scenario test: polished: without " + r1(pl.base.from) + " -> " + r1(pl.base.to) +
          " (" + std::to_string(pl.base.taken) + " points), with " + r1(pl.with.from) + " -> " +
          r1(pl.with.to) + " (" + std::to_string(pl.with.taken) + " points)");
      if (pl.base.taken > 0 || pl.with.taken > 0)
        fb = full.on_beds({st.baseline, st.final_point}, so.test_beds, "test", &same, &each);
    }
    // from here on, each feature's scatter is at least the test's runs' (ScatterCheck)
    FeatureSet sur_t = sur, recorded_t = reduced.features;
    std::vector<double> noise;  // the search's noise covariance (search_noise_covariance)
    if (so.test_beds > 1) {
      st.scatter = check_scatter(sur, each, so.test_beds);
      widen_scatter(sur_t, st.scatter);
      widen_scatter(recorded_t, st.scatter);
      const auto widest =
          std::max_element(st.scatter.rows.begin(), st.scatter.rows.end(),
                           [](const auto& x, const auto& y) { return x.factor < y.factor; });
      if (st.scatter.widened() > 0)
        say("full-scenario test: " + std::to_string(st.scatter.widened()) + " of " +
            std::to_string(st.scatter.rows.size()) +
            " features' sigmas widened to the runs' scatter on the fresh beds (most: " +
            sur.features[widest->feature].condition + ", " + sur.features[widest->feature].name +
            ", x" + io::format_double(std::round(widest->factor * 100) / 100) + ")");
      st.bed = bed_effect(sur_t, recorded_t, d.final_fit, each, so.test_beds, beds, &noise);
    }
    if (so.test_beds > 1 && so.intervals) {
      // the test point's full-scenario intervals: a step in each of its fitted parameters on
      // the same fresh beds
      const std::vector<std::string> free = fitted(true);
      std::vector<ModelParams> steps;
      for (const std::string& n : free)
        steps.push_back(finite_difference_point(st.final_point, info_of(n), so.step));
      say("full-scenario test: the slopes at the point with " + st.tested.front() + " in " +
          std::to_string(free.size()) + " directions on the same " + std::to_string(so.test_beds) +
          " beds (its intervals)");
      std::vector<std::vector<double>> step_runs;
      const int before = full.runs();
      full.on_beds(steps, so.test_beds, "test_slopes", nullptr, &step_runs);
      const auto tb = static_cast<std::ptrdiff_t>(so.test_beds);
      st.interval =
          full_intervals(sur_t, fs, free, st.final_point,
                         std::vector<std::vector<double>>(each.begin() + tb, each.begin() + 2 * tb),
                         steps, step_runs, noise);
      st.interval.runs = full.runs() - before;
      // its profiles, on the same beds again: along the least determined combination, then
      // each parameter the user asked for, each in its own batch (so that a run's folder is
      // the same whichever profiles are asked for, and reused)
      std::vector<std::string> along_what;
      if (so.ridge) along_what.push_back("");
      for (const std::string& n : so.profile) along_what.push_back(n);
      for (const std::string& what : along_what) {
        FullRidge rp = ridge_plan(st.interval, what);
        const std::vector<ModelParams> along = ridge_points(rp, st.final_point);
        say("full-scenario test: the profile " +
            (what.empty() ? "along the least determined combination of the point's parameters"
                          : "of " + what) +
            ", " + std::to_string(along.size()) + " points on the same " +
            std::to_string(so.test_beds) + " beds");
        const int before_ridge = full.runs();
        std::vector<std::vector<double>> along_runs;
        const std::vector<std::vector<double>> means =
            full.on_beds(along, so.test_beds, what.empty() ? "test_ridge" : "test_profile_" + what,
                         nullptr, &along_runs);
        const std::vector<double>& at_point = fb[1];
        std::vector<const std::vector<double>*> all = {&at_point};
        for (const std::vector<double>& m : means) all.push_back(&m);
        std::vector<double> chi2;
        std::size_t next = 0;
        for (const double t : rp.t)
          chi2.push_back(chi2_against(sur_t, t == 0.0 ? at_point : means[next++], false, all));
        profile_ridge(rp, chi2);
        rp.runs = full.runs() - before_ridge;
        if (so.refit && !what.empty()) {
          const int before_refit = full.runs();
          ProfileRefitOptions ro;
          ro.iterations = so.refit_iterations;
          ro.beyond = so.refit_beyond;
          ro.step = so.step;
          // comparable only on the same features: a refit run that lost one is not used
          auto chi2_of = [&](const std::vector<double>& m) {
            return comparable_chi2(sur_t, m, at_point, all);
          };
          auto on_beds = [&](const std::vector<ModelParams>& qs) {
            std::vector<std::vector<double>> runs;
            full.on_beds(qs, so.test_beds, "test_refit_" + what, nullptr, &runs);
            return runs;
          };
          refit_profile(rp, chi2, st.final_point, along_runs, sur_t, fs, chi2_of, on_beds, ro, say);
          rp.refit_runs = full.runs() - before_refit;
        }
        st.ridges.push_back(rp);
      }
    }
    f_base = fb[0];
    f_final = fb[1];
    averaged = averaged_over_runs(sur_t, so.test_beds, &same, beds);
    ts = &averaged;
    st.test_beds = so.test_beds;
    // the parameter sets the user asked for, on the same beds, scored beside the two points;
    // with each point's own scatter, from the test's sigmas without the check
    const FeatureSet unchecked = averaged_over_runs(sur, so.test_beds, &same, beds);
    for (const auto& [name, model] : so.evaluate) {
      FullEvaluation ev;
      ev.name = name;
      ev.params = evaluation_point(model);
      say("full-scenario test: the given parameter set " + name + " on the same " +
          std::to_string(so.test_beds) + " beds");
      const int before_ev = full.runs();
      std::vector<std::vector<double>> ev_runs;
      const std::vector<double> m =
          full.on_beds({ev.params}, so.test_beds, "test_evaluate", nullptr, &ev_runs)[0];
      ev.runs = full.runs() - before_ev;
      ev.chi2 = chi2_against(averaged, m, false, {&f_final, &f_base});
      ev.chi2_holdout = chi2_against(averaged, m, true, {&f_final, &f_base});
      ev.chi2_search_sigmas = chi2_against(sur_t, m, false, {&f_final});
      ev.chi2_point_search_sigmas = chi2_against(sur_t, f_final, false, {&m});
      // against the tested point on the features all three produced (as ev.chi2)
      ev.dof = st.interval.done ? static_cast<int>(st.interval.free.size())
                                : st.k_base + static_cast<int>(st.tested.size());
      ev.lr = std::max(ev.chi2 - chi2_against(averaged, f_final, false, {&m, &f_base}), 0.0);
      ev.p_joint = chi2_upper(ev.lr, ev.dof);
      if (so.test_beds > 1) {
        const auto tb = static_cast<std::ptrdiff_t>(so.test_beds);
        ev.deviance_own = own_scatter_deviance(unchecked, sur, ev_runs, {&f_final, &f_base});
        ev.deviance_point_own = own_scatter_deviance(
            unchecked, sur,
            std::vector<std::vector<double>>(each.begin() + tb, each.begin() + 2 * tb),
            {&m, &f_base});
        ev.lr_own = std::max(ev.deviance_own - ev.deviance_point_own, 0.0);
        ev.p_joint_own = chi2_upper(ev.lr_own, ev.dof);
        ev.own_scatter = true;
      }
      st.evaluations.push_back(ev);
    }
  }
  if (!f_base.empty()) st.chi2_base = chi2_against(*ts, f_base, false, {&f_final});
  std::vector<const std::vector<double>*> with_base;
  if (!f_base.empty()) with_base.push_back(&f_base);
  st.chi2_final = chi2_against(*ts, f_final, false, with_base);
  st.chi2_final_holdout = chi2_against(*ts, f_final, true, with_base);
  if (!st.tested.empty() && !f_base.empty()) {
    const int k_new = st.k_base + static_cast<int>(st.tested.size());
    st.lrt = std::max(st.chi2_base - st.chi2_final, 0.0);
    st.p = st.tested.size() == 1 && mechanism(st.tested.front()).on_boundary
               ? chibar2_p(st.lrt)
               : chi2_upper(st.lrt, static_cast<double>(st.tested.size()));
    st.d_aicc = aicc(st.chi2_final, k_new, st.n_fit) - aicc(st.chi2_base, st.k_base, st.n_fit);
    st.d_bic = bic(st.chi2_final, k_new, st.n_fit) - bic(st.chi2_base, st.k_base, st.n_fit);
    st.chi2_base_holdout = chi2_against(*ts, f_base, true, {&f_final});
    std::vector<double> za(ts->features.size(), std::numeric_limits<double>::quiet_NaN()), zb(za);
    for (std::size_t f = 0; f < ts->features.size(); ++f) {
      const Feature& ft = ts->features[f];
      if (ft.n_holdout == 0) continue;
      za[f] = (ft.observed_holdout - f_base[f]) / ft.sigma_holdout;
      zb[f] = (ft.observed_holdout - f_final[f]) / ft.sigma_holdout;
    }
    // the held-out noise here is a replicate's and the runs' mean's: draws of packing and
    // orientation, with the replicates' correlation
    const GainInterval hg = paired_gain(za, zb, feature_correlation(*ts));
    st.holdout_gain = hg.gain;
    st.holdout_sd = hg.sd;
    st.holdout_lo = hg.lo;
    st.holdout_hi = hg.hi;
    auto f3 = [](double v) { return io::format_double(std::round(v * 1000) / 1000); };
    if (!(st.p < o.alpha))
      st.reasons.push_back("full-scenario likelihood-ratio p " + f3(st.p) + " >= " + f3(o.alpha));
    if (!(st.d_aicc <= -4.0 || st.d_bic <= -6.0))
      st.reasons.push_back("full-scenario information criteria do not improve enough (dAICc " +
                           f3(st.d_aicc) + ", dBIC " + f3(st.d_bic) + ")");
    if (hg.n > 0 && !(st.holdout_lo > 0.0))
      st.reasons.push_back("full-scenario held-out fit does not improve beyond its noise (gain " +
                           f3(st.holdout_gain) + ", 95 % interval " + f3(st.holdout_lo) + " to " +
                           f3(st.holdout_hi) + ")");
    st.accepted = st.reasons.empty();
  }
  // the full-scenario check of the answer (FullCheck): baseline and answer, against the
  // surrogate's predictions at the same parameters
  FullCheck& c = d.full;
  c = FullCheck{};
  c.done = true;
  c.preset = r.preset;
  c.params = r.params;
  const std::vector<double> f_b0 =
      f_base.empty() ? full({d.rounds.front().base.model.params}, "null")[0] : f_base;
  c.baseline = full_side(*ts, f_b0, d.rounds.front().base.sim);
  c.baseline.overrides =
      scenario_overrides(f_base.empty() ? d.rounds.front().base.model.params : st.baseline);
  c.final_side =
      full_side(*ts, f_final, st.final_is_answer ? d.final_fit.sim : sur.simulate(st.final_point));
  c.final_side.overrides = scenario_overrides(st.final_point);
  c.fit_improved = c.final_side.chi2_fit < c.baseline.chi2_fit;
  c.holdout_improved = c.final_side.chi2_holdout < c.baseline.chi2_holdout;
  c.notes = full.notes;
  // what was asked for but needs the test (or its intervals) that did not run here
  {
    const std::string why = st.tested.empty() ? "no mechanism was tested"
                            : st.test_beds == 0
                                ? "the test ran on the search's runs (--test-beds 0)"
                                : "the intervals were not computed";
    std::vector<std::string> skipped;
    if (!so.evaluate.empty() && st.evaluations.empty())
      skipped.push_back(
          "--evaluate did not run: it scores the given sets on the test's beds, and " + why);
    if (!so.profile.empty() && !st.interval.done)
      skipped.push_back("--profile did not run: it needs the tested point's intervals, and " + why);
    for (const std::string& n : skipped) {
      say(n);
      c.notes.push_back(n);
    }
  }
  c.notes.push_back(
      "\"reduced\" columns are the corrected surrogate's predictions; effective_modulus is held at "
      "the reduced baseline fit's value (no counterpart in the scenarios)");
  auto r1 = [](double v) { return io::format_double(std::round(v * 10) / 10); };
  c.sentence = "full scenarios (" + r.preset + ", " + r.params + "), " +
               std::to_string(st.iterations.size()) + " iteration(s): chi2 fitted " +
               r1(c.baseline.chi2_fit) + " -> " + r1(c.final_side.chi2_fit) + " (" +
               std::to_string(c.final_side.n_fit) + " features), held-out " +
               r1(c.baseline.chi2_holdout) + " -> " + r1(c.final_side.chi2_holdout) + " (" +
               std::to_string(c.final_side.n_holdout) + ")";
  if (!st.tested.empty())
    c.sentence += st.accepted ? "; full-scenario LRT " + r1(st.lrt) + ", held-out gain " +
                                    r1(st.holdout_gain) + ": confirmed"
                              : "; NOT confirmed on the full scenarios: " + st.reasons.front();
  auto g3 = [](double v) { return io::format_double(std::round(v * 1000) / 1000); };
  if (!st.tested.empty() && !st.accepted) {
    d.verdict = st.tested_from_full_runs
                    ? "Nothing confirmed: the full runs' best point with " + st.tested.front() +
                          " fails the full-scenario test; the corrected surrogate: " + d.verdict
                    : "Nothing confirmed: the corrected surrogate's answer (" + d.verdict +
                          ") fails on the full scenarios";
    d.accepted.clear();
  } else if (st.accepted) {
    // the value is the best full-scenario point's; the surrogate's refit and interval follow
    std::string v = "Missing:";
    for (std::size_t i = 0; i < st.tested.size(); ++i) {
      const Mechanism& m = mechanism(st.tested[i]);
      std::string ci;  // the full scenarios' interval at the point (FullInterval)
      for (std::size_t k = 0; k < st.interval.free.size(); ++k)
        if (st.interval.done && st.interval.free[k] == m.parameter.name)
          ci = " [" + g3(st.interval.lo[k]) + ", " + g3(st.interval.hi[k]) + "]";
      v += (i ? "; " : " ") + m.name + " (" + m.parameter.name + " = " +
           g3(st.final_point.*(m.parameter.field)) + ci + " " + m.parameter.unit + ")";
    }
    v += " on the full scenarios, with static_friction " + g3(st.final_point.static_friction) +
         ", restitution " + g3(st.final_point.restitution) + ", plasticity_ratio " +
         g3(st.final_point.plasticity_ratio) +
         (st.tested_from_full_runs
              ? "; named by the full runs (the corrected surrogate named nothing: its baseline "
                "without it fits better than any full run without it)"
              : "; the corrected surrogate's refit: " + d.verdict.substr(d.verdict.find(':') + 2));
    d.verdict = v;
    d.accepted = st.tested;
  }
  // the tested mechanisms' surrogate intervals with the search bed's effect (BedEffect), when it
  // widens them (a scale below 1 leaves them, and the report's table says so)
  if (st.bed.done) {
    std::string s;
    for (const std::string& n : st.tested) {
      const Mechanism& m = mechanism(n);
      for (std::size_t i = 0; i < st.bed.free.size(); ++i)
        if (st.bed.free[i] == m.parameter.name && st.bed.scale[i] > 1.0)
          s += (s.empty() ? "" : "; ") + m.parameter.name + " [" + g3(st.bed.lo_bed[i]) + ", " +
               g3(st.bed.hi_bed[i]) + "] " + m.parameter.unit + " (x" + g3(st.bed.scale[i]) + ")";
    }
    if (!s.empty())
      d.verdict += "; the surrogate's 95 % interval with the search bed's effect: " + s;
  }
  if (st.interval.done) {
    std::string s;
    for (std::size_t i = 0; i < st.interval.free.size(); ++i) {
      const ParameterInfo& pi = info_of(st.interval.free[i]);
      s += (i ? ", " : "") + pi.name + " " + g3(st.interval.value[i]) + " [" +
           g3(st.interval.lo[i]) + ", " + g3(st.interval.hi[i]) + "]" +
           (pi.unit == "-" ? "" : " " + pi.unit);
    }
    d.verdict += "; the full scenarios' 95 % intervals at the tested point (slopes on " +
                 std::to_string(st.interval.beds) + " fresh beds): " + s;
  }
  for (const FullRidge& rg : st.ridges) {
    // the direction in words, where the lowest point along it lies when it is not the tested
    // point, and the parameters the profile moved beyond their Wald intervals
    std::string s, dir, at;
    for (std::size_t i = 0; i < rg.free.size(); ++i) {
      const ParameterInfo& pi = info_of(rg.free[i]);
      const std::string unit = pi.unit == "-" ? "" : " " + pi.unit;
      if (std::abs(rg.direction[i]) >= 0.1) {
        dir += (dir.empty() ? "" : ", ") + pi.name + " " + (rg.direction[i] > 0 ? "+" : "") +
               g3(rg.direction[i]);
        at += (at.empty() ? "" : ", ") + pi.name + " " +
              g3(from_unit(pi, rg.unit_value[i] + rg.t[rg.lowest] * rg.direction[i])) + unit;
      }
      const bool lo_open = rg.open_lo && rg.lo[i] < rg.wald_lo[i];
      const bool hi_open = rg.open_hi && rg.hi[i] > rg.wald_hi[i];
      const bool wider = rg.lo[i] < rg.wald_lo[i] - 1e-12 || rg.hi[i] > rg.wald_hi[i] + 1e-12;
      if (!wider) continue;
      s += (s.empty() ? "" : ", ") + pi.name + " [" + (lo_open ? "<= " : "") + g3(rg.lo[i]) + ", " +
           (hi_open ? ">= " : "") + g3(rg.hi[i]) + "]" + unit;
    }
    d.verdict += (rg.parameter.empty() ? "; along their least determined combination ("
                                       : "; along the profile of " + rg.parameter + " (") +
                 dir + ") the full runs" +
                 (rg.lowest == rg.tested
                      ? ""
                      : " fit best at " + at + " (chi2 " + r1(rg.chi2[rg.lowest]) + " against " +
                            r1(rg.chi2[rg.tested]) + " at the tested point),") +
                 (s.empty() ? " widen no interval" : " widen: " + s);
  }
  for (const FullEvaluation& ev : st.evaluations)
    d.verdict +=
        "; the given parameter set " + ev.name + " fits the test's beds at chi2 " + r1(ev.chi2) +
        " (held-out " + r1(ev.chi2_holdout) + ") against " + r1(st.chi2_final) + " (" +
        r1(st.chi2_final_holdout) + ") at the tested point: likelihood ratio " + r1(ev.lr) +
        ", p " + io::format_double(std::round(ev.p_joint * 1e4) / 1e4) + " for " +
        std::to_string(ev.dof) + " parameters (" + (ev.p_joint < 0.05 ? "outside" : "inside") +
        " the joint 95 % region" +
        (ev.own_scatter ? "; with each point's own scatter on the beds " + r1(ev.lr_own) + ", p " +
                              io::format_double(std::round(ev.p_joint_own * 1e4) / 1e4) + ", " +
                              (ev.p_joint_own < 0.05 ? "outside" : "inside")
                        : std::string()) +
        ")";
  for (const auto& [k, v] : full.cache()) st.points.push_back({k, v});
  st.done = true;
  st.runs = full.runs();
  c.runs = st.runs;
  st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  c.seconds = st.seconds;
  d.stage = st;
  d.corrected = true;
  d.correction = d.features.discrepancy ? d.features.discrepancy->delta0 : std::vector<double>{};
  d.uncorrected_verdict = reduced.verdict;
  d.uncorrected_full = reduced.full;
  return d;
}

Diagnosis diagnose_with_full_scenarios(Diagnosis d, const ScenarioRunner& r,
                                       const DiagnoseOptions& o, const FullStageOptions& so,
                                       bool correct, const ReposeOptions& ro) {
  // bed 0 is the scenarios' default (seed 1), so beds 0, 1, ... would repeat it
  if (so.search_beds > 1 && r.bed <= 0)
    throw std::invalid_argument("--search-beds " + std::to_string(so.search_beds) +
                                " needs a search bed seed above 0 (--search-bed): bed 0 is the "
                                "scenarios' default, seed 1, which the next bed would repeat");
  ScenarioRunner rr = r;
  rr.work = r.work / "reduced";
  check_with_full_scenarios(d, rr);
  bool all_faithful = true;
  for (const FullKindFit& k : d.full.baseline.kinds) all_faithful = all_faithful && faithful(k);
  if (!all_faithful && correct) {
    if (o.progress)
      o.progress(
          "the reduced model is not faithful to the full scenarios at the baseline fit: "
          "diagnosing on the full scenarios (first-order corrected surrogate)");
    rr.work = r.work / "stage";
    d = diagnose_full(d, rr, o, so);
  }
  rr.work = r.work / "repose";
  check_repose(d, rr, ro);
  return d;
}

}  // namespace seedsim::diag
