#include "diagnosis/stats.h"

#include <algorithm>
#include <boost/math/distributions/chi_squared.hpp>
#include <boost/math/distributions/normal.hpp>
#include <cmath>
#include <limits>
#include <numeric>

namespace seedsim::diag {

double chi2_upper(double x, double dof) {
  if (!(x > 0.0)) return 1.0;
  return boost::math::cdf(boost::math::complement(boost::math::chi_squared(dof), x));
}

double chibar2_p(double lrt) {
  return lrt > 0.0 ? 0.5 * chi2_upper(lrt, 1.0) : 1.0;
}

double normal_upper(double z) {
  return boost::math::cdf(boost::math::complement(boost::math::normal(), z));
}

double normal_quantile(double p) {
  return boost::math::quantile(boost::math::normal(), p);
}

std::vector<double> holm(const std::vector<double>& p) {
  const std::size_t m = p.size();
  std::vector<std::size_t> order(m);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return p[a] < p[b]; });
  std::vector<double> adj(m);
  double running = 0.0;
  for (std::size_t r = 0; r < m; ++r) {
    const double v = std::min(1.0, static_cast<double>(m - r) * p[order[r]]);
    running = std::max(running, v);
    adj[order[r]] = running;
  }
  return adj;
}

double aicc(double minus2_log_l, int k, double n) {
  if (n <= k + 1) return std::numeric_limits<double>::infinity();
  return minus2_log_l + 2.0 * k + 2.0 * k * (k + 1.0) / (n - k - 1.0);
}

double bic(double minus2_log_l, int k, double n) {
  return minus2_log_l + k * std::log(n);
}

ProfileInterval profile_interval(const std::function<double(double)>& profile, double best,
                                 double chi2_min, double lower, double upper, double step,
                                 double level, double tol) {
  ProfileInterval out;
  const double target = chi2_min + level;
  auto side = [&](double dir, double bound, double& end, bool& at_bound) {
    double inside = best;  // profile <= target here
    double d = std::max(step, tol);
    for (;;) {
      const double x = best + dir * d;
      if (dir * (x - bound) >= 0) {
        ++out.evaluations;
        if (profile(bound) <= target) {
          end = bound;
          at_bound = true;
          return;
        }
        d = dir * (bound - best);
        break;
      }
      ++out.evaluations;
      if (profile(x) > target) break;
      inside = x;
      d *= 2.0;
    }
    double outside = best + dir * d;  // profile > target here
    while (std::abs(outside - inside) > tol) {
      const double mid = 0.5 * (inside + outside);
      ++out.evaluations;
      (profile(mid) <= target ? inside : outside) = mid;
    }
    end = 0.5 * (inside + outside);
  };
  side(-1.0, lower, out.lo, out.lo_at_bound);
  side(+1.0, upper, out.hi, out.hi_at_bound);
  return out;
}

}  // namespace seedsim::diag
