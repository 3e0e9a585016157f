#pragma once
// Twin data: a recording set written from a "true" parameter set through a measurement model
// (sensor noise and offset, frame rate and pixel quantisation, a few missing frames, replicate
// scatter in seed mass, orientation (the contact radius) and bed packing (the modulus), release
// jitter), so the diagnosis can be tested blind. The truth goes to a separate JSON file that the
// diagnosis never reads.
//
// The simulations are the reduced single-contact model (reduced_model.h); full-scenario twins
// are not produced by this tool (see README.md, "what is not done").
#include <filesystem>
#include <string>
#include <vector>

#include "diagnosis/recording_set.h"
#include "diagnosis/reduced_model.h"

namespace seedsim::diag {

struct MeasurementModel {
  double force_noise = 0.004;         ///< white force noise SD (unit: N)
  double force_offset = 0.02;         ///< constant load-cell offset (unit: N)
  double force_quantum = 9.80665e-5;  ///< 0.01 gf resolution (unit: N)
  double sample_rate = 200.0;         ///< texture analyser (unit: Hz)
  double pixel = 1e-4;                ///< camera pixel (unit: m)
  double pixel_noise = 3e-5;          ///< tracking noise SD before quantisation (unit: m)
  double frame_rate = 500.0;          ///< (unit: Hz)
  double missing_fraction = 0.01;     ///< frames or samples lost
  double mass_scatter = 0.05;         ///< relative SD of seed mass between replicates
  double radius_scatter = 0.05;       ///< relative SD of the contact radius (orientation)
  double modulus_scatter = 0.08;      ///< relative SD of E* (bed packing)
  double release_jitter = 3e-4;       ///< SD of the release height (unit: m)
  double release_vx = 0.02;           ///< horizontal release speed (unit: m/s)
  double release_vx_scatter = 0.003;  ///< its SD (unit: m/s)
  double angle_noise = 0.2;           ///< slip-angle reading SD (unit: deg)
  double angle_quantum = 0.1;         ///< slip-angle reading resolution (unit: deg)
};

struct CompressionPlan {
  double depth = 1e-3;  ///< (unit: m)
  double speed = 1e-3;  ///< (unit: m/s)
  int replicates = 4;
};
struct DropPlan {
  double height = 0.1;    ///< (unit: m)
  double duration = 0.8;  ///< filmed (unit: s)
  int replicates = 4;
};
struct SlidePlan {
  int trials = 8;
  double tilt_rate = 10.0;  ///< (unit: deg/s)
};

struct TwinSpec {
  std::string name = "twin";
  double seed_mass = 3.1e-4;  ///< nominal (unit: kg)
  ModelParams truth;
  MeasurementModel measurement;
  std::vector<CompressionPlan> compression;
  std::vector<DropPlan> drop;
  std::vector<SlidePlan> slide;
  unsigned seed = 1;  ///< noise and scatter
};

/// Reads a twin spec (TOML: [experiment], [truth], [measurement], [[compression]], [[drop]],
/// [[slide]]; keys as the struct fields, lengths in mm). Throws seedsim::InputError.
TwinSpec read_twin_spec(const std::filesystem::path& file);

/// Makes the recording set (not written).
RecordingSet synthesize(const TwinSpec& spec);

/// Writes the set to `dir` and the truth (parameters, measurement model, seed) to `truth_file`.
void write_twin(const TwinSpec& spec, const std::filesystem::path& dir,
                const std::filesystem::path& truth_file);

}  // namespace seedsim::diag
