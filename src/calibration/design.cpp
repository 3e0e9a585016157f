#include "calibration/design.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <stdexcept>

namespace seedsim::calibration {

std::string_view to_string(PointType t) {
  switch (t) {
    case PointType::factorial:
      return "factorial";
    case PointType::axial:
      return "axial";
    case PointType::centre:
      return "centre";
    case PointType::edge:
      return "edge";
    case PointType::screening:
      return "screening";
  }
  return "?";
}

std::optional<PointType> point_type_from_string(std::string_view s) {
  for (PointType t : {PointType::factorial, PointType::axial, PointType::centre, PointType::edge,
                      PointType::screening}) {
    if (s == to_string(t)) return t;
  }
  return std::nullopt;
}

std::string_view to_string(CompositeType t) {
  switch (t) {
    case CompositeType::circumscribed:
      return "circumscribed";
    case CompositeType::inscribed:
      return "inscribed";
    case CompositeType::face_centred:
      return "face_centred";
  }
  return "?";
}

std::optional<CompositeType> composite_type_from_string(std::string_view s) {
  if (s == "circumscribed" || s == "ccc") return CompositeType::circumscribed;
  if (s == "inscribed" || s == "cci") return CompositeType::inscribed;
  if (s == "face_centred" || s == "face-centred" || s == "ccf") return CompositeType::face_centred;
  return std::nullopt;
}

double RunPoint::value(std::string_view name) const {
  if (factors != nullptr) {
    for (std::size_t j = 0; j < factors->size(); ++j) {
      if ((*factors)[j].name == name) return actual(static_cast<Eigen::Index>(j));
    }
  }
  throw std::out_of_range("no factor called '" + std::string(name) + "' in this design");
}

Design::Design(std::string kind, std::vector<Factor> factors, Eigen::MatrixXd coded,
               std::vector<PointType> types, double coded_limit)
    : kind_(std::move(kind)),
      factors_(std::move(factors)),
      coded_(std::move(coded)),
      types_(std::move(types)),
      coded_limit_(coded_limit) {
  if (static_cast<std::size_t>(coded_.cols()) != factors_.size()) {
    throw std::invalid_argument("design: " + std::to_string(coded_.cols()) + " coded columns for " +
                                std::to_string(factors_.size()) + " factors");
  }
  if (types_.size() != run_count()) {
    throw std::invalid_argument("design: point types do not match the number of runs");
  }
  if (!(coded_limit_ > 0.0)) throw std::invalid_argument("design: coded_limit must be > 0");
  for (const Factor& f : factors_) {
    if (!(f.low < f.high)) {
      throw std::invalid_argument("design: factor '" + f.name + "' needs low < high");
    }
  }
  std_order_.resize(run_count());
  std::iota(std_order_.begin(), std_order_.end(), std::size_t{1});
}

Eigen::MatrixXd Design::actual() const {
  Eigen::MatrixXd a(coded_.rows(), coded_.cols());
  for (Eigen::Index i = 0; i < coded_.rows(); ++i) {
    for (Eigen::Index j = 0; j < coded_.cols(); ++j) {
      a(i, j) = to_actual(static_cast<std::size_t>(j), coded_(i, j));
    }
  }
  return a;
}

std::vector<std::size_t> Design::real_factors() const {
  std::vector<std::size_t> idx;
  for (std::size_t j = 0; j < factors_.size(); ++j) {
    if (!factors_[j].dummy) idx.push_back(j);
  }
  return idx;
}

std::optional<std::size_t> Design::factor_index(std::string_view name) const {
  for (std::size_t j = 0; j < factors_.size(); ++j) {
    if (factors_[j].name == name) return j;
  }
  return std::nullopt;
}

double Design::to_actual(std::size_t factor, double coded) const {
  const Factor& f = factors_.at(factor);
  return 0.5 * (f.low + f.high) + coded * (f.high - f.low) / (2.0 * coded_limit_);
}

double Design::to_coded(std::size_t factor, double actual) const {
  const Factor& f = factors_.at(factor);
  return (actual - 0.5 * (f.low + f.high)) * 2.0 * coded_limit_ / (f.high - f.low);
}

namespace {

// Reorder rows so that new row i is old row perm[i].
template <class T>
std::vector<T> permuted(const std::vector<T>& v, const std::vector<std::size_t>& perm) {
  std::vector<T> out;
  out.reserve(v.size());
  for (std::size_t p : perm) out.push_back(v[p]);
  return out;
}

}  // namespace

void Design::set_std_order(std::vector<std::size_t> std_order, std::optional<std::uint64_t> seed) {
  if (std_order.size() != run_count()) {
    throw std::invalid_argument("design: std_order has the wrong length");
  }
  std_order_ = std::move(std_order);
  seed_ = seed;
}

void Design::reorder_runs(const std::vector<std::size_t>& perm) {
  Eigen::MatrixXd c(coded_.rows(), coded_.cols());
  for (std::size_t i = 0; i < perm.size(); ++i) {
    c.row(static_cast<Eigen::Index>(i)) = coded_.row(static_cast<Eigen::Index>(perm[i]));
  }
  coded_ = std::move(c);
  types_ = permuted(types_, perm);
  std_order_ = permuted(std_order_, perm);
  for (Response& r : responses_) {
    Eigen::VectorXd v(r.values.size());
    for (std::size_t i = 0; i < perm.size(); ++i) {
      v(static_cast<Eigen::Index>(i)) = r.values(static_cast<Eigen::Index>(perm[i]));
    }
    r.values = std::move(v);
  }
}

void Design::randomise(std::uint64_t seed) {
  sort_standard_order();
  // Fisher-Yates with our own uniform draw: std::shuffle and std::uniform_int_distribution are
  // implementation-defined, mt19937_64's output sequence is not.
  std::mt19937_64 rng(seed);
  std::vector<std::size_t> perm(run_count());
  std::iota(perm.begin(), perm.end(), std::size_t{0});
  for (std::size_t i = perm.size(); i > 1; --i) {
    // Unbiased draw in [0, i) by rejection.
    const std::uint64_t n = i;
    const std::uint64_t limit =
        std::numeric_limits<std::uint64_t>::max() - std::numeric_limits<std::uint64_t>::max() % n;
    std::uint64_t r = rng();
    while (r >= limit) r = rng();
    std::swap(perm[i - 1], perm[static_cast<std::size_t>(r % n)]);
  }
  reorder_runs(perm);
  seed_ = seed;
}

void Design::sort_standard_order() {
  std::vector<std::size_t> perm(run_count());
  std::iota(perm.begin(), perm.end(), std::size_t{0});
  std::stable_sort(perm.begin(), perm.end(),
                   [&](std::size_t a, std::size_t b) { return std_order_[a] < std_order_[b]; });
  reorder_runs(perm);
  seed_.reset();
}

const Response* Design::response(std::string_view name) const {
  for (const Response& r : responses_) {
    if (r.name == name) return &r;
  }
  return nullptr;
}

void Design::set_response(Response r) {
  if (static_cast<std::size_t>(r.values.size()) != run_count()) {
    throw std::invalid_argument("design: response '" + r.name + "' has " +
                                std::to_string(r.values.size()) + " values for " +
                                std::to_string(run_count()) + " runs");
  }
  for (Response& old : responses_) {
    if (old.name == r.name) {
      old = std::move(r);
      return;
    }
  }
  responses_.push_back(std::move(r));
}

void Design::add_centre_points(std::size_t n) {
  const Eigen::Index old_rows = coded_.rows();
  coded_.conservativeResize(old_rows + static_cast<Eigen::Index>(n), Eigen::NoChange);
  coded_.bottomRows(static_cast<Eigen::Index>(n)).setZero();
  std::size_t next =
      std_order_.empty() ? 1 : *std::max_element(std_order_.begin(), std_order_.end()) + 1;
  for (std::size_t i = 0; i < n; ++i) {
    types_.push_back(PointType::centre);
    std_order_.push_back(next++);
  }
  for (Response& r : responses_) {
    r.values.conservativeResize(coded_.rows());
    r.values.tail(static_cast<Eigen::Index>(n)).setConstant(std::nan(""));
  }
}

void evaluate(Design& design, const std::string& name, const std::string& unit,
              const ResponseFunction& fn) {
  const Eigen::MatrixXd actual = design.actual();
  Eigen::VectorXd values(static_cast<Eigen::Index>(design.run_count()));
  for (std::size_t i = 0; i < design.run_count(); ++i) {
    const auto ii = static_cast<Eigen::Index>(i);
    RunPoint p;
    p.run = i;
    p.std_order = design.std_order()[i];
    p.coded = design.coded().row(ii).transpose();
    p.actual = actual.row(ii).transpose();
    p.factors = &design.factors();
    values(ii) = fn(p);
  }
  design.set_response(Response{name, unit, std::move(values)});
}

// ---- Generators -----------------------------------------------------------------------------

namespace {

// First rows of the cyclic Plackett-Burman designs (Plackett & Burman 1946, Biometrika 33,
// 305-325, table for N = 12, 20, 24). The N = 12 row is the one the paper's Table 4 starts with.
const char* pb_generator(std::size_t runs) {
  switch (runs) {
    case 12:
      return "++-+++---+-";
    case 20:
      return "++--++++-+-+----++-";
    case 24:
      return "+++++-+-++--++--+-+----";
    default:
      return nullptr;
  }
}

Eigen::MatrixXd two_level_full(std::size_t k) {
  const std::size_t n = std::size_t{1} << k;
  Eigen::MatrixXd m(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(k));
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < k; ++j) {
      m(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = ((i >> j) & 1U) ? 1.0 : -1.0;
    }
  }
  return m;
}

void require_factors(const std::vector<Factor>& f, std::size_t min, std::size_t max,
                     const std::string& what) {
  if (f.size() < min || f.size() > max) {
    throw std::invalid_argument(what + " needs " + std::to_string(min) + " to " +
                                std::to_string(max) + " factors, got " + std::to_string(f.size()));
  }
}

}  // namespace

Design plackett_burman(std::size_t runs, std::vector<Factor> factors, std::size_t centre_points) {
  const char* gen = pb_generator(runs);
  if (gen == nullptr) {
    throw std::invalid_argument(
        "Plackett-Burman designs are available for 12, 20 and 24 runs, not " +
        std::to_string(runs));
  }
  const std::size_t cols = runs - 1;
  require_factors(factors, 1, cols, "a " + std::to_string(runs) + "-run Plackett-Burman design");
  for (std::size_t d = 1; factors.size() < cols; ++d) {
    factors.push_back(Factor{"dummy_" + std::to_string(d), "-", -1.0, 1.0, true});
  }
  Eigen::MatrixXd m(static_cast<Eigen::Index>(runs), static_cast<Eigen::Index>(cols));
  for (std::size_t i = 0; i + 1 < runs; ++i) {
    for (std::size_t j = 0; j < cols; ++j) {
      // Row i is the generator shifted right i times: element j comes from generator[j - i].
      const std::size_t src = (j + cols - i % cols) % cols;
      m(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = gen[src] == '+' ? 1.0 : -1.0;
    }
  }
  m.row(static_cast<Eigen::Index>(runs - 1)).setConstant(-1.0);
  Design d("plackett_burman", std::move(factors), std::move(m),
           std::vector<PointType>(runs, PointType::screening), 1.0);
  d.add_centre_points(centre_points);
  return d;
}

Design full_factorial(std::vector<Factor> factors, std::size_t centre_points) {
  require_factors(factors, 1, 12, "a full factorial design");
  Eigen::MatrixXd m = two_level_full(factors.size());
  const auto n = static_cast<std::size_t>(m.rows());
  Design d("full_factorial", std::move(factors), std::move(m),
           std::vector<PointType>(n, PointType::factorial), 1.0);
  d.add_centre_points(centre_points);
  return d;
}

Design fractional_factorial(std::vector<Factor> factors, const std::vector<std::string>& generators,
                            std::size_t centre_points) {
  if (generators.empty() || generators.size() >= factors.size()) {
    throw std::invalid_argument("a fractional factorial 2^(k-p) needs 1 <= p < k generators");
  }
  const std::size_t base = factors.size() - generators.size();
  if (base > 12) throw std::invalid_argument("fractional factorial: too many base factors");
  Eigen::MatrixXd m(Eigen::Index{1} << base, static_cast<Eigen::Index>(factors.size()));
  m.leftCols(static_cast<Eigen::Index>(base)) = two_level_full(base);
  for (std::size_t g = 0; g < generators.size(); ++g) {
    const std::string& word = generators[g];
    double sign = 1.0;
    std::vector<std::size_t> letters;
    for (std::size_t c = 0; c < word.size(); ++c) {
      const char ch = word[c];
      if (c == 0 && (ch == '-' || ch == '+')) {
        sign = ch == '-' ? -1.0 : 1.0;
        continue;
      }
      const int idx = (ch >= 'A' && ch <= 'Z')   ? ch - 'A'
                      : (ch >= 'a' && ch <= 'z') ? ch - 'a'
                                                 : -1;
      if (idx < 0 || static_cast<std::size_t>(idx) >= base) {
        throw std::invalid_argument("fractional factorial: generator '" + word +
                                    "' may only use the base factor letters A.." +
                                    std::string(1, static_cast<char>('A' + base - 1)));
      }
      if (std::find(letters.begin(), letters.end(), static_cast<std::size_t>(idx)) !=
          letters.end()) {
        throw std::invalid_argument("fractional factorial: generator '" + word +
                                    "' repeats a letter");
      }
      letters.push_back(static_cast<std::size_t>(idx));
    }
    if (letters.size() < 2) {
      throw std::invalid_argument("fractional factorial: generator '" + word +
                                  "' needs at least two letters (else it aliases a main effect)");
    }
    for (Eigen::Index i = 0; i < m.rows(); ++i) {
      double v = sign;
      for (std::size_t l : letters) v *= m(i, static_cast<Eigen::Index>(l));
      m(i, static_cast<Eigen::Index>(base + g)) = v;
    }
  }
  // Two generators giving identical (or opposite) columns would alias two main effects.
  for (Eigen::Index a = 0; a < m.cols(); ++a) {
    for (Eigen::Index b = a + 1; b < m.cols(); ++b) {
      if (std::abs(m.col(a).dot(m.col(b))) == static_cast<double>(m.rows())) {
        throw std::invalid_argument("fractional factorial: the generators alias two main effects");
      }
    }
  }
  const auto n = static_cast<std::size_t>(m.rows());
  Design d("fractional_factorial", std::move(factors), std::move(m),
           std::vector<PointType>(n, PointType::factorial), 1.0);
  d.add_centre_points(centre_points);
  return d;
}

double rotatable_alpha(std::size_t k) {
  return std::pow(std::ldexp(1.0, static_cast<int>(k)), 0.25);
}

Design central_composite(std::vector<Factor> factors, CompositeType type, std::size_t centre_points,
                         std::optional<double> alpha) {
  require_factors(factors, 2, 10, "a central composite design");
  const std::size_t k = factors.size();
  double a = alpha.value_or(type == CompositeType::face_centred ? 1.0 : rotatable_alpha(k));
  if (type == CompositeType::face_centred && alpha && *alpha != 1.0) {
    throw std::invalid_argument("a face-centred composite design has alpha = 1");
  }
  if (!(a > 0.0)) throw std::invalid_argument("central composite design: alpha must be > 0");
  const Eigen::MatrixXd cube = two_level_full(k);
  const Eigen::Index nf = cube.rows();
  const auto nk = static_cast<Eigen::Index>(k);
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(nf + 2 * nk, nk);
  m.topRows(nf) = cube;
  std::vector<PointType> types(static_cast<std::size_t>(nf), PointType::factorial);
  for (Eigen::Index j = 0; j < nk; ++j) {
    m(nf + 2 * j, j) = -a;
    m(nf + 2 * j + 1, j) = a;
    types.push_back(PointType::axial);
    types.push_back(PointType::axial);
  }
  // Inscribed: the axial points sit on the user's limits, so coded +-alpha <-> low/high.
  const double limit = type == CompositeType::inscribed ? a : 1.0;
  Design d("ccd_" + std::string(to_string(type)), std::move(factors), std::move(m),
           std::move(types), limit);
  d.add_centre_points(centre_points);
  return d;
}

Design box_behnken(std::vector<Factor> factors, std::size_t centre_points) {
  require_factors(factors, 3, 5, "a Box-Behnken design");
  const auto k = static_cast<Eigen::Index>(factors.size());
  std::vector<Eigen::VectorXd> rows;
  for (Eigen::Index a = 0; a < k; ++a) {
    for (Eigen::Index b = a + 1; b < k; ++b) {
      for (int s = 0; s < 4; ++s) {
        Eigen::VectorXd r = Eigen::VectorXd::Zero(k);
        r(a) = (s & 1) ? 1.0 : -1.0;
        r(b) = (s & 2) ? 1.0 : -1.0;
        rows.push_back(r);
      }
    }
  }
  Eigen::MatrixXd m(static_cast<Eigen::Index>(rows.size()), k);
  for (std::size_t i = 0; i < rows.size(); ++i) m.row(static_cast<Eigen::Index>(i)) = rows[i];
  const std::size_t n = rows.size();
  Design d("box_behnken", std::move(factors), std::move(m),
           std::vector<PointType>(n, PointType::edge), 1.0);
  d.add_centre_points(centre_points);
  return d;
}

}  // namespace seedsim::calibration
