#include "sweep/scenarios.h"

#include <stdexcept>
#include <utility>

#ifndef SEEDSIM_SCENARIO_EXES
#define SEEDSIM_SCENARIO_EXES ""
#endif

namespace seedsim::sweep {

namespace {
// "name=path|name=path", from src/sweep/CMakeLists.txt (generator expressions).
std::vector<std::pair<std::string, std::string>> table() {
  std::vector<std::pair<std::string, std::string>> t;
  const std::string s = SEEDSIM_SCENARIO_EXES;
  std::size_t i = 0;
  while (i < s.size()) {
    std::size_t e = s.find('|', i);
    if (e == std::string::npos) e = s.size();
    const std::string item = s.substr(i, e - i);
    if (const auto eq = item.find('='); eq != std::string::npos)
      t.emplace_back(item.substr(0, eq), item.substr(eq + 1));
    i = e + 1;
  }
  return t;
}
}  // namespace

std::vector<std::string> known_scenarios() {
  std::vector<std::string> v;
  for (const auto& [n, p] : table()) v.push_back(n);
  return v;
}

std::filesystem::path scenario_executable(const std::string& name) {
  if (name.find('/') != std::string::npos) {
    if (!std::filesystem::exists(name))
      throw std::runtime_error("scenario executable '" + name + "' does not exist");
    return std::filesystem::absolute(name);
  }
  for (const auto& [n, p] : table())
    if (n == name) {
      if (!std::filesystem::exists(p))
        throw std::runtime_error("scenario '" + name + "': executable " + p +
                                 " is not built (cmake --build <dir> --target " +
                                 std::filesystem::path(p).filename().string() + ")");
      return p;
    }
  std::string known;
  for (const auto& n : known_scenarios()) known.append(known.empty() ? "" : ", ").append(n);
  throw std::runtime_error("unknown scenario '" + name + "' (known: " + known +
                           "; or give the executable's path)");
}

}  // namespace seedsim::sweep
