#include "sweep/sweep.h"

#include <charconv>
#include <cmath>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>

namespace seedsim::sweep {

std::string format_value(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  std::string s(buf, r.ptr);
  // "2" would read as a TOML integer; a factor is a real number, so say so ("2.0").
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

std::vector<std::string> SweepSpec::assignments(std::size_t run) const {
  std::vector<std::string> a = scenario.sets;
  const auto p = static_cast<Eigen::Index>(point_of(run));
  for (std::size_t j = 0; j < factor_keys.size(); ++j)
    a.push_back(factor_keys[j] + "=" + format_value(points(p, static_cast<Eigen::Index>(j))));
  if (!scenario.seed_key.empty())
    a.push_back(scenario.seed_key + "=" + std::to_string(seed_of(run)));
  return a;
}

std::string SweepSpec::fingerprint() const {
  std::string t = "seedsim sweep v1\nscenario " + scenario.name + "\npreset " + scenario.preset +
                  "\nparams " + scenario.params + "\ncontacts " + scenario.contacts +
                  "\nseed_key " + scenario.seed_key + "\nbase_seed " + std::to_string(base_seed) +
                  "\nreplicates " + std::to_string(replicates) + "\n";
  for (const auto& s : scenario.sets) t.append("set ").append(s).append("\n");
  for (const auto& k : factor_keys) t.append("factor ").append(k).append("\n");
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    t += "point";
    for (Eigen::Index j = 0; j < points.cols(); ++j)
      t.append(" ").append(format_value(points(i, j)));
    t += "\n";
  }
  return t;
}

void SweepSpec::validate() const {
  if (scenario.name.empty()) throw std::invalid_argument("sweep: no scenario named");
  if (points.rows() == 0) throw std::invalid_argument("sweep: the design has no points");
  if (static_cast<std::size_t>(points.cols()) != factor_keys.size())
    throw std::invalid_argument("sweep: " + std::to_string(points.cols()) + " columns but " +
                                std::to_string(factor_keys.size()) + " factor keys");
  if (replicates == 0) throw std::invalid_argument("sweep: replicates must be at least 1");
  if (replicates > 1 && scenario.seed_key.empty())
    throw std::invalid_argument("sweep: " + std::to_string(replicates) +
                                " replicates need a seed key (--seed-key) for scenario '" +
                                scenario.name + "'");
  for (const auto& k : factor_keys) {
    if (k.empty() || k.find('=') != std::string::npos || k.find(' ') != std::string::npos)
      throw std::invalid_argument("sweep: factor key '" + k + "' is not a config key");
    if (k == scenario.seed_key)
      throw std::invalid_argument("sweep: factor '" + k + "' is also the seed key");
  }
  for (Eigen::Index i = 0; i < points.rows(); ++i)
    for (Eigen::Index j = 0; j < points.cols(); ++j)
      if (!std::isfinite(points(i, j)))
        throw std::invalid_argument("sweep: point " + std::to_string(i + 1) + ", factor '" +
                                    factor_keys[static_cast<std::size_t>(j)] +
                                    "' is not a finite number");
}

std::string default_seed_key(const std::string& scenario) {
  // A path to an executable counts by its file name (build/scenarios/repose/repose -> repose).
  const std::string name = std::filesystem::path(scenario).filename().string();
  if (name == "repose") return "repose.fill_seed";
  if (name == "identity" || name == "identity_model") return "identity.seed";
  return {};
}

std::map<std::string, double> numeric_summary(const std::string& summary_json) {
  std::map<std::string, double> out;
  const auto j = nlohmann::json::parse(summary_json, nullptr, false);
  if (!j.is_object()) return out;
  for (const auto& [key, value] : j.items()) {
    if (value.is_number())
      out[key] = value.get<double>();
    else if (value.is_null())
      out[key] = std::numeric_limits<double>::quiet_NaN();
  }
  return out;
}

}  // namespace seedsim::sweep
