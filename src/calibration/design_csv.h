#pragma once
// The design file: a CSV a person can open in a spreadsheet, edit, and feed back.
//
//   # seedsim design v1
//   # kind: ccd_inscribed
//   # coded_limit: 1.68179283
//   # seed: 42
//   # factor: static_friction low=0.05 high=0.2
//   # factor: dummy_1 low=-1 high=1 dummy
//   run,std_order,point,static_friction [-],surface_energy [J/m^2],angle_of_repose [deg]
//   1,7,factorial,0.0804,4.1892,
//
// Lines starting with '#' before the header hold metadata; every factor is declared there with
// its range (coded -coded_limit..+coded_limit <-> low..high). The header names each column
// "name [unit]" with a unit from known_units(). Cells hold *actual* values, so an edited cell
// means what it says; coded values are recomputed from the ranges. Header columns that are not
// declared factors are responses; an empty or "NA" response cell is a run not yet done.
// Any malformed line raises seedsim::InputError naming the file and the line.
#include <filesystem>
#include <iosfwd>
#include <string>
#include <string_view>
#include <vector>

#include "calibration/design.h"

namespace seedsim::calibration {

/// Units the design file accepts ("-" is dimensionless).
const std::vector<std::string>& known_units();
bool is_known_unit(std::string_view unit);

void write_design_csv(const Design& design, std::ostream& out);
void write_design_csv(const Design& design, const std::filesystem::path& file);

/// `source` names the stream in error messages.
Design parse_design_csv(std::istream& in, const std::filesystem::path& source);
Design read_design_csv(const std::filesystem::path& file);

}  // namespace seedsim::calibration
