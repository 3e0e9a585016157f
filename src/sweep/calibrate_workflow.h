#pragma once
// The paper's calibration workflow on the simulator, end to end (calibrate):
//
//   1. screening   a Plackett-Burman design over the candidate factors (paper Tables 3-5),
//                  main-effects fit, Type III ANOVA; the factors with p < alpha are kept
//                  (at least min_factors, at most max_factors, by |t|; the report says when
//                  the bounds changed the choice);
//   2. composite   a central composite design on the kept factors (paper Tables 6-8), the
//                  others held at the centre of their screening range;
//   3. surface     full quadratic fit (eq. 12), ANOVA with lack of fit;
//   4. optimise    the family of parameter sets whose predicted response is the target (the
//                  measured angle of repose, Table 2) and one member by a stated criterion;
//   5. validate    the scenario again at the chosen set (replicates: does the simulator give
//                  the target?), and the inclined slide there with its relative error
//                  against the measured slip angle when one is given (paper 3.3);
//   6. report      <out>/report.md with the PNG figures, <out>/calibration.json.
//
// Every stage is a sweep with its own HDF5 file in <out> (screening.h5, ccd.h5,
// validation.h5, slide.h5): a killed calibrate resumes where it stopped, recomputing nothing.
// Factor names are the scenarios' config keys (seed_soil.static_friction, ...).
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "calibration/design.h"
#include "sweep/mpi.h"

namespace seedsim::sweep {

struct CalibrateOptions {
  // the scenario measured against the target
  std::string scenario = "repose";
  std::string preset = "ci", params, contacts, seed_key = "auto";
  std::vector<std::string> sets;
  std::filesystem::path cache_dir;
  std::string response = "repose_angle_deg";
  double target = 0.0;
  std::string target_note;  ///< where the target comes from (report)
  // design
  std::vector<calibration::Factor> factors;  ///< candidates (names: config keys)
  std::string screening = "pb12";            ///< pb12 | pb20 | pb24 | none
  std::size_t screening_centre = 1;
  double alpha = 0.05;
  std::size_t min_factors = 2, max_factors = 3;
  calibration::CompositeType ccd_type = calibration::CompositeType::inscribed;
  std::size_t ccd_centre = 6;
  std::size_t replicates = 1;
  std::int64_t seed = 1;
  // validation
  std::size_t validation_replicates = 3;
  std::string slide_scenario = "slide", slide_preset = "ci", slide_response = "slip_angle_deg";
  std::vector<std::string> slide_sets;
  std::optional<double> slide_measured;  ///< measured slip angle (unit: deg)
  bool slide = true;
  // execution
  std::filesystem::path out = "out/calibrate";
  std::size_t jobs = 0;  ///< 0: all cores (1 per rank under mpirun)
  int threads = 1;
  bool keep_runs = false;
  bool quiet = false;
};

/// The paper's seven candidate factors (Table 3) as seed-soil config keys with its ranges.
std::vector<calibration::Factor> paper_factors();
/// The paper's measured angles of repose (Table 2): 33.70, 36.05, 34.04 deg at 15, 20, 25 %.
std::optional<double> paper_target(int moisture_percent);

/// Runs the workflow; returns the exit status (0 done, 2 target not reached, 3 runs failed
/// so that a stage could not be analysed). Throws on bad options.
int run_calibration(const CalibrateOptions& o, MpiSession& mpi);

}  // namespace seedsim::sweep
