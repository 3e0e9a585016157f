#pragma once
// The slide's outputs: the JSON summary (units in the names), the travel-against-tilt figure
// and the recording set (FORMAT.md kind "slide": trial, slip_angle_deg).
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "recording.h"
#include "slide_case.h"

namespace seedsim::slide {

struct SummaryInfo {
  std::string preset, params, contacts, seed_shape;
  double mu_s = 0.0;  ///< seed-soil static friction (unit: -)
  double dt = 0.0;    ///< (unit: s)
  long long steps = 0;
  double wall_seconds = 0.0;
};

nlohmann::ordered_json summary_json(const SlideSpec& spec, const SlideRun& run,
                                    const SummaryInfo& info);
void write_travel_png(const std::filesystem::path& path, const SlideSpec& spec, const SlideRun& run,
                      const SummaryInfo& info);
/// `set` (Setup::recording_set) with the slide recording added. Trials that did not slip have
/// no row (a recording has no "no value"); a comment says so.
scenario::RecordingSet recording_set(const SlideSpec& spec, const SlideRun& run,
                                     scenario::RecordingSet set);

}  // namespace seedsim::slide
