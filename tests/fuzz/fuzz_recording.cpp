// libFuzzer target: recording sets (src/diagnosis/recording_set.cpp). The first byte picks what
// the rest is: a CSV recording of one of the four kinds, or an experiment.toml read with the
// set's folder holding one valid recording of each kind (compression.csv, drop.csv, slide.csv,
// repose.csv), so a manifest can name real files.
#include <fstream>

#include "diagnosis/recording_set.h"
#include "fuzz_common.h"

namespace {

std::filesystem::path set_dir() {
  const std::filesystem::path d =
      std::filesystem::temp_directory_path() /
      ("seedsim-fuzz-set-" + std::to_string(static_cast<long>(::getpid())));
  std::filesystem::create_directories(d);
  std::ofstream(d / "compression.csv") << "time_s,displacement_mm,force_N\n0,0,0\n0.1,0.1,0.5\n";
  std::ofstream(d / "drop.csv") << "time_s,x_mm,z_mm\n0,0,20\n0.002,0,19.9\n";
  std::ofstream(d / "slide.csv") << "trial,slip_angle_deg\n1,21.5\n";
  std::ofstream(d / "repose.csv") << "trial,angle_deg\n1,33\n";
  return d;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const int pick = data[0] % 5;
  if (pick < 4) {
    const auto path = seedsim::fuzz::as_file(data + 1, size - 1, ".csv");
    seedsim::fuzz::expect_only_input_errors([&] {
      seedsim::diag::Recording r;
      r.kind = static_cast<seedsim::diag::Kind>(pick);
      seedsim::diag::read_recording_csv(path, r);
      if (r.lines.empty()) std::abort();
    });
    return 0;
  }
  static const std::filesystem::path dir = set_dir();
  std::ofstream(dir / "experiment.toml", std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(data + 1), static_cast<std::streamsize>(size - 1));
  seedsim::fuzz::expect_only_input_errors([&] {
    const seedsim::diag::RecordingSet s = seedsim::diag::read_recording_set(dir);
    if (s.recordings.empty()) std::abort();
  });
  return 0;
}
