#pragma once
// The diagnosis report: diagnosis.json (mechanism names as in mechanisms.h, so other tools can
// read it), diagnosis.md (verdict, phase table, candidate table, refit table, parameters before
// and after, fit before and after on fitted and held-out features, concealment, provenance) and
// one overlay PNG per condition (recording, baseline and final simulation, phases shaded, the
// located mismatch in red).
#include <filesystem>
#include <nlohmann/json.hpp>

#include "diagnosis/diagnose.h"

namespace seedsim::diag {

nlohmann::json to_json(const Diagnosis& d);

/// Writes diagnosis.json, diagnosis.md and overlay_<n>.png into `dir` (created). Throws
/// seedsim::InputError naming a file it cannot write.
void write_report(const Diagnosis& d, const std::filesystem::path& dir);

}  // namespace seedsim::diag
