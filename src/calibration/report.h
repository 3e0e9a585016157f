#pragma once
// Fit results as text (a fixed-width table a person reads) and as JSON (for scripts). Both
// carry the same numbers; JSON keeps full precision, text rounds for the eye.
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "calibration/model.h"
#include "calibration/optimise.h"

namespace seedsim::calibration {

std::string anova_text(const LinearModelFit& fit);
nlohmann::json fit_json(const LinearModelFit& fit);

std::string family_text(const LinearModelFit& fit, const TargetFamily& family,
                        const std::optional<Selection>& selection, const std::string& criterion);
nlohmann::json family_json(const LinearModelFit& fit, const TargetFamily& family,
                           const std::optional<Selection>& selection, const std::string& criterion);

}  // namespace seedsim::calibration
