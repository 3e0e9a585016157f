#pragma once
// The catalogue of mechanisms the diagnosis can name. Each is a nested switch (diagnosis.md
// 3.1): one parameter phi whose null value is the model without it, a physically plausible
// range, and words for the report: what it is, where its fingerprint is, and the experiment that
// reveals it when other parameters hide it. One table, in mechanisms.cpp.
//
// The baseline parameters (always calibrated) are listed here too, so every parameter of the
// reduced model has one name, one unit and one range.
#include <string>
#include <vector>

#include "diagnosis/reduced_model.h"

namespace seedsim::diag {

struct ParameterInfo {
  std::string name;  ///< as in the JSON report and model.toml
  std::string unit;
  double lower = 0.0, upper = 1.0;  ///< plausible range; the refit is bounded to it
  bool log_scale = false;           ///< optimise log(value)
  double ModelParams::*field = nullptr;
};

struct Mechanism {
  std::string name;  ///< normal_adhesion, plasticity, ...
  ParameterInfo parameter;
  double null_value = 0.0;  ///< the model without the mechanism
  /// The null sits on the boundary of the range (phi >= 0): the likelihood-ratio test uses the
  /// 50:50 chi-bar-square mixture. False for a two-sided parameter (tangential stiffness).
  bool on_boundary = true;
  double probe_step = 0.0;  ///< the finite step of the signature ds/dphi at the null
  std::string description;  ///< what the physics is, in words
  std::string fingerprint;  ///< where the residual lives when it is missing
  std::string reveal;       ///< the experiment or phase that shows it when it is hidden
  std::vector<std::string> requires_on;  ///< mechanisms it needs (adhesion needs plasticity)
};

/// A value's normalised coordinate in its range: [0, 1] from lower to upper, linear, or in its
/// logarithm for a log-scaled parameter (outside the range it goes outside [0, 1]).
double to_unit(const ParameterInfo& i, double v);
/// Its inverse, clamped to the range.
double from_unit(const ParameterInfo& i, double u);

/// The baseline parameters: effective_modulus, restitution, static_friction.
const std::vector<ParameterInfo>& baseline_parameters();
/// The six mechanisms, in the order of the issue.
const std::vector<Mechanism>& mechanisms();
/// Throws std::invalid_argument naming the unknown mechanism.
const Mechanism& mechanism(const std::string& name);

}  // namespace seedsim::diag
