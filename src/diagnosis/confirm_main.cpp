// diagnose_confirm: the full-scenario check of a diagnosis. The diagnosis refits the reduced
// single-contact model; this runs the full compression scenario (Bullet + the contact laws on a
// soil bed, scenarios/compression) with the baseline and with the final parameters of a
// diagnosis.json and reports whether the full scenario shows the accepted mechanism's signature
// too (a pull-off for normal_adhesion, a larger hysteresis loop for plasticity).
//
// Only the contact parameters the two models share are carried over (surface energy, plasticity
// ratio, restitution, static and rolling friction of the seed-soil pair); the reduced model's
// effective modulus stands for the whole bed and has no counterpart, so the scenario keeps its
// parameter set's moduli. The check is therefore qualitative: does the mechanism produce its
// signature in the full scenario, and of which size against the recorded one.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "compression.h"
#include "run.h"

namespace {

std::map<std::string, double> params_of(const nlohmann::json& fit) {
  std::map<std::string, double> m;
  for (const auto& p : fit.at("parameters")) m[p.at("name").get<std::string>()] = p.at("value");
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace seedsim::scenario;
  CLI::App app{
      "diagnose_confirm: run the full compression scenario with the baseline and the final "
      "parameters of a diagnosis.json (seed-soil surface energy, plasticity ratio, restitution, "
      "friction) and report pull-off and hysteresis of both; writes confirmation.json next to "
      "the diagnosis."};
  std::string diagnosis, preset = "ci", params = "soil_20";
  app.add_option("diagnosis", diagnosis, "diagnosis.json written by diagnose")->required();
  app.add_option("--preset", preset, "compression preset")->capture_default_str();
  app.add_option("--params", params, "scenario parameter set")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    std::ifstream in(diagnosis);
    if (!in) throw std::runtime_error(diagnosis + ": cannot open");
    const nlohmann::json d = nlohmann::json::parse(in);
    const std::filesystem::path dir = std::filesystem::path(diagnosis).parent_path();
    nlohmann::json out;
    out["verdict"] = d.at("verdict");
    for (const char* which : {"baseline", "final"}) {
      const std::map<std::string, double> p = params_of(d.at(which));
      CommonOptions opt("compression");
      opt.preset = preset;
      opt.params = params;
      opt.out = (dir / (std::string("confirm_") + which)).string();
      opt.quiet = true;
      auto set = [&](const std::string& key, const std::string& name, double fallback) {
        const auto it = p.find(name);
        const double v = it == p.end() ? fallback : it->second;
        char buf[128];
        std::snprintf(buf, sizeof buf, "seed_soil.%s=%.6g", key.c_str(), v);
        opt.sets.push_back(buf);
      };
      set("surface_energy", "surface_energy", 0.0);
      set("plasticity_ratio", "plasticity_ratio", 0.0);
      set("restitution", "restitution", 0.5);
      set("static_friction", "static_friction", 0.5);
      if (p.count("rolling_friction")) set("rolling_friction", "rolling_friction", 0.0);
      std::fprintf(stderr, "diagnose_confirm: full compression scenario, %s parameters...\n",
                   which);
      const CompressionResult r = run_compression(opt);
      out[which] = {{"overrides", opt.sets},
                    {"peak_force_N", r.summary["peak_force_N"]},
                    {"pull_off_force_N", r.summary["pull_off_force_N"]},
                    {"hysteresis_work_J", r.summary["hysteresis_work_J"]},
                    {"inertia_ok", r.inertia_ok}};
    }
    const double po_b = out["baseline"]["pull_off_force_N"],
                 po_f = out["final"]["pull_off_force_N"];
    const double w_b = out["baseline"]["hysteresis_work_J"],
                 w_f = out["final"]["hysteresis_work_J"];
    std::vector<std::string> checks;
    bool ok = true;
    for (const auto& a : d.at("accepted")) {
      const std::string m = a.at("mechanism");
      if (m == "normal_adhesion") {
        const bool pass = po_f < po_b;
        ok = ok && pass;
        checks.push_back(std::string("normal_adhesion: full-scenario pull-off ") +
                         std::to_string(po_f) + " N with it, " + std::to_string(po_b) +
                         " N without: " + (pass ? "confirmed" : "NOT confirmed"));
      } else if (m == "plasticity") {
        const bool pass = w_f > w_b;
        ok = ok && pass;
        checks.push_back(std::string("plasticity: full-scenario hysteresis ") +
                         std::to_string(w_f) + " J with it, " + std::to_string(w_b) +
                         " J without: " + (pass ? "confirmed" : "NOT confirmed"));
      } else {
        checks.push_back(m + ": no full-scenario check (compression does not show it)");
      }
    }
    out["checks"] = checks;
    out["confirmed"] = ok;
    std::ofstream(dir / "confirmation.json") << out.dump(2) << "\n";
    for (const std::string& c : checks) std::cout << c << "\n";
    if (checks.empty()) std::cout << "nothing accepted: nothing to confirm\n";
    return ok ? 0 : 4;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "diagnose_confirm: %s\n", e.what());
    return 1;
  }
}
