#pragma once
// Designs of experiments: which parameter sets to simulate.
//
// A Design holds the runs in *coded* units (the statistics live there) together with the
// factors' actual ranges, so every run also has actual values a simulation can use. The
// mapping is linear per factor:
//
//     actual = centre + coded * (high - low) / (2 * coded_limit)
//
// where coded_limit is the coded value that sits on the range limits `low`/`high`. For
// factorial, Plackett-Burman, Box-Behnken, face-centred and circumscribed composite designs
// coded_limit = 1 (the axial points of a circumscribed design fall outside [low, high]); for an
// inscribed composite design coded_limit = alpha, so the axial points land on the limits and the
// factorial cube shrinks inside (this is how the paper's Table 6 reads, see the tests).
//
// Rows are kept in *run order* (the order to simulate in); std_order()[i] gives the standard
// (generator) order of row i, so randomisation never loses the textbook layout.
//
// The sweep contract: generate a design here, call evaluate() with a callback that runs one
// simulation per run and returns the response, then fit a model (model.h) and optimise
// (optimise.h). The callback is called once per run, in run order, from the calling thread.
#include <Eigen/Dense>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace seedsim::calibration {

/// One factor (input parameter) of a design. Aggregate: fields are public and plain-named.
struct Factor {
  std::string name;    ///< column name, e.g. "static_friction"; letters, digits, '_' and '.'
  std::string unit;    ///< a unit from known_units() ("-" for dimensionless)
  double low = -1.0;   ///< actual value at coded -coded_limit
  double high = 1.0;   ///< actual value at coded +coded_limit
  bool dummy = false;  ///< a virtual (dummy) Plackett-Burman column: no physical meaning
};

/// Role of a run in its design (kept so centre points can be found without comparing floats).
enum class PointType { factorial, axial, centre, edge, screening };
std::string_view to_string(PointType t);
std::optional<PointType> point_type_from_string(std::string_view s);

/// A measured or simulated response column: one value per run, NaN while not yet run.
struct Response {
  std::string name;
  std::string unit;
  Eigen::VectorXd values;
};

/// Passed to the response callback of evaluate(): one run's settings.
struct RunPoint {
  std::size_t run = 0;        ///< 0-based position in run order
  std::size_t std_order = 0;  ///< 1-based standard order
  Eigen::VectorXd coded;      ///< all factors, dummies included, in the design's factor order
  Eigen::VectorXd actual;
  const std::vector<Factor>* factors = nullptr;
  /// Actual value of the factor called `name`; throws std::out_of_range for an unknown name.
  double value(std::string_view name) const;
};

class Design {
 public:
  /// `coded` is runs x factors. Throws std::invalid_argument on inconsistent sizes, a factor
  /// with low >= high, or coded_limit <= 0.
  Design(std::string kind, std::vector<Factor> factors, Eigen::MatrixXd coded,
         std::vector<PointType> types, double coded_limit = 1.0);

  const std::string& kind() const { return kind_; }
  const std::vector<Factor>& factors() const { return factors_; }
  std::size_t run_count() const { return static_cast<std::size_t>(coded_.rows()); }
  std::size_t factor_count() const { return factors_.size(); }
  const Eigen::MatrixXd& coded() const { return coded_; }
  Eigen::MatrixXd actual() const;
  const std::vector<PointType>& point_types() const { return types_; }
  const std::vector<std::size_t>& std_order() const { return std_order_; }
  double coded_limit() const { return coded_limit_; }
  std::optional<std::uint64_t> seed() const { return seed_; }
  /// Indices of the non-dummy factors, in order.
  std::vector<std::size_t> real_factors() const;
  std::optional<std::size_t> factor_index(std::string_view name) const;

  double to_actual(std::size_t factor, double coded) const;
  double to_coded(std::size_t factor, double actual) const;

  /// Shuffle the runs (and responses) with a portable Fisher-Yates on std::mt19937_64, so
  /// the same seed gives the same order on every platform and standard library.
  void randomise(std::uint64_t seed);
  /// Undo randomise(): rows back in standard order.
  void sort_standard_order();
  /// Restore a saved layout (used by the CSV reader): std_order[i] of run i, 1-based.
  void set_std_order(std::vector<std::size_t> std_order, std::optional<std::uint64_t> seed);

  const std::vector<Response>& responses() const { return responses_; }
  const Response* response(std::string_view name) const;
  /// Add or replace a response column (values in run order).
  void set_response(Response r);

  /// Append `n` centre points (coded zero for every factor).
  void add_centre_points(std::size_t n);

 private:
  /// Reorders the runs (rows, point types, standard order, responses): new run i is old run
  /// perm[i].
  void reorder_runs(const std::vector<std::size_t>& perm);

  std::string kind_;
  std::vector<Factor> factors_;
  Eigen::MatrixXd coded_;
  std::vector<PointType> types_;
  std::vector<std::size_t> std_order_;
  double coded_limit_;
  std::optional<std::uint64_t> seed_;
  std::vector<Response> responses_;
};

/// Call `fn` once per run (in run order) and store the returned values as response `name`.
using ResponseFunction = std::function<double(const RunPoint&)>;
void evaluate(Design& design, const std::string& name, const std::string& unit,
              const ResponseFunction& fn);

// ---- Generators (standard order; call randomise() afterwards) --------------------------------

/// Plackett-Burman screening design with N = 12, 20 or 24 runs, from the cyclic generators of
/// Plackett & Burman (1946): each row is the previous one shifted right by one, plus a final
/// row of all -1. `factors` are the real factors (at most N-1); the remaining N-1-k columns
/// become dummy factors "dummy_1", ... so the full orthogonal array is kept and the dummies
/// estimate error.
Design plackett_burman(std::size_t runs, std::vector<Factor> factors,
                       std::size_t centre_points = 0);

/// Two-level full factorial 2^k (Yates standard order: first factor alternates fastest).
Design full_factorial(std::vector<Factor> factors, std::size_t centre_points = 0);

/// Two-level fractional factorial 2^(k-p). The first k-p factors form a full factorial; each
/// generator gives one further factor as a product of base factors, written with the letters
/// A, B, C, ... of the base factors, e.g. {"ABC"} for 2^(4-1) with D = ABC, or {"-AB"}.
Design fractional_factorial(std::vector<Factor> factors, const std::vector<std::string>& generators,
                            std::size_t centre_points = 0);

enum class CompositeType { circumscribed, inscribed, face_centred };
std::optional<CompositeType> composite_type_from_string(std::string_view s);
std::string_view to_string(CompositeType t);

/// Central composite design: 2^k factorial cube, 2k axial points at distance alpha, and
/// `centre_points` centre runs. alpha defaults to the rotatable (2^k)^(1/4) for circumscribed
/// and inscribed designs and is 1 for face-centred ones.
Design central_composite(std::vector<Factor> factors, CompositeType type, std::size_t centre_points,
                         std::optional<double> alpha = std::nullopt);

/// Box-Behnken design for 3 to 5 factors: for every pair of factors a 2^2 factorial with the
/// other factors at zero (Box & Behnken 1960 use all pairs for k = 3, 4 and 5), plus centre
/// points: 12, 24 and 40 edge runs.
Design box_behnken(std::vector<Factor> factors, std::size_t centre_points);

/// Rotatable axial distance (2^k)^(1/4) for a full factorial cube of k factors.
double rotatable_alpha(std::size_t k);

}  // namespace seedsim::calibration
