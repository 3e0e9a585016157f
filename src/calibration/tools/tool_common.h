#pragma once
// Small helpers shared by the doe and analyze command-line tools.
#include <string>
#include <vector>

#include "calibration/design.h"

namespace seedsim::calibration::tools {

/// "name:unit:low:high", e.g. "static_friction:-:0.05:0.2". Throws std::invalid_argument with a
/// sentence naming the bad part.
Factor parse_factor_spec(const std::string& spec);

std::vector<std::string> split_list(const std::string& s, char sep);

}  // namespace seedsim::calibration::tools
