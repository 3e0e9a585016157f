#include "tool_common.h"

#include <charconv>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "calibration/design_csv.h"

namespace seedsim::calibration::tools {

std::vector<std::string> split_list(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string part;
  std::istringstream ss(s);
  while (std::getline(ss, part, sep)) out.push_back(part);
  if (!s.empty() && s.back() == sep) out.emplace_back();
  return out;
}

namespace {
double parse_number(const std::string& s, const std::string& spec, const char* what) {
  double v = 0.0;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc() || p != s.data() + s.size() || !std::isfinite(v)) {
    throw std::invalid_argument("--factor '" + spec + "': " + what + " '" + s +
                                "' is not a number");
  }
  return v;
}
}  // namespace

Factor parse_factor_spec(const std::string& spec) {
  const std::vector<std::string> p = split_list(spec, ':');
  if (p.size() != 4) {
    throw std::invalid_argument("--factor '" + spec + "' must read name:unit:low:high");
  }
  Factor f;
  f.name = p[0];
  f.unit = p[1];
  if (f.name.empty() || f.name.find_first_not_of(
                            "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_.") !=
                            std::string::npos) {
    throw std::invalid_argument("--factor '" + spec +
                                "': the name may use letters, digits, '_' and '.'");
  }
  if (!is_known_unit(f.unit)) {
    std::string list;
    for (const auto& u : known_units()) list += (list.empty() ? "" : " ") + u;
    throw std::invalid_argument("--factor '" + spec + "': unknown unit '" + f.unit +
                                "' (known: " + list + ")");
  }
  f.low = parse_number(p[2], spec, "low");
  f.high = parse_number(p[3], spec, "high");
  if (!(f.low < f.high)) throw std::invalid_argument("--factor '" + spec + "': needs low < high");
  return f;
}

}  // namespace seedsim::calibration::tools
