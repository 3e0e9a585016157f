#pragma once
// The rig's PNG: force against overlap, one coloured series per branch (Thakur et al. 2014
// Fig. 10b style). Only built when seedsim_io (cairo) is available.
#include <filesystem>
#include <string>

#include "io/plot.h"
#include "rig.h"

namespace seedsim::rig {

/// One series per branch; consecutive branches share their switch point so the loop is drawn
/// without gaps, and a NaN breaks a series where the path leaves that branch and returns later.
io::PlotSpec loop_plot(const RigResult& r, const std::string& title);

void write_loop_png(const std::filesystem::path& file, const RigResult& r,
                    const std::string& title);

}  // namespace seedsim::rig
