// libFuzzer target: design CSV files (src/calibration/design_csv.cpp). A design that reads
// must write and read back to the same runs.
#include <sstream>

#include "calibration/design_csv.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  seedsim::fuzz::expect_only_input_errors([&] {
    std::istringstream in(text);
    const seedsim::calibration::Design d = seedsim::calibration::parse_design_csv(in, "fuzz.csv");
    std::ostringstream out;
    seedsim::calibration::write_design_csv(d, out);
    std::istringstream again(out.str());
    const seedsim::calibration::Design e = seedsim::calibration::parse_design_csv(again, "again");
    if (e.run_count() != d.run_count() || e.factors().size() != d.factors().size()) std::abort();
  });
  return 0;
}
