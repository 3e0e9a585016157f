#pragma once
// Inverse use of a fitted surface: which parameter sets give a target response?
//
// One measured angle of repose fixes one number, and a surface of k factors meets the level
// y = target along a (k-1)-dimensional set: a curve for two factors, a surface for three. So
// target_family() returns that whole set, sampled, and select_on_family() then picks one member
// by a *stated* secondary criterion (closest to the design centre, a second response such as
// the slide angle hitting its own target, or any score the caller writes). Reporting only one
// optimiser's answer would hide that the calibration is not unique.
//
// Sampling: the factor whose partial derivative is largest on average over the region is the
// "solved" factor; the others run over a regular grid, and on each grid line every crossing of
// the target is bracketed by a scan and refined by bisection to 1e-12 of the coded range. The
// member chosen is then polished with NLopt's COBYLA under the equality constraint f = target.
// All work is in coded units inside a box (default: the design's coded limits).
#include <Eigen/Dense>
#include <functional>
#include <string>
#include <vector>

#include "calibration/model.h"

namespace seedsim::calibration {

/// A coded box over the model's factors (model_factors() order).
struct Region {
  Eigen::VectorXd lower;
  Eigen::VectorXd upper;
};

/// The box +-coded_limit (the user's ranges) around the design centre.
Region design_region(const LinearModelFit& fit);

struct FamilyPoint {
  Eigen::VectorXd coded;   ///< all design factors (non-model factors at 0)
  Eigen::VectorXd actual;  ///< same, actual units
  double predicted = 0.0;
};

struct TargetFamily {
  double target = 0.0;
  std::vector<std::size_t> factors;  ///< the model factors, in order
  std::size_t solved_factor = 0;     ///< design factor index solved for on each grid line
  std::vector<FamilyPoint> points;
  /// Per model factor: smallest and largest actual value met on the family.
  std::vector<std::pair<double, double>> actual_span() const;
};

/// Sample {x in region : f(x) = target}. `grid` points per free factor (reduced for many
/// factors so at most ~20000 grid lines are scanned).
TargetFamily target_family(const LinearModelFit& fit, double target, const Region& region,
                           std::size_t grid = 41);

/// Lower is better. Receives the coded point over all design factors.
using Score = std::function<double(const Eigen::VectorXd& coded)>;

/// Squared coded distance from the design centre.
Score centre_distance_score(const LinearModelFit& fit);
/// (g(x) - target)^2 for a second fitted response g.
Score second_response_score(const LinearModelFit& second, double target);
/// -(Derringer-Suich two-sided desirability of a second response): 1 at `target`, falling
/// linearly to 0 at `low` and `high`.
Score desirability_score(const LinearModelFit& second, double low, double target, double high);

struct Selection {
  FamilyPoint point;
  double score = 0.0;
  bool polished = false;  ///< the NLopt refinement converged onto the level set
};

/// The family member with the lowest score, polished by constrained minimisation.
Selection select_on_family(const LinearModelFit& fit, const TargetFamily& family,
                           const Region& region, const Score& score);

}  // namespace seedsim::calibration
