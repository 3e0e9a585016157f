// compare: one scenario (or several) under the three contact modes side by side. It runs each
// scenario's own executable with --contacts eepa | hertz-mindlin | bullet and the same preset
// and overrides, reads the JSON summaries, and writes
//   <out>/compare.md    a Markdown table: every numeric summary value with a unit in its name
//                       that differs between the modes (plus the references: atan, paper, ...)
//   <out>/compare.csv   the same, one row per (scenario, value)
//   <out>/compare.png   one panel per scenario: its headline value under each mode
// Running the executables (not linking the scenarios) keeps one code path per scenario: what
// compare reports is exactly what `<scenario> --contacts X` reports.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "io/plot.h"

namespace {

namespace fs = std::filesystem;

const std::vector<std::string> kModes = {"eepa", "hertz-mindlin", "bullet"};

/// The value each scenario's panel shows (the first one its summary has).
const std::map<std::string, std::vector<std::string>> kHeadline = {
    {"slide", {"slip_angle_deg"}},
    {"repose", {"repose_angle_deg"}},
    {"compression", {"pull_off_force_N", "peak_force_N", "max_force_N"}},
    {"drop", {"final_height_mm", "rest_displacement_mm"}},
};

/// Bookkeeping, not physics: left out of the table.
bool bookkeeping(const std::string& k) {
  return k == "dt_s" || k == "wall_time_s" || k == "steps" || k.find("tilt_rate") == 0 ||
         k.find("onset_") == 0 || k == "max_tilt_deg" || k == "cylinder_diameter_mm" ||
         k == "lift_speed_mm_s" || k == "trials" || k == "seed_mass_g";
}

/// Has a unit suffix after the last underscore, or is a known dimensionless name.
bool has_unit(const std::string& k) {
  static const std::vector<std::string> units = {"_deg", "_mm", "_m",  "_N",       "_s",     "_J",
                                                 "_g",   "_mN", "_kg", "_percent", "_ratio", "_1"};
  for (const auto& u : units)
    if (k.size() > u.size() && k.compare(k.size() - u.size(), u.size(), u) == 0) return true;
  return k == "restitution" || k.ends_with("_count") || k == "trials_slipped";
}

fs::path self_dir() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::current_path() : p.parent_path();
}

std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string fmt(const nlohmann::json& v) {
  if (v.is_null()) return "-";
  if (v.is_boolean()) return v.get<bool>() ? "yes" : "no";
  if (v.is_number_integer()) return std::to_string(v.get<long long>());
  if (v.is_number()) {
    char b[32];
    const double x = v.get<double>();
    std::snprintf(b, sizeof b, std::abs(x) >= 1e-3 || x == 0 ? "%.4g" : "%.3e", x);
    return b;
  }
  return v.dump();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"The three contact modes side by side for one or more scenarios"};
  std::vector<std::string> scenarios{"slide", "repose"};
  std::string preset = "ci", out = "out/compare", bin_dir;
  std::vector<std::string> sets;
  bool quiet = false, reuse = false;
  app.add_option("scenarios", scenarios, "slide, repose, compression, drop")->capture_default_str();
  app.add_option("--preset", preset, "preset for every scenario")->capture_default_str();
  app.add_option("--set", sets, "override passed to every scenario");
  app.add_option("--out", out, "output directory")->capture_default_str();
  app.add_option("--bin-dir", bin_dir,
                 "where the scenario executables are (default: beside compare)");
  app.add_flag("--reuse", reuse, "reuse summaries already in --out instead of running again");
  app.add_flag("--quiet", quiet, "pass --quiet to the scenarios");
  CLI11_PARSE(app, argc, argv);
  const fs::path bins = bin_dir.empty() ? self_dir().parent_path() : fs::path(bin_dir);
  fs::create_directories(out);

  // summaries[scenario][mode]
  std::map<std::string, std::map<std::string, nlohmann::json>> summaries;
  int failures = 0;
  for (const std::string& sc : scenarios) {
    const fs::path exe = bins / sc / sc;
    for (const std::string& mode : kModes) {
      const fs::path dir = fs::path(out) / sc / mode;
      const fs::path summary = dir / "summary.json";
      if (!(reuse && fs::exists(summary))) {
        std::string cmd = quote(exe.string()) + " --preset " + quote(preset) + " --contacts " +
                          mode + " --out " + quote(dir.string()) + " --summary " +
                          quote(summary.string());
        for (const auto& s : sets) cmd += " --set " + quote(s);
        if (quiet) cmd += " --quiet";
        cmd += " > " + quote((fs::path(out) / (sc + "_" + mode + ".log")).string()) + " 2>&1";
        std::fprintf(stderr, "compare: %s under %s ...\n", sc.c_str(), mode.c_str());
        fs::create_directories(dir);
        if (std::system(cmd.c_str()) != 0) {
          std::fprintf(stderr, "compare: %s --contacts %s failed (log: %s/%s_%s.log)\n", sc.c_str(),
                       mode.c_str(), out.c_str(), sc.c_str(), mode.c_str());
          ++failures;
          continue;
        }
      }
      std::ifstream in(summary);
      if (!in) {
        ++failures;
        continue;
      }
      summaries[sc][mode] = nlohmann::json::parse(in);
    }
  }

  std::ofstream md(fs::path(out) / "compare.md"), csv(fs::path(out) / "compare.csv");
  csv << "scenario,value,eepa,hertz-mindlin,bullet\n";
  std::vector<seedsim::io::PlotSpec> panels;
  for (const std::string& sc : scenarios) {
    auto& by_mode = summaries[sc];
    if (by_mode.empty()) continue;
    md << "\n### " << sc << " (preset " << preset
       << ")\n\n| value | eepa | hertz-mindlin | bullet |\n"
       << "|---|---|---|---|\n";
    // Keys in the order of the first summary that has them.
    std::vector<std::string> keys;
    for (const std::string& mode : kModes)
      if (by_mode.count(mode))
        for (const auto& [k, v] : by_mode[mode].items())
          if ((v.is_number() || v.is_null()) && has_unit(k) && !bookkeeping(k) &&
              std::find(keys.begin(), keys.end(), k) == keys.end())
            keys.push_back(k);
    // A value the same under all three modes is set-up, not a result (bed height, time step,
    // probe speed): left out, unless it is a reference to read the others against.
    std::vector<std::string> shown;
    for (const std::string& k : keys) {
      bool same = true;
      for (const std::string& mode : kModes)
        same = same && by_mode.count(mode) && by_mode[mode].contains(k) &&
               by_mode[mode][k] == by_mode[kModes[0]][k];
      const bool reference = k.find("atan") != std::string::npos ||
                             k.find("paper") != std::string::npos ||
                             k.find("free_fall") != std::string::npos;
      if (!same || reference) shown.push_back(k);
    }
    keys = shown;
    for (const std::string& k : keys) {
      md << "| `" << k << "` |";
      csv << sc << "," << k;
      for (const std::string& mode : kModes) {
        const bool has = by_mode.count(mode) && by_mode[mode].contains(k);
        const std::string v = has ? fmt(by_mode[mode][k]) : "(failed)";
        md << " " << v << " |";
        csv << "," << (has && by_mode[mode][k].is_number() ? v : "");
      }
      md << "\n";
      csv << "\n";
    }
    std::string head;
    for (const std::string& k : kHeadline.count(sc) ? kHeadline.at(sc) : keys)
      if (std::find(keys.begin(), keys.end(), k) != keys.end()) {
        head = k;
        break;
      }
    if (head.empty() && !keys.empty()) head = keys.front();
    if (head.empty()) continue;
    seedsim::io::PlotSpec p;
    p.title = sc + ": " + head;
    p.x_label = "contact mode (0 eepa, 1 hertz-mindlin, 2 bullet)";
    p.y_label = head;
    p.x_range = std::pair{-0.5, 2.5};
    p.width = 600;
    p.height = 450;
    for (std::size_t m = 0; m < kModes.size(); ++m) {
      seedsim::io::Series s{kModes[m], {}, {}, seedsim::io::Series::Style::Points};
      if (by_mode.count(kModes[m]) && by_mode[kModes[m]].contains(head) &&
          by_mode[kModes[m]][head].is_number()) {
        s.x.push_back(static_cast<double>(m));
        s.y.push_back(by_mode[kModes[m]][head].get<double>());
      }
      p.series.push_back(s);
    }
    panels.push_back(p);
  }
  if (!panels.empty())
    seedsim::io::write_plots_png(fs::path(out) / "compare.png", panels,
                                 std::min<int>(2, static_cast<int>(panels.size())));
  std::printf("compare: %s/compare.md, compare.csv, compare.png (%d run(s) failed)\n", out.c_str(),
              failures);
  return failures == 0 ? 0 : 2;
}
