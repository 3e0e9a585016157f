// The recording-set reader: every kind of FORMAT.md, units, and one error per kind of bad input,
// each naming the file and the line.
#include <gtest/gtest.h>

#include <fstream>

#include "common/error.h"
#include "diagnosis/recording_set.h"

using namespace seedsim;
using namespace seedsim::diag;

namespace {

std::filesystem::path temp_dir(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() / ("seedsim_diag_reader_" + name);
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

void write(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p) << text;
}

const char* kManifest = R"([experiment]
name = "test"
seed = "horse_tooth"
seed_mass_g = 0.31

[[recording]]
kind = "compression"
file = "c.csv"
trial = 1
probe_speed_mm_s = 1.0
max_depth_mm = 1.45

[[recording]]
kind = "drop"
file = "d.csv"
trial = 2
drop_height_mm = 100
frame_rate_hz = 500

[[recording]]
kind = "slide"
file = "s.csv"
tilt_rate_deg_s = 10

[[recording]]
kind = "repose"
file = "r.csv"
cylinder_diameter_mm = 50
lift_speed_mm_min = 300
seed_mass_kg = 0.15
soil_mass_kg = 0.20
)";

std::filesystem::path good_set(const std::string& name) {
  const auto d = temp_dir(name);
  write(d / "experiment.toml", kManifest);
  write(d / "c.csv",
        "# texture analyser\ntime_ms,displacement_mm,force_gf,extra\n0,0,0.02,x\n10,0.01,1,y\n");
  write(d / "d.csv", "z_mm,x_mm,time_s\n100,0,0\n99.9,0.1,0.002\n");
  write(d / "s.csv", "trial,slip_angle_deg\n1,17.5\n2,18\n");
  write(d / "r.csv", "trial,angle_deg\n1,31\n");
  return d;
}

/// Runs the reader on a set with one file replaced and returns the error message.
std::string error_with(const std::string& name, const std::string& file, const std::string& text,
                       std::size_t* line = nullptr) {
  const auto d = good_set(name);
  write(d / file, text);
  try {
    read_recording_set(d);
  } catch (const InputError& e) {
    if (line) *line = e.line();
    return e.what();
  }
  return "";
}

}  // namespace

TEST(DiagnosisReader, EveryKindWithUnits) {
  const RecordingSet s = read_recording_set(good_set("good"));
  ASSERT_EQ(s.recordings.size(), 4u);
  EXPECT_EQ(s.seed_mass_g, 0.31);
  const Recording& c = s.recordings[0];
  EXPECT_EQ(c.kind, Kind::compression);
  EXPECT_DOUBLE_EQ(c.max_depth_mm, 1.45);
  EXPECT_DOUBLE_EQ(c.time[1], 0.010);         // ms -> s
  EXPECT_DOUBLE_EQ(c.displacement[1], 1e-5);  // mm -> m
  EXPECT_DOUBLE_EQ(c.force[1], 9.80665e-3);   // gf -> N
  const Recording& d = s.recordings[1];
  EXPECT_EQ(d.trial, 2);
  EXPECT_DOUBLE_EQ(d.z[1], 0.0999);  // column order is free
  EXPECT_DOUBLE_EQ(d.x[1], 1e-4);
  EXPECT_EQ(s.recordings[2].angle_deg[1], 18.0);
  EXPECT_EQ(s.recordings[3].kind, Kind::repose);
  EXPECT_DOUBLE_EQ(s.recordings[3].soil_mass_kg, 0.2);
}

TEST(DiagnosisReader, ManifestErrorsNameTheLine) {
  std::size_t line = 0;
  std::string m(kManifest);
  std::string bad = m;
  bad.replace(bad.find("trial = 1"), 9, "trials = 1");
  std::string e = error_with("unknown_key", "experiment.toml", bad, &line);
  EXPECT_NE(e.find("unknown key 'trials'"), std::string::npos) << e;
  EXPECT_EQ(line, 9u);
  bad = m;
  bad.replace(bad.find("probe_speed_mm_s = 1.0"), 22, "probe_speed_mm_s = -1.0");
  e = error_with("negative", "experiment.toml", bad, &line);
  EXPECT_NE(e.find("must be positive"), std::string::npos) << e;
  EXPECT_EQ(line, 10u);
  bad = m;
  bad.replace(bad.find("max_depth_mm = 1.45\n"), 20, "");
  e = error_with("missing_key", "experiment.toml", bad, &line);
  EXPECT_NE(e.find("'max_depth_mm' is missing"), std::string::npos) << e;
  EXPECT_EQ(line, 6u);
  bad = m;
  bad.replace(bad.find("kind = \"slide\""), 14, "kind = \"shear\"");
  e = error_with("kind", "experiment.toml", bad);
  EXPECT_NE(e.find("unknown kind 'shear'"), std::string::npos) << e;
  bad = m;
  bad.replace(bad.find("file = \"s.csv\""), 14, "file = \"none.csv\"");
  e = error_with("missing_file", "experiment.toml", bad);
  EXPECT_NE(e.find("none.csv"), std::string::npos) << e;
  bad = m;
  bad.replace(bad.find("seed_mass_g"), 11, "seed_mas_g");
  e = error_with("experiment_key", "experiment.toml", bad, &line);
  EXPECT_NE(e.find("experiment.seed_mas_g"), std::string::npos) << e;
  EXPECT_EQ(line, 4u);
  e = error_with("syntax", "experiment.toml", m + "\n[[recording\n");
  EXPECT_NE(e.find("experiment.toml:"), std::string::npos) << e;
}

TEST(DiagnosisReader, CsvErrorsNameFileAndLine) {
  std::size_t line = 0;
  std::string e =
      error_with("cell", "c.csv", "time_s,displacement_mm,force_N\n0,0,0\n0.1,abc,1\n", &line);
  EXPECT_NE(e.find("c.csv:3:2"), std::string::npos) << e;
  EXPECT_NE(e.find("'abc' is not a number"), std::string::npos) << e;
  e = error_with("short", "d.csv", "time_s,x_mm,z_mm\n0,0,1\n# note\n0.1,0\n", &line);
  EXPECT_NE(e.find("d.csv:4"), std::string::npos) << e;
  e = error_with("backwards", "d.csv", "time_s,x_mm,z_mm\n0.2,0,1\n0.1,0,1\n", &line);
  EXPECT_NE(e.find("time goes backwards"), std::string::npos) << e;
  EXPECT_EQ(line, 3u);
  e = error_with("unit", "c.csv", "time_s,displacement_in,force_N\n0,0,0\n");
  EXPECT_NE(e.find("unit 'in'"), std::string::npos) << e;
  e = error_with("column", "s.csv", "trial,angle_deg\n1,20\n");
  EXPECT_NE(e.find("'slip_angle_<unit>' column"), std::string::npos) << e;
  e = error_with("trial", "s.csv", "trial,slip_angle_deg\n1.5,20\n");
  EXPECT_NE(e.find("not a positive whole number"), std::string::npos) << e;
}

TEST(DiagnosisReader, WriteThenReadRoundTrips) {
  RecordingSet s = read_recording_set(good_set("round"));
  s.recordings.front().comments = {"simulated, time 0 at the trigger"};
  const auto d = temp_dir("round_out");
  write_recording_set(d, s, "round trip");
  {
    // each recording's comments go before its CSV header (the scenarios write through here)
    std::ifstream in(d / s.recordings.front().file);
    std::string first;
    std::getline(in, first);
    EXPECT_EQ(first, "# simulated, time 0 at the trigger");
  }
  const RecordingSet t = read_recording_set(d);
  ASSERT_EQ(t.recordings.size(), s.recordings.size());
  for (std::size_t i = 0; i < s.recordings.size(); ++i) {
    EXPECT_EQ(t.recordings[i].kind, s.recordings[i].kind);
    EXPECT_EQ(t.recordings[i].force, s.recordings[i].force);
    EXPECT_EQ(t.recordings[i].z, s.recordings[i].z);
    EXPECT_EQ(t.recordings[i].angle_deg, s.recordings[i].angle_deg);
  }
}

TEST(DiagnosisReader, BundledExample) {
  const RecordingSet s = read_recording_set(std::filesystem::path(SEEDSIM_SOURCE_DIR) /
                                            "src/diagnosis/examples/adhesion_concealed/recordings");
  EXPECT_EQ(s.recordings.size(), 13u);
}

// Several sets as one (`diagnose setA setB`): a condition recorded later beside the full
// twin's set. Its recordings follow, a file name the first set uses too is named by its path,
// and a set of another seed is refused naming its manifest and the key.
TEST(DiagnosisReader, SetsOfTheSameSeedMerge) {
  const auto ex =
      std::filesystem::path(SEEDSIM_SOURCE_DIR) / "src/diagnosis/examples/adhesion_concealed_full5";
  const RecordingSet a = read_recording_set(ex / "recordings");
  const RecordingSet b = read_recording_set(ex / "deeper" / "recordings");
  const RecordingSet m = merge_recording_sets({a, b});
  ASSERT_EQ(m.recordings.size(), a.recordings.size() + b.recordings.size());
  EXPECT_EQ(m.dir, a.dir);
  EXPECT_EQ(m.name, a.name);
  EXPECT_EQ(m.seed_mass_g, a.seed_mass_g);
  for (std::size_t i = 0; i < a.recordings.size(); ++i)
    EXPECT_EQ(m.recordings[i].file, a.recordings[i].file);
  const Recording& later = m.recordings[a.recordings.size()];
  EXPECT_EQ(later.file, (b.dir / "compression_1_1.csv").string());  // a's has that name too
  EXPECT_EQ(later.max_depth_mm, 1.5);
  EXPECT_EQ(later.force, b.recordings.front().force);

  RecordingSet heavier = b;
  heavier.seed_mass_g = 0.35;
  try {
    merge_recording_sets({a, heavier});
    ADD_FAILURE() << "sets of different seed masses merged";
  } catch (const InputError& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find((b.dir / "experiment.toml").string()), std::string::npos) << w;
    EXPECT_NE(w.find("experiment.seed_mass_g 0.35 differs from 0.31"), std::string::npos) << w;
  }
}
