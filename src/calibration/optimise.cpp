#include "calibration/optimise.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlopt.hpp>
#include <stdexcept>

namespace seedsim::calibration {

Region design_region(const LinearModelFit& fit) {
  const auto q = static_cast<Eigen::Index>(fit.model_factors().size());
  return Region{Eigen::VectorXd::Constant(q, -fit.coded_limit()),
                Eigen::VectorXd::Constant(q, fit.coded_limit())};
}

std::vector<std::pair<double, double>> TargetFamily::actual_span() const {
  std::vector<std::pair<double, double>> span(
      factors.size(),
      {std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()});
  for (const FamilyPoint& p : points) {
    for (std::size_t i = 0; i < factors.size(); ++i) {
      const double v = p.actual(static_cast<Eigen::Index>(factors[i]));
      span[i].first = std::min(span[i].first, v);
      span[i].second = std::max(span[i].second, v);
    }
  }
  return span;
}

namespace {

FamilyPoint make_point(const LinearModelFit& fit, const Eigen::VectorXd& coded) {
  FamilyPoint p;
  p.coded = coded;
  p.actual.resize(coded.size());
  for (Eigen::Index j = 0; j < coded.size(); ++j) {
    p.actual(j) = fit.to_actual(static_cast<std::size_t>(j), coded(j));
  }
  p.predicted = fit.predict_coded(coded);
  return p;
}

void check_region(const LinearModelFit& fit, const Region& region) {
  const auto q = static_cast<Eigen::Index>(fit.model_factors().size());
  if (region.lower.size() != q || region.upper.size() != q) {
    throw std::invalid_argument("optimise: the region must have one bound per model factor");
  }
  if (((region.upper - region.lower).array() <= 0.0).any()) {
    throw std::invalid_argument("optimise: each region bound needs lower < upper");
  }
}

}  // namespace

TargetFamily target_family(const LinearModelFit& fit, double target, const Region& region,
                           std::size_t grid) {
  check_region(fit, region);
  const std::vector<std::size_t>& mf = fit.model_factors();
  const std::size_t q = mf.size();
  if (q == 0) throw std::invalid_argument("optimise: the model has no factors");
  const auto k = static_cast<Eigen::Index>(fit.factors().size());
  grid = std::max<std::size_t>(grid, 2);
  // Keep the number of grid lines bounded for many factors.
  while (q > 1 && std::pow(static_cast<double>(grid), static_cast<double>(q - 1)) > 20000.0 &&
         grid > 3)
    --grid;

  // Solve along the most influential factor: its level lines are the least steep, so each
  // grid line meets the target at most a few times and the sampled family is evenly spread.
  std::vector<double> influence(q, 0.0);
  {
    const std::size_t probes = 7;
    const std::size_t total = static_cast<std::size_t>(
        std::pow(static_cast<double>(probes), static_cast<double>(std::min<std::size_t>(q, 4))));
    for (std::size_t n = 0; n < total; ++n) {
      Eigen::VectorXd x = Eigen::VectorXd::Zero(k);
      std::size_t rem = n;
      for (std::size_t i = 0; i < std::min<std::size_t>(q, 4); ++i) {
        const double t = static_cast<double>(rem % probes) / static_cast<double>(probes - 1);
        rem /= probes;
        const auto ii = static_cast<Eigen::Index>(i);
        x(static_cast<Eigen::Index>(mf[i])) =
            region.lower(ii) + t * (region.upper(ii) - region.lower(ii));
      }
      const Eigen::VectorXd g = fit.gradient_coded(x);
      for (std::size_t i = 0; i < q; ++i) {
        const auto ii = static_cast<Eigen::Index>(i);
        influence[i] +=
            std::abs(g(static_cast<Eigen::Index>(mf[i]))) * (region.upper(ii) - region.lower(ii));
      }
    }
  }
  const std::size_t s = static_cast<std::size_t>(
      std::max_element(influence.begin(), influence.end()) - influence.begin());

  TargetFamily fam;
  fam.target = target;
  fam.factors = mf;
  fam.solved_factor = mf[s];
  const auto si = static_cast<Eigen::Index>(s);
  const auto sf = static_cast<Eigen::Index>(mf[s]);
  const double lo = region.lower(si);
  const double hi = region.upper(si);
  const std::size_t scan = 128;

  std::size_t lines = 1;
  for (std::size_t i = 0; i + 1 < q; ++i) lines *= grid;
  for (std::size_t n = 0; n < lines; ++n) {
    Eigen::VectorXd x = Eigen::VectorXd::Zero(k);
    std::size_t rem = n;
    for (std::size_t i = 0; i < q; ++i) {
      if (i == s) continue;
      const double t = static_cast<double>(rem % grid) / static_cast<double>(grid - 1);
      rem /= grid;
      const auto ii = static_cast<Eigen::Index>(i);
      x(static_cast<Eigen::Index>(mf[i])) =
          region.lower(ii) + t * (region.upper(ii) - region.lower(ii));
    }
    auto g = [&](double v) {
      x(sf) = v;
      return fit.predict_coded(x) - target;
    };
    double a = lo;
    double ga = g(a);
    for (std::size_t step = 1; step <= scan; ++step) {
      const double b = lo + (hi - lo) * static_cast<double>(step) / static_cast<double>(scan);
      const double gb = g(b);
      if (ga == 0.0) {
        x(sf) = a;
        fam.points.push_back(make_point(fit, x));
      } else if ((ga < 0.0) != (gb < 0.0) && gb != 0.0) {
        double l = a, r = b, gl = ga;
        while (r - l > 1e-12 * (hi - lo)) {
          const double m = 0.5 * (l + r);
          const double gm = g(m);
          if ((gm < 0.0) == (gl < 0.0)) {
            l = m;
            gl = gm;
          } else {
            r = m;
          }
        }
        x(sf) = 0.5 * (l + r);
        fam.points.push_back(make_point(fit, x));
      }
      a = b;
      ga = gb;
    }
    if (ga == 0.0) {
      x(sf) = hi;
      fam.points.push_back(make_point(fit, x));
    }
  }
  return fam;
}

Score centre_distance_score(const LinearModelFit& fit) {
  const std::vector<std::size_t> mf = fit.model_factors();
  return [mf](const Eigen::VectorXd& x) {
    double d = 0.0;
    for (std::size_t f : mf) d += x(static_cast<Eigen::Index>(f)) * x(static_cast<Eigen::Index>(f));
    return d;
  };
}

Score second_response_score(const LinearModelFit& second, double target) {
  return [&second, target](const Eigen::VectorXd& x) {
    const double r = second.predict_coded(x) - target;
    return r * r;
  };
}

Score desirability_score(const LinearModelFit& second, double low, double target, double high) {
  if (!(low < target && target < high)) {
    throw std::invalid_argument("desirability: needs low < target < high");
  }
  return [&second, low, target, high](const Eigen::VectorXd& x) {
    const double y = second.predict_coded(x);
    double d = 0.0;
    if (y > low && y <= target) d = (y - low) / (target - low);
    if (y > target && y < high) d = (high - y) / (high - target);
    return -d;
  };
}

namespace {

struct PolishData {
  const LinearModelFit* fit;
  const Score* score;
  const std::vector<std::size_t>* mf;
  Eigen::VectorXd base;
  double target;
};

Eigen::VectorXd expand(const PolishData& d, const std::vector<double>& v) {
  Eigen::VectorXd x = d.base;
  for (std::size_t i = 0; i < v.size(); ++i) x(static_cast<Eigen::Index>((*d.mf)[i])) = v[i];
  return x;
}

double polish_objective(unsigned, const double* v, double*, void* data) {
  const auto& d = *static_cast<PolishData*>(data);
  return (*d.score)(expand(d, std::vector<double>(v, v + d.mf->size())));
}

double polish_constraint(unsigned, const double* v, double*, void* data) {
  const auto& d = *static_cast<PolishData*>(data);
  return d.fit->predict_coded(expand(d, std::vector<double>(v, v + d.mf->size()))) - d.target;
}

}  // namespace

Selection select_on_family(const LinearModelFit& fit, const TargetFamily& family,
                           const Region& region, const Score& score) {
  check_region(fit, region);
  if (family.points.empty()) {
    throw std::invalid_argument("optimise: the target " + std::to_string(family.target) +
                                " is not reached inside the region (empty family)");
  }
  std::size_t best = 0;
  double best_score = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < family.points.size(); ++i) {
    const double sc = score(family.points[i].coded);
    if (sc < best_score) {
      best_score = sc;
      best = i;
    }
  }
  Selection sel{family.points[best], best_score, false};

  const std::vector<std::size_t>& mf = fit.model_factors();
  PolishData data{&fit, &score, &mf, family.points[best].coded, family.target};
  nlopt::opt opt(nlopt::LN_COBYLA, static_cast<unsigned>(mf.size()));
  std::vector<double> lb(mf.size()), ub(mf.size()), v(mf.size());
  for (std::size_t i = 0; i < mf.size(); ++i) {
    lb[i] = region.lower(static_cast<Eigen::Index>(i));
    ub[i] = region.upper(static_cast<Eigen::Index>(i));
    v[i] = data.base(static_cast<Eigen::Index>(mf[i]));
  }
  opt.set_lower_bounds(lb);
  opt.set_upper_bounds(ub);
  opt.set_min_objective(polish_objective, &data);
  opt.add_equality_constraint(polish_constraint, &data, 1e-10);
  opt.set_xtol_abs(1e-10);
  opt.set_maxeval(4000);
  opt.set_initial_step(0.02 * (region.upper - region.lower).maxCoeff());
  double value = 0.0;
  try {
    opt.optimize(v, value);
  } catch (const std::exception&) {
    return sel;  // keep the best sampled member
  }
  const Eigen::VectorXd x = expand(data, v);
  if (std::abs(fit.predict_coded(x) - family.target) < 1e-7 && score(x) <= best_score) {
    sel.point = make_point(fit, x);
    sel.score = score(x);
    sel.polished = true;
  }
  return sel;
}

}  // namespace seedsim::calibration
