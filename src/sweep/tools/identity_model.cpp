// identity_model: the identity model (sweep/identity.h) behind the command line every scenario
// shares, so the sweep runner runs it as it runs repose or slide: --preset, --params, --set
// key=value (a key the preset or parameter set does not define is refused, naming it), --out,
// --summary FILE (the JSON summary: repose_angle_deg, slip_angle_deg and the inputs), --quiet.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <thread>

#include "config.h"
#include "run.h"
#include "sweep/identity.h"

using namespace seedsim;

namespace {

std::filesystem::path preset_file(const std::string& preset) {
  if (preset.find('/') != std::string::npos || preset.ends_with(".toml")) return preset;
  return std::filesystem::path(SEEDSIM_SOURCE_DIR) / "src" / "sweep" / "presets" /
         ("identity_" + preset + ".toml");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "identity_model - a closed-form stand-in for the repose and slide scenarios (known "
      "optimum), run by the sweep runner like a scenario"};
  std::string preset = "ci", params, out, summary;
  std::vector<std::string> sets;
  bool quiet = false;
  app.add_option("--preset", preset, "ci (src/sweep/presets/identity_ci.toml) or a TOML file")
      ->capture_default_str();
  app.add_option("--params", params, "parameter set: soil_15 | soil_20 | soil_25 or a TOML file");
  app.add_option("--set", sets, "override one key, e.g. --set seed_soil.surface_energy=2.7");
  app.add_option("--out", out, "output directory (only the summary is written)");
  app.add_option("--summary", summary, "JSON summary file (default <out>/identity_summary.json)");
  app.add_flag("--quiet", quiet, "print nothing on success");
  CLI11_PARSE(app, argc, argv);
  try {
    scenario::Config c = scenario::Config::load(preset_file(preset), {}, params, sets);
    sweep::identity::Inputs x;
    x.restitution = c.number("seed_soil.restitution", 0.0, 1.0, true);
    x.static_friction = c.non_negative("seed_soil.static_friction");
    x.rolling_friction = c.non_negative("seed_soil.rolling_friction");
    x.surface_energy = c.non_negative("seed_soil.surface_energy");
    x.plasticity_ratio = c.number("seed_soil.plasticity_ratio", 0.0, 1.0, false, true);
    x.tensile_exponent = c.positive("seed_soil.tensile_exponent");
    x.tangential_multiplier = c.positive("seed_soil.tangential_multiplier");
    const auto seed = static_cast<std::uint64_t>(c.integer("identity.seed", 0, 1LL << 62));
    const double noise = c.non_negative("identity.noise_deg");
    const double sleep_s = c.non_negative("identity.sleep_s");
    const double fail_above = c.number("identity.fail_above_friction");
    const double crash_above = c.number("identity.crash_above_friction");
    // The parameter set holds many keys the model does not read: no c.finish() here. Unknown
    // keys given with --set were refused by Config::load already.
    if (sleep_s > 0) std::this_thread::sleep_for(std::chrono::duration<double>(sleep_s));
    if (x.static_friction > crash_above) {
      std::fprintf(stderr, "identity_model: seed_soil.static_friction = %g above %s: abort()\n",
                   x.static_friction, c.where("identity.crash_above_friction").c_str());
      std::abort();
    }
    if (x.static_friction > fail_above)
      throw std::runtime_error("seed_soil.static_friction = " + std::to_string(x.static_friction) +
                               " is above identity.fail_above_friction (" +
                               c.where("identity.fail_above_friction") + ")");
    nlohmann::ordered_json j;
    j["scenario"] = "identity";
    j["preset"] = preset;
    j["params"] = c.params_name();
    j["repose_angle_deg"] =
        sweep::identity::repose_deg(x) + noise * sweep::identity::normal(seed, 0);
    j["slip_angle_deg"] = sweep::identity::slip_deg(x) + noise * sweep::identity::normal(seed, 1);
    j["repose_angle_true_deg"] = sweep::identity::repose_deg(x);
    j["slip_angle_true_deg"] = sweep::identity::slip_deg(x);
    j["static_friction"] = x.static_friction;
    j["surface_energy"] = x.surface_energy;
    j["plasticity_ratio"] = x.plasticity_ratio;
    j["seed"] = seed;
    const std::filesystem::path dir =
        out.empty() ? std::filesystem::path("out/identity") : std::filesystem::path(out);
    const std::filesystem::path file =
        summary.empty() ? dir / "identity_summary.json" : std::filesystem::path(summary);
    if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path());
    scenario::write_json(file, j);
    if (!quiet)
      std::printf("repose_angle_deg %.4f slip_angle_deg %.4f\n",
                  j["repose_angle_deg"].get<double>(), j["slip_angle_deg"].get<double>());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "identity_model: %s\n", e.what());
    return 1;
  }
  return 0;
}
