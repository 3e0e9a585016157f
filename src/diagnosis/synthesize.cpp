#include "diagnosis/synthesize.h"

#include <toml++/toml.h>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

#include "common/error.h"
#include "common/toml_file.h"
#include "diagnosis/mechanisms.h"

namespace seedsim::diag {

namespace {

double quantise(double v, double q) {
  return q > 0 ? std::round(v / q) * q : v;
}

struct Rng {
  std::mt19937_64 g;
  explicit Rng(unsigned s) : g(s) {}
  double normal() { return std::normal_distribution<double>(0.0, 1.0)(g); }
  double uniform() { return std::uniform_real_distribution<double>(0.0, 1.0)(g); }
};

}  // namespace

RecordingSet synthesize(const TwinSpec& spec) {
  const MeasurementModel& mm = spec.measurement;
  Rng rng(spec.seed);
  RecordingSet set;
  set.name = spec.name;
  set.seed = "horse_tooth";
  set.seed_mass_g = spec.seed_mass * 1e3;
  auto replicate = [&](ModelParams& p, SeedSpec& s) {
    p = spec.truth;
    s = seed_from_mass(spec.seed_mass * (1.0 + mm.mass_scatter * rng.normal()));
    s.radius *= 1.0 + mm.radius_scatter * rng.normal();
    p.effective_modulus *= 1.0 + mm.modulus_scatter * rng.normal();
  };
  int file_no = 0;
  for (const CompressionPlan& c : spec.compression) {
    ++file_no;
    for (int t = 1; t <= c.replicates; ++t) {
      ModelParams p;
      SeedSpec s;
      replicate(p, s);
      Recording r;
      r.kind = Kind::compression;
      r.trial = t;
      r.probe_speed_mm_s = c.speed * 1e3;
      r.max_depth_mm = c.depth * 1e3;
      r.file = "compression_" + std::to_string(file_no) + "_" + std::to_string(t) + ".csv";
      // probe path: 0.2 mm above first touch, down to the depth, back up to 0.5 mm above
      const double start = -2e-4, end = -5e-4;
      const double total = (c.depth - start) + (c.depth - end);
      const double duration = total / c.speed;
      const int n = static_cast<int>(duration * mm.sample_rate) + 1;
      std::vector<double> time, disp;
      for (int i = 0; i < n; ++i) {
        const double tt = i / mm.sample_rate;
        const double travel = tt * c.speed;
        const double d =
            travel <= c.depth - start ? start + travel : c.depth - (travel - (c.depth - start));
        time.push_back(tt);
        disp.push_back(quantise(d, 1e-6));  // encoder: 1 um
      }
      const std::vector<double> f = simulate_compression(p, s, time, disp);
      for (int i = 0; i < n; ++i) {
        if (i > 5 && rng.uniform() < mm.missing_fraction) continue;
        const std::size_t k = static_cast<std::size_t>(i);
        r.time.push_back(time[k]);
        r.displacement.push_back(disp[k]);
        r.force.push_back(
            quantise(f[k] + mm.force_offset + mm.force_noise * rng.normal(), mm.force_quantum));
      }
      set.recordings.push_back(std::move(r));
    }
  }
  for (const DropPlan& dp : spec.drop) {
    for (int t = 1; t <= dp.replicates; ++t) {
      ModelParams p;
      SeedSpec s;
      replicate(p, s);
      Recording r;
      r.kind = Kind::drop;
      r.trial = t;
      r.drop_height_mm = dp.height * 1e3;
      r.frame_rate_hz = mm.frame_rate;
      char name[64];
      std::snprintf(name, sizeof name, "drop_h%d_%d.csv", static_cast<int>(dp.height * 1e3 + 0.5),
                    t);
      r.file = name;
      const int n = static_cast<int>(dp.duration * mm.frame_rate) + 1;
      std::vector<double> times;
      for (int i = 0; i < n; ++i) times.push_back(i / mm.frame_rate);
      const double h = dp.height + mm.release_jitter * rng.normal();
      const double vx = mm.release_vx + mm.release_vx_scatter * rng.normal();
      const DropTrajectory d = simulate_drop(p, s, h, vx, times);
      const double x_cam = 0.01 * rng.uniform();  // camera origin
      for (int i = 0; i < n; ++i) {
        if (i > 5 && rng.uniform() < mm.missing_fraction) continue;
        const std::size_t k = static_cast<std::size_t>(i);
        r.time.push_back(times[k]);
        r.x.push_back(quantise(d.x[k] + x_cam + mm.pixel_noise * rng.normal(), mm.pixel));
        r.z.push_back(quantise(d.z[k] + mm.pixel_noise * rng.normal(), mm.pixel));
      }
      set.recordings.push_back(std::move(r));
    }
  }
  file_no = 0;
  for (const SlidePlan& sp : spec.slide) {
    ++file_no;
    Recording r;
    r.kind = Kind::slide;
    r.tilt_rate_deg_s = sp.tilt_rate;
    r.file = spec.slide.size() == 1 ? "slide.csv" : "slide_" + std::to_string(file_no) + ".csv";
    for (int t = 1; t <= sp.trials; ++t) {
      ModelParams p;
      SeedSpec s;
      replicate(p, s);
      r.trials.push_back(t);
      r.angle_deg.push_back(
          quantise(simulate_slide(p, s) + mm.angle_noise * rng.normal(), mm.angle_quantum));
    }
    set.recordings.push_back(std::move(r));
  }
  return set;
}

TwinSpec read_twin_spec(const std::filesystem::path& file) {
  const toml::table root = parse_toml_file(file);
  TwinSpec s;
  auto num = [&](const toml::node& n, const std::string& key) {
    const auto v = n.value<double>();
    if (!v) throw InputError(file, n.source().begin.line, key + ": expected a number");
    return *v;
  };
  auto positive_int = [&](const toml::node& n, const std::string& key) {
    const auto v = n.value<std::int64_t>();
    if (!v || *v < 1 || !n.is_integer())
      throw InputError(file, n.source().begin.line, key + ": expected a whole number >= 1");
    return static_cast<int>(*v);
  };
  for (const auto& [k, node] : root) {
    const std::string key(k.str());
    const std::size_t line = node.source().begin.line;
    if (key == "experiment") {
      for (const auto& [kk, n] : *node.as_table()) {
        const std::string e(kk.str());
        if (e == "name") {
          s.name = n.value<std::string>().value_or("twin");
        } else if (e == "seed_mass_g") {
          s.seed_mass = num(n, e) * 1e-3;
        } else if (e == "noise_seed") {
          s.seed = static_cast<unsigned>(positive_int(n, e));
        } else {
          throw InputError(file, n.source().begin.line, "unknown key 'experiment." + e + "'");
        }
      }
    } else if (key == "truth") {
      std::vector<ParameterInfo> all = baseline_parameters();
      for (const Mechanism& m : mechanisms()) all.push_back(m.parameter);
      for (const auto& [kk, n] : *node.as_table()) {
        const std::string e(kk.str());
        const auto it = std::find_if(all.begin(), all.end(), [&](auto& p) { return p.name == e; });
        if (it == all.end())
          throw InputError(file, n.source().begin.line, "unknown truth parameter '" + e + "'");
        s.truth.*(it->field) = num(n, e);
      }
    } else if (key == "measurement") {
      MeasurementModel& m = s.measurement;
      const std::vector<std::pair<std::string, std::pair<double*, double>>> keys = {
          {"force_noise_N", {&m.force_noise, 1}},
          {"force_offset_N", {&m.force_offset, 1}},
          {"force_quantum_N", {&m.force_quantum, 1}},
          {"sample_rate_hz", {&m.sample_rate, 1}},
          {"pixel_mm", {&m.pixel, 1e-3}},
          {"pixel_noise_mm", {&m.pixel_noise, 1e-3}},
          {"frame_rate_hz", {&m.frame_rate, 1}},
          {"missing_fraction", {&m.missing_fraction, 1}},
          {"mass_scatter", {&m.mass_scatter, 1}},
          {"radius_scatter", {&m.radius_scatter, 1}},
          {"modulus_scatter", {&m.modulus_scatter, 1}},
          {"release_jitter_mm", {&m.release_jitter, 1e-3}},
          {"release_vx_m_s", {&m.release_vx, 1}},
          {"release_vx_scatter_m_s", {&m.release_vx_scatter, 1}},
          {"angle_noise_deg", {&m.angle_noise, 1}},
          {"angle_quantum_deg", {&m.angle_quantum, 1}}};
      for (const auto& [kk, n] : *node.as_table()) {
        const std::string e(kk.str());
        const auto it =
            std::find_if(keys.begin(), keys.end(), [&](auto& p) { return p.first == e; });
        if (it == keys.end())
          throw InputError(file, n.source().begin.line, "unknown key 'measurement." + e + "'");
        const double v = num(n, e);
        if (v < 0) throw InputError(file, n.source().begin.line, e + " is negative");
        *it->second.first = v * it->second.second;
      }
    } else if (key == "compression" || key == "drop" || key == "slide") {
      const toml::array* a = node.as_array();
      if (!a) throw InputError(file, line, key + ": expected [[" + key + "]] tables");
      for (const toml::node& e : *a) {
        const toml::table& t = *e.as_table();
        if (key == "compression") {
          CompressionPlan c;
          for (const auto& [kk, n] : t) {
            const std::string f(kk.str());
            if (f == "depth_mm")
              c.depth = num(n, f) * 1e-3;
            else if (f == "speed_mm_s")
              c.speed = num(n, f) * 1e-3;
            else if (f == "replicates")
              c.replicates = positive_int(n, f);
            else
              throw InputError(file, n.source().begin.line, "unknown key 'compression." + f + "'");
          }
          s.compression.push_back(c);
        } else if (key == "drop") {
          DropPlan d;
          for (const auto& [kk, n] : t) {
            const std::string f(kk.str());
            if (f == "height_mm")
              d.height = num(n, f) * 1e-3;
            else if (f == "duration_s")
              d.duration = num(n, f);
            else if (f == "replicates")
              d.replicates = positive_int(n, f);
            else
              throw InputError(file, n.source().begin.line, "unknown key 'drop." + f + "'");
          }
          s.drop.push_back(d);
        } else {
          SlidePlan sl;
          for (const auto& [kk, n] : t) {
            const std::string f(kk.str());
            if (f == "trials")
              sl.trials = positive_int(n, f);
            else if (f == "tilt_rate_deg_s")
              sl.tilt_rate = num(n, f);
            else
              throw InputError(file, n.source().begin.line, "unknown key 'slide." + f + "'");
          }
          s.slide.push_back(sl);
        }
      }
    } else {
      throw InputError(file, line, "unknown table '" + key + "'");
    }
  }
  return s;
}

void write_twin(const TwinSpec& spec, const std::filesystem::path& dir,
                const std::filesystem::path& truth_file) {
  const RecordingSet set = synthesize(spec);
  write_recording_set(dir, set,
                      "Twin data written by seedsim synthesize " SEEDSIM_VERSION
                      " (reduced single-contact model);\nformat: ../shared/recordings/FORMAT.md. "
                      "The true parameters are in a separate file.");
  nlohmann::json j;
  j["name"] = spec.name;
  j["noise_seed"] = spec.seed;
  j["seed_mass_kg"] = spec.seed_mass;
  nlohmann::json t;
  for (const ParameterInfo& p : baseline_parameters()) t[p.name] = spec.truth.*(p.field);
  for (const Mechanism& m : mechanisms()) t[m.parameter.name] = spec.truth.*(m.parameter.field);
  j["truth"] = t;
  const MeasurementModel& m = spec.measurement;
  j["measurement"] = {{"force_noise_N", m.force_noise},
                      {"force_offset_N", m.force_offset},
                      {"force_quantum_N", m.force_quantum},
                      {"sample_rate_hz", m.sample_rate},
                      {"pixel_m", m.pixel},
                      {"pixel_noise_m", m.pixel_noise},
                      {"frame_rate_hz", m.frame_rate},
                      {"missing_fraction", m.missing_fraction},
                      {"mass_scatter", m.mass_scatter},
                      {"radius_scatter", m.radius_scatter},
                      {"modulus_scatter", m.modulus_scatter},
                      {"release_jitter_m", m.release_jitter},
                      {"release_vx_m_s", m.release_vx},
                      {"angle_noise_deg", m.angle_noise}};
  if (truth_file.has_parent_path()) std::filesystem::create_directories(truth_file.parent_path());
  std::ofstream out(truth_file);
  out << j.dump(2) << "\n";
  if (!out) throw InputError(truth_file, "cannot write the truth file");
}

}  // namespace seedsim::diag
