#pragma once
// Where the scenario executables are: the build's own (a table CMake compiles in), a path, or
// next to this executable in the build tree.
#include <filesystem>
#include <string>
#include <vector>

namespace seedsim::sweep {

/// The executable of scenario `name` ("repose", "slide", "identity", ...); `name` may also be
/// a path. Throws std::runtime_error listing the known names when there is none.
std::filesystem::path scenario_executable(const std::string& name);
/// The names of the scenarios this build knows.
std::vector<std::string> known_scenarios();

}  // namespace seedsim::sweep
