#pragma once
// From recordings to the numbers the diagnosis compares: each recording is split into its
// physical phases by event rules, and each phase is reduced to a few features (forces at fixed
// fractions of the depth on loading and on unloading, the pull-off forces, the apex of every
// bounce, the first flight's acceleration and landing time, the roll-out, the slip angle). The
// same extractor runs on the recording and on the simulation sampled at the recording's times,
// so a feature means the same thing on both sides.
//
// Why features and not every frame (diagnosis.md 4.4): frames are autocorrelated and bounce
// timings drift between replicates; a feature per phase and replicate is one observation, so
// the number of features is the effective sample size of the likelihood and of the information
// criteria. Each feature's uncertainty is its replicate scatter (pure error), shrunk towards the
// pooled scatter of its phase (few replicates give poor variances) and never below the
// measurement floor estimated from the data (pre-contact force noise, pixel noise at rest).
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "diagnosis/recording_set.h"
#include "diagnosis/reduced_model.h"

namespace seedsim::diag {

struct Feature {
  std::string condition;  ///< e.g. "drop 100 mm"
  Kind kind = Kind::compression;
  std::string phase;  ///< loading, unloading, pull-off, detached, flight, rebound, roll, static
  std::string name;   ///< e.g. "F at 0.40 mm, unloading"
  /// What the feature measures, the same in every condition of its kind ("landing time",
  /// "loading 0.4": the level as a fraction of the depth); its scatter is pooled by it.
  std::string type;
  std::string unit;                     ///< of observed and simulated values (SI)
  std::string window_unit;              ///< "mm" (displacement) or "s"
  double window_lo = 0, window_hi = 0;  ///< where in the recording it is measured
  /// Mean over the fitted replicates; in a held-out condition (n_fit 0) that of its held-out
  /// ones, as observed_holdout.
  double observed = 0;
  double sigma = 0;         ///< standard error of that mean (a held-out condition's: sigma_holdout)
  double sigma_single = 0;  ///< scatter of one replicate
  double floor = 0;         ///< measurement floor of one replicate
  /// Degrees of freedom of sigma_single's variance: its own (fitted replicates - 1) and the
  /// pooled prior's (kScatterPriorDof); sigma_single carries the t factor nu / (nu - 2) of
  /// them. 0: not estimated from replicates (set by hand).
  double scatter_dof = 0;
  int n_fit = 0;
  double observed_holdout = 0;  ///< mean over held-out replicates (n_holdout > 0)
  double sigma_holdout = 0;
  int n_holdout = 0;
};

/// A condition: recordings of one kind with the same set-up, its template recording (the first
/// fitted replicate) and the simulation that produces its features.
struct Condition {
  std::string label;
  Kind kind = Kind::compression;
  std::vector<const Recording*> fit, holdout;
  /// Held out whole (build_features' held_out_conditions): every replicate in `holdout`, none
  /// fitted; its features have n_fit 0 and are compared only as held-out ones.
  bool held_out = false;
  /// The recording the condition is simulated on (its times, displacements, set-up): the first
  /// fitted replicate, or the first held-out one of a condition held out whole.
  const Recording& template_recording() const {
    return fit.empty() ? *holdout.front() : *fit.front();
  }
  double drop_height = 0, vx0 = 0;  ///< drop: release height and mean horizontal speed (SI)
  double rest_offset = 0;           ///< drop: threshold above rest for the flights (m)
  int n_apex = 0;                   ///< drop: bounces compared
  /// compression without approach samples: the load cell's offset is not measured, and is
  /// taken from the force at first touch in every comparison (touch_offsets)
  bool unknown_offset = false;
  /// compression: the force at first touch (a line through the loading samples from touch to
  /// kTouchFraction of the depth, at touch), mean over the replicates the features are observed
  /// from (N; NaN for the other kinds)
  double touch_observed = std::numeric_limits<double>::quiet_NaN();
  std::size_t first_feature = 0, n_features = 0;
  /// Correlation of the condition's features across its fitted replicates, shrunk towards the
  /// identity (stats.h shrunk_correlation, a prior of 4 pseudo-replicates), n_features^2
  /// row-major; its shrinkage intensity and effective number of independent features.
  /// Reported, not yet used in the chi-square (README, what is not done).
  std::vector<double> corr;
  double shrinkage = 1.0;
  double effective_features = 0.0;
};

/// A first-order model-discrepancy correction (multi-fidelity / space mapping, diagnosis.md
/// "model-discrepancy methods"): the full scenario at a centre point and its finite differences
/// in a few parameters' directions, minus the reduced model's at the same points, so that
/// reduced(p) + delta0 + sum_k slope_k (p_k - centre_k) reproduces the full scenario's value and
/// slope at the centre in those directions, and carries the reduced model's curvature away from
/// it. Built by full_scenario.cpp; applied in FeatureSet::simulate.
struct Discrepancy {
  std::vector<double ModelParams::*> fields;  ///< the parameters with a full-scenario slope
  std::vector<double> centre;                 ///< their values at the centre
  std::vector<double> delta0;                 ///< full - reduced at the centre, per feature
  std::vector<std::vector<double>> slope;     ///< per field, per feature: d(full - reduced)/dp
  /// Anchored cross terms with one mechanism (null: none), the model with it at the centre and
  /// without it at a second point (the axis scans' reduced baseline fit, every mechanism at its
  /// null): with s = (phi - mechanism_null) / (mechanism_centre - mechanism_null) in [0, 1],
  /// discrepancy = Q(s) + sum_k slope_k(s) (p_k - ref_k(s)) over the other fields, where
  /// slope_k(s) and ref_k(s) go linearly from slope_null / null_centre (s = 0) to slope /
  /// centre (s = 1) (a field without slope_null keeps its slope) and Q(s) = delta_null + quad_a s
  /// + quad_b s^2, chosen so that the surrogate has the full scenarios' value and slopes at
  /// both points and the centre's slope in phi there; beyond the centre it goes on with that
  /// slope. Set by anchor().
  double ModelParams::*mechanism = nullptr;
  double mechanism_null = 0, mechanism_centre = 0;
  std::vector<std::vector<double>> slope_null;  ///< per field (empty: none), per feature
  std::vector<double> null_centre;              ///< per field: its value at the second point
  std::vector<double> delta_null;               ///< per feature: full - reduced there
  std::vector<double> quad_a, quad_b;           ///< per feature

  /// Anchors this first-order discrepancy (fields, centre, delta0 and slope set; `phi` one of
  /// the fields, away from `phi_null` at the centre) at a second point without the mechanism:
  /// `second` the parameters there (phi at phi_null), `delta` full - reduced there per feature
  /// (a non-finite one takes delta0), `slopes_there` per field (empty: none measured, the
  /// centre's is kept). Sets the cross-term members above.
  void anchor(double ModelParams::*phi, double phi_null, const ModelParams& second,
              const std::vector<double>& delta,
              const std::vector<std::vector<double>>& slopes_there);
};

struct FeatureSet {
  /// The recordings the conditions point into: a copy owned here (shared, so a copied
  /// FeatureSet stays valid), so the caller's RecordingSet may go out of scope.
  std::shared_ptr<const RecordingSet> source;
  std::vector<Feature> features;
  std::vector<Condition> conditions;
  SeedSpec seed;
  std::vector<std::string> notes;  ///< recordings left out and why, noise estimates
  /// When set, simulate() returns the reduced model corrected towards the full scenarios.
  std::shared_ptr<const Discrepancy> discrepancy;
  /// Simulated features, one per feature, for a parameter set.
  std::vector<double> simulate(const ModelParams& p) const;
  mutable long evaluations = 0;  ///< simulate() calls (for the provenance)
};

/// Hold-out policy: `replicates` holds out the last replicate of every condition with at least
/// three; `none` fits everything.
enum class Holdout { replicates, none };

/// Builds the features of a recording set. Throws seedsim::InputError naming a recording whose
/// phases cannot be found (no contact in a compression, no landing in a drop).
///
/// `held_out_conditions`: labels of conditions (as Condition::label, e.g. "compression 1.5 mm
/// at 20 mm/s", "drop 60 mm") held out whole, beside the `holdout` policy's replicates of the
/// others: no fit reads them, and the held-out fit then tests the model where it was not
/// fitted (a set-up, not only a replicate). Their features' scatter is their own replicates'
/// (shrunk towards their phase's), kept out of the pools the fitted features' scatter is drawn
/// from, so the fitted features are the same with and without them. A label that names no
/// condition, or holding out every condition, is an InputError naming the set and the labels.
FeatureSet build_features(const RecordingSet& set, Holdout holdout,
                          const std::vector<std::string>& held_out_conditions = {});

/// The compression's force at first touch is read from a line through the loading samples
/// from touch to this fraction of the depth, at touch.
inline constexpr double kTouchFraction = 0.03;

/// Adds to `sim` (features of `fs`) the load-cell offset of every compression condition whose
/// offset is not measured (Condition::unknown_offset): the recorded force at first touch minus
/// the simulated one, `touch_sim` (one per condition, N; NaN: none, no offset added). At first
/// touch the contact carries only the trigger force, with or without adhesion, so the offset
/// takes nothing from the withdrawal, where a seed holding soil pulls. FeatureSet::simulate and
/// features_from_recordings apply it, so every comparison sees it.
void touch_offsets(const FeatureSet& fs, std::vector<double>& sim,
                   const std::vector<double>& touch_sim);

/// The correlation of the features' noise across replicates, n x n row-major over all features:
/// each condition's shrunk replicate correlation (Condition::corr) on the diagonal blocks, zero
/// between conditions (their recordings are independent), the identity where a condition has
/// none.
std::vector<double> feature_correlation(const FeatureSet& fs);

/// Whether the replicate scatter of a feature type is pooled relative to the feature's value
/// (compression forces, bounce apexes) or absolutely (times, accelerations, roll-out, angles).
bool scatter_is_relative(Kind kind, const std::string& type);

/// The weight, in degrees of freedom, of the pooled scatter a feature's own replicate variance
/// is shrunk towards (assign_scatter).
inline constexpr double kScatterPriorDof = 4.0;

/// Each feature's scatter (sigma_single, sigma, sigma_holdout) from its fitted replicate values
/// `reps` (one vector per feature of `fs`): its own variance shrunk towards the variance of its
/// type pooled over the conditions of its kind (degree-of-freedom weights; used when two or
/// more conditions give one), else towards the relative scatter of its phase in its condition;
/// the measurement floor below; a t correction for the few degrees of freedom. See features.cpp.
void assign_scatter(std::vector<Feature>& fs, const std::vector<std::vector<double>>& reps,
                    std::vector<std::string>& notes);

/// Simulated trace of the condition's template recording, for the overlay plots: compression
/// force (N) at the template's displacements, drop z (m) at its times.
std::vector<double> simulate_trace(const FeatureSet& fs, const Condition& c, const ModelParams& p);
/// The features of `fs` computed from simulated recordings, one per condition (e.g. full-scenario
/// runs at the conditions), by the same extractors as the observed ones: compression at the
/// depth levels (no offset: a simulation has none), drop with the condition's flight threshold,
/// slide the mean of the simulated trials. A bounce the simulation does not show is 0 and a drop
/// whose phases cannot be found gives NaN features, as in FeatureSet::simulate; so does a null
/// entry (a failed simulation).
std::vector<double> features_from_recordings(const FeatureSet& fs,
                                             const std::vector<const Recording*>& per_condition);

/// The template's observed trace after alignment (compression: force offset removed).
std::vector<double> observed_trace(const Condition& c, const Recording& r);

}  // namespace seedsim::diag
