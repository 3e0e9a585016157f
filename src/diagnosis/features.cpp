#include "diagnosis/features.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <sstream>
#include <stdexcept>

#include "common/error.h"
#include "diagnosis/stats.h"
#include "io/csv.h"

namespace seedsim::diag {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double median(std::vector<double> v) {
  if (v.empty()) return kNaN;
  const std::size_t k = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(k), v.end());
  double m = v[k];
  if (v.size() % 2 == 0) {
    m = 0.5 * (m + *std::max_element(v.begin(), v.begin() + static_cast<long>(k)));
  }
  return m;
}

double mad_sigma(const std::vector<double>& v) {
  const double m = median(v);
  std::vector<double> d;
  for (double x : v) d.push_back(std::abs(x - m));
  return 1.4826 * median(d);
}

std::string mm(double metres) {
  std::ostringstream s;
  s.precision(3);
  s << metres * 1e3;
  return s.str();
}

// ---- compression --------------------------------------------------------------------------

const std::vector<double> kLoadLevels = {0.2, 0.4, 0.6, 0.8, 0.95};
const std::vector<double> kUnloadLevels = {0.95, 0.9, 0.85, 0.8, 0.75, 0.7, 0.65, 0.6,
                                           0.55, 0.5, 0.4,  0.3, 0.2,  0.1, 0.05};
constexpr double kHalfWindow = 0.025;     // of the depth
constexpr double kDetachedBelow = -5e-5;  // m: detached once the probe is this far above touch

struct CompressionValues {
  std::vector<double> v;           // loading levels, unloading levels, detached
  std::vector<int> samples;        // samples averaged per feature
  std::vector<double> t_lo, t_hi;  // time windows
  double offset = 0, noise = 0;
  int n_ref = 0;        ///< samples the offset was estimated from
  double touch = kNaN;  ///< force at first touch (kTouchFraction), offset removed
};

CompressionValues compression_values(const std::vector<double>& t, const std::vector<double>& d,
                                     const std::vector<double>& f, double depth, bool measure,
                                     const std::filesystem::path& file) {
  CompressionValues out;
  const std::size_t i_max =
      static_cast<std::size_t>(std::max_element(d.begin(), d.end()) - d.begin());
  if (d[i_max] <= 0.0)
    throw InputError(file, "compression recording never passes first touch (displacement <= 0)");
  if (measure) {
    // The zero of the load cell from every sample without contact: the approach and, after
    // detachment, the withdrawal (a seed that is not touching the soil carries no force, with
    // or without adhesion). The offset's own error is common to every feature of the recording
    // (a shift the diagonal feature covariance does not see), so it is kept small by using all
    // these samples, and its standard error is added to every feature's floor.
    // A recording without an approach (a texture analyser that starts at its trigger, as the
    // scenarios' recordings do) has no sample known to carry no force: after detachment a clump
    // can still hold soil it lifted (the full-scenario twins end their withdrawal at -6 mN), so
    // the tail alone would take the held seed's pull for the zero and erase the pull-off. Then
    // the load cell is taken as tared (offset 0) and the unknown offset is left in the features.
    // (The tail still gives the noise: its scatter about its own median.)
    std::vector<double> pre, tail;
    for (std::size_t i = 0; i < i_max; ++i)
      if (d[i] < -2e-5) pre.push_back(f[i]);
    for (std::size_t i = i_max; i < d.size(); ++i)
      if (d[i] < 2.0 * kDetachedBelow) tail.push_back(f[i]);
    if (pre.size() >= 5) {
      pre.insert(pre.end(), tail.begin(), tail.end());
    } else if (tail.size() >= 5) {
      out.noise = mad_sigma(tail);
    }
    if (pre.size() >= 5) {
      out.offset = std::accumulate(pre.begin(), pre.end(), 0.0) / static_cast<double>(pre.size());
      out.noise = mad_sigma(pre);
      out.n_ref = static_cast<int>(pre.size());
    }
  }
  auto window = [&](std::size_t a, std::size_t b, double lo, double hi) {
    double sum = 0, tl = kNaN, th = kNaN;
    int n = 0;
    std::size_t nearest = a;
    double best = std::numeric_limits<double>::infinity();
    const double mid = 0.5 * (lo + hi);
    for (std::size_t i = a; i < b; ++i) {
      if (std::abs(d[i] - mid) < best) {
        best = std::abs(d[i] - mid);
        nearest = i;
      }
      if (d[i] < lo || d[i] > hi) continue;
      sum += f[i] - out.offset;
      if (n == 0) tl = t[i];
      th = t[i];
      ++n;
    }
    if (n == 0 && b > a) {
      sum = f[nearest] - out.offset;
      tl = th = t[nearest];
      n = 1;
    }
    out.v.push_back(n > 0 ? sum / n : kNaN);
    out.samples.push_back(std::max(n, 1));
    out.t_lo.push_back(std::min(tl, th));
    out.t_hi.push_back(std::max(tl, th));
  };
  {
    // the force at first touch: a least-squares line through the loading samples from touch to
    // kTouchFraction of the depth, read at touch (the rise is steep there, so a line keeps two
    // sampling grids comparable); one sample: its value; none: the first past touch
    const double reach = kTouchFraction * depth;
    double n = 0, sd = 0, sf = 0, sdd = 0, sdf = 0;
    std::size_t first = i_max;
    for (std::size_t i = 0; i < i_max; ++i) {
      if (d[i] < 0.0) continue;
      first = std::min(first, i);
      if (d[i] > reach) continue;
      const double x = d[i], y = f[i] - out.offset;
      n += 1;
      sd += x;
      sf += y;
      sdd += x * x;
      sdf += x * y;
    }
    const double det = n * sdd - sd * sd;
    if (n >= 2 && det > 0)
      out.touch = (sf * sdd - sd * sdf) / det;  // the line's value at touch (d = 0)
    else if (n >= 1)
      out.touch = sf / n;
    else if (first < i_max)
      out.touch = f[first] - out.offset;
  }
  const double w = kHalfWindow * depth;
  for (double l : kLoadLevels) window(0, i_max, l * depth - w, l * depth + w);
  for (double l : kUnloadLevels) window(i_max + 1, d.size(), l * depth - w, l * depth + w);
  window(i_max + 1, d.size(), -1.0, kDetachedBelow);
  return out;
}

// ---- drop ---------------------------------------------------------------------------------

struct DropValues {
  double z_rest = 0, sigma_px = 0;
  double accel = kNaN, t_impact = kNaN, x_impact = kNaN, vx0 = 0, roll = kNaN;
  std::vector<double> apex, run_lo, run_hi;
  int frames_first = 0;
};

/// Least squares z = a + b t + c t^2.
bool parabola(const std::vector<double>& t, const std::vector<double>& z, double& a, double& b,
              double& c) {
  const std::size_t n = t.size();
  if (n < 3) return false;
  const double t0 = t.front();
  double s[5] = {0, 0, 0, 0, 0}, r[3] = {0, 0, 0};
  for (std::size_t i = 0; i < n; ++i) {
    const double u = t[i] - t0;
    double p = 1.0;
    for (int k = 0; k < 5; ++k) {
      if (k < 3) r[k] += p * z[i];
      s[k] += p;
      p *= u;
    }
  }
  // 3x3 normal equations by Cramer's rule
  const double m[3][3] = {{s[0], s[1], s[2]}, {s[1], s[2], s[3]}, {s[2], s[3], s[4]}};
  auto det3 = [](const double q[3][3]) {
    return q[0][0] * (q[1][1] * q[2][2] - q[1][2] * q[2][1]) -
           q[0][1] * (q[1][0] * q[2][2] - q[1][2] * q[2][0]) +
           q[0][2] * (q[1][0] * q[2][1] - q[1][1] * q[2][0]);
  };
  const double det = det3(m);
  if (std::abs(det) < 1e-300) return false;
  double coef[3];
  for (int k = 0; k < 3; ++k) {
    double q[3][3];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) q[i][j] = j == k ? r[i] : m[i][j];
    coef[k] = det3(q) / det;
  }
  // back from u = t - t0
  c = coef[2];
  b = coef[1] - 2.0 * coef[2] * t0;
  a = coef[0] - coef[1] * t0 + coef[2] * t0 * t0;
  return true;
}

/// z_rest < 0 means: estimate it (and the pixel noise) from the last tenth of the frames.
DropValues drop_values(const std::vector<double>& t, const std::vector<double>& x,
                       const std::vector<double>& z, double threshold, double z_rest_given,
                       const std::filesystem::path& file) {
  DropValues out;
  const std::size_t n = t.size();
  const std::size_t tail = std::max<std::size_t>(n / 10, 3);
  if (n < 20) throw InputError(file, "drop recording has fewer than 20 frames");
  std::vector<double> zt(z.end() - static_cast<long>(tail), z.end());
  std::vector<double> xt(x.end() - static_cast<long>(tail), x.end());
  out.z_rest = z_rest_given >= 0 ? z_rest_given : median(zt);
  double step = std::numeric_limits<double>::infinity();
  for (std::size_t i = 1; i < zt.size(); ++i)
    if (zt[i] != zt[i - 1]) step = std::min(step, std::abs(zt[i] - zt[i - 1]));
  out.sigma_px = std::max(mad_sigma(zt), std::isfinite(step) ? step / std::sqrt(12.0) : 1e-6);
  const double th = out.z_rest + threshold;
  // Frames in flight: above the threshold and not the vertex of an impact. A fast impact can
  // fall between two frames (the seed is near the soil for about 2 ms at 1 m/s, a frame is
  // 2 ms at 500 Hz), so a sharp V of the track (falling and rising by more than 3 pixel-noise
  // SDs, low relative to the flight so far) ends a flight too. Near an apex the track is flat,
  // so noise does not make such a V there.
  std::vector<char> flight(n, 0);
  double run_max = z[0];
  for (std::size_t i = 0; i < n; ++i) {
    bool impact = z[i] <= th;
    if (!impact && i > 0 && i + 1 < n) {
      const double drop = z[i - 1] - z[i], rise = z[i + 1] - z[i];
      impact = drop > 3.0 * out.sigma_px && rise > 3.0 * out.sigma_px &&
               z[i] - out.z_rest < 0.3 * (run_max - out.z_rest);
    }
    flight[i] = !impact;
    run_max = impact ? z[i] : std::max(run_max, z[i]);
  }
  std::vector<std::pair<std::size_t, std::size_t>> runs;
  for (std::size_t i = 0; i < n;) {
    if (!flight[i]) {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j < n && flight[j]) ++j;
    runs.push_back({i, j});
    i = j;
  }
  if (runs.empty() || runs[0].first != 0)
    throw InputError(file, "drop recording: the first frame is not above the soil (release)");
  if (runs[0].second >= n) throw InputError(file, "drop recording: the seed never lands");
  {
    const auto [a0, b0] = runs[0];
    std::vector<double> tt(t.begin() + static_cast<long>(a0), t.begin() + static_cast<long>(b0));
    std::vector<double> zz(z.begin() + static_cast<long>(a0), z.begin() + static_cast<long>(b0));
    double a, b, c;
    if (!parabola(tt, zz, a, b, c) || !(c < 0))
      throw InputError(file, "drop recording: the first flight is not a fall");
    out.accel = 2.0 * c;
    const double disc = b * b - 4.0 * c * (a - out.z_rest);
    out.t_impact = (-b - std::sqrt(std::max(disc, 0.0))) / (2.0 * c);
    // x = x0 + vx t over the first flight
    double st = 0, sx = 0, stt = 0, stx = 0;
    for (std::size_t i = a0; i < b0; ++i) {
      st += t[i];
      sx += x[i];
      stt += t[i] * t[i];
      stx += t[i] * x[i];
    }
    const double m = static_cast<double>(b0 - a0);
    const double den = m * stt - st * st;
    out.vx0 = std::abs(den) > 0 ? (m * stx - st * sx) / den : 0.0;
    out.x_impact = (sx - out.vx0 * st) / m + out.vx0 * out.t_impact;
    out.roll = median(xt) - out.x_impact;
    out.frames_first = static_cast<int>(b0 - a0);
  }
  for (std::size_t k = 1; k < runs.size(); ++k) {
    const auto [a0, b0] = runs[k];
    double apex =
        *std::max_element(z.begin() + static_cast<long>(a0), z.begin() + static_cast<long>(b0));
    if (b0 - a0 >= 5) {
      std::vector<double> tt(t.begin() + static_cast<long>(a0), t.begin() + static_cast<long>(b0));
      std::vector<double> zz(z.begin() + static_cast<long>(a0), z.begin() + static_cast<long>(b0));
      double a, b, c;
      if (parabola(tt, zz, a, b, c) && c < 0) {
        const double tv = -b / (2.0 * c);
        if (tv > tt.front() && tv < tt.back()) apex = a + b * tv + c * tv * tv;
      }
    }
    out.apex.push_back(apex - out.z_rest);
    out.run_lo.push_back(t[a0]);
    out.run_hi.push_back(t[b0 - 1]);
  }
  return out;
}

}  // namespace

bool scatter_is_relative(Kind kind, const std::string& type) {
  // Relative where the scatter's cause multiplies the feature: a stiffer packing or a heavier
  // seed raises every contact force in proportion, a restitution that varies between seeds
  // scales every rebound height. Absolute where it adds: a release-height jitter or a tilted
  // clump's lowest point shifts the landing time by dh / v whatever the drop height, pixel noise
  // sets the scatter of the acceleration and the roll-out, and a slip angle scatters by degrees.
  if (kind == Kind::compression) return type != "detached";
  if (kind == Kind::drop) return type.rfind("apex", 0) == 0;
  return false;
}

void assign_scatter(std::vector<Feature>& fs, const std::vector<std::vector<double>>& reps,
                    std::vector<std::string>& notes) {
  // Why pooled (diagnosis.md 4.4): with two or three replicates a feature's own variance has
  // one or two degrees of freedom. With one, its standard deviation is below a tenth of the
  // true one with probability 0.08 (|Z| < 0.1), and a recording set has dozens of features;
  // a sigma that small makes one feature carry the whole likelihood: on the
  // full-scenario twin the 40 mm drop's landing time (0.21 ms from two replicates, 1.5 ms at
  // 20 mm) pinned the plasticity and scored the truth worse than a wrong point. So each
  // feature's variance is shrunk towards a pooled one (a moderated variance: the own estimate
  // weighted by its degrees of freedom, the pooled one by kPriorDof):
  //  1. the same feature type over the conditions of the same kind (the landing time at every
  //     drop height, the force at 40 % of the depth in every compression), pooled with
  //     degree-of-freedom weights, in relative or absolute terms as scatter_is_relative says
  //     (a relative type whose mean is within 3 floors of zero in some condition is pooled
  //     absolutely: its relative scatter is not defined there). Used when at least two
  //     conditions give a variance: a different set-up of the same measurement is the nearest
  //     independent estimate of its scatter. Only for a feature with one degree of freedom
  //     (two fitted replicates): there its own estimate is nearly worthless, and its phase
  //     pool (below) is made of the same two replicates, so no independent check either.
  //     With two or more degrees of freedom the phase pool stays the target: applied there
  //     too, the type pool moved the bundled twin's concealed adhesion from -1 % to +42 %
  //     (measured), with no sigma there implausibly small.
  //  2. else the relative scatter of the feature's phase in its own condition (one compression
  //     condition: its loading forces share the bed's stiffness scatter), as before.
  // Only the excess over the measurement floor is pooled; the floor is each feature's own.
  // Nothing here reads a measurement model: it holds for lab data as for twins.
  constexpr double kPriorDof = kScatterPriorDof;
  const std::size_t n = fs.size();
  std::vector<double> s2(n, kNaN), mean(n, kNaN), dof(n, 0.0);
  for (std::size_t f = 0; f < n; ++f) {
    const auto& v = reps[f];
    if (v.size() < 2) continue;
    const double m = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
    double ss = 0;
    for (double x : v) ss += (x - m) * (x - m);
    dof[f] = static_cast<double>(v.size() - 1);
    s2[f] = ss / dof[f];
    mean[f] = m;
  }
  // 1. feature type over conditions of the same kind
  struct TypePool {
    std::vector<std::size_t> members;  // features with a variance
    std::vector<std::string> conditions;
    bool relative = true;
    double sum = 0, dof = 0;  // dof-weighted excess variance (relative or absolute)
  };
  std::map<std::string, TypePool> types;
  auto type_key = [&](const Feature& ft) {
    return std::string(to_string(ft.kind)) + "|" + ft.type;
  };
  for (std::size_t f = 0; f < n; ++f) {
    // a condition held out whole (n_fit 0) gives its own scatter, not the fitted features'
    if (!std::isfinite(s2[f]) || fs[f].type.empty() || fs[f].n_fit == 0) continue;
    TypePool& t = types[type_key(fs[f])];
    t.members.push_back(f);
    if (std::find(t.conditions.begin(), t.conditions.end(), fs[f].condition) == t.conditions.end())
      t.conditions.push_back(fs[f].condition);
    t.relative = t.relative && scatter_is_relative(fs[f].kind, fs[f].type) &&
                 std::abs(mean[f]) > 3.0 * fs[f].floor;
  }
  for (auto& [key, t] : types) {
    for (std::size_t f : t.members) {
      const double excess = std::max(s2[f] - fs[f].floor * fs[f].floor, 0.0);
      t.sum += dof[f] * (t.relative ? excess / (mean[f] * mean[f]) : excess);
      t.dof += dof[f];
    }
    if (t.conditions.size() < 2) continue;
    const double pooled = t.sum / t.dof;
    notes.push_back(
        key + ": replicate scatter pooled over " + std::to_string(t.conditions.size()) +
        " conditions (" + io::format_double(t.dof) + " degrees of freedom, " +
        (t.relative ? io::format_double(std::round(std::sqrt(pooled) * 1e4) / 100) + " % (relative)"
                    : io::format_double(std::sqrt(pooled)) + " (absolute, SI)") +
        ")");
  }
  // 2. the phase of the condition (relative; unweighted over its features, as before)
  std::map<std::string, std::pair<double, int>> pooled;  // sum of relative variances, count
  for (std::size_t f = 0; f < n; ++f) {
    if (!std::isfinite(s2[f]) || !(std::abs(mean[f]) > 3.0 * fs[f].floor)) continue;
    auto& p = pooled[fs[f].condition + "|" + fs[f].phase];
    p.first += std::max(s2[f] - fs[f].floor * fs[f].floor, 0.0) / (mean[f] * mean[f]);
    ++p.second;
  }
  bool any = false;
  for (std::size_t f = 0; f < n; ++f) {
    Feature& ft = fs[f];
    double tau2 = kNaN;
    const auto tt = types.find(type_key(ft));
    if (!ft.type.empty() && tt != types.end() && tt->second.conditions.size() >= 2 &&
        dof[f] < 2.0) {
      const TypePool& t = tt->second;
      const double pooled_excess = t.sum / t.dof;
      tau2 = ft.floor * ft.floor +
             (t.relative ? pooled_excess * ft.observed * ft.observed : pooled_excess);
    } else {
      const auto it = pooled.find(ft.condition + "|" + ft.phase);
      double rho2 = 0.05 * 0.05;  // 5 % when the group gives no estimate
      if (it != pooled.end() && it->second.second > 0) rho2 = it->second.first / it->second.second;
      tau2 = ft.floor * ft.floor + rho2 * ft.observed * ft.observed;
    }
    double var = tau2;
    double d = 0.0;
    if (std::isfinite(s2[f])) {
      any = true;
      d = dof[f];
      var = (d * s2[f] + kPriorDof * tau2) / (d + kPriorDof);
    }
    // A variance estimated from nu = dof + prior degrees of freedom makes the standardised
    // residual t-distributed with nu degrees of freedom; its variance nu / (nu - 2) is carried
    // into sigma so the chi-square and normal laws of the tests stay calibrated with two or
    // three replicates (without it the null case over-flags the phases).
    const double nu = d + kPriorDof;
    var *= nu / (nu - 2.0);
    ft.scatter_dof = nu;
    ft.sigma_single = std::sqrt(std::max(var, ft.floor * ft.floor));
    if (ft.n_holdout > 0) ft.sigma_holdout = ft.sigma_single / std::sqrt(ft.n_holdout);
    ft.sigma = ft.n_fit == 0 && ft.n_holdout > 0
                   ? ft.sigma_holdout
                   : ft.sigma_single / std::sqrt(std::max(ft.n_fit, 1));
  }
  if (!any) notes.push_back("no replicates: scatter assumed 5 % of each feature");
}

namespace {

std::string condition_key(const Recording& r) {
  std::ostringstream s;
  switch (r.kind) {
    case Kind::compression:
      s << "compression " << r.max_depth_mm << " mm at " << r.probe_speed_mm_s << " mm/s";
      break;
    case Kind::drop:
      s << "drop " << r.drop_height_mm << " mm";
      break;
    case Kind::slide:
      s << "slide (" << r.file << ")";
      break;
    case Kind::repose:
      s << "repose (" << r.file << ")";
      break;
  }
  return s.str();
}

}  // namespace

FeatureSet build_features(const RecordingSet& set_in, Holdout holdout,
                          const std::vector<std::string>& held_out_conditions) {
  FeatureSet fs;
  fs.source = std::make_shared<const RecordingSet>(set_in);
  const RecordingSet& set = *fs.source;
  fs.seed = seed_from_mass(set.seed_mass_g > 0 ? set.seed_mass_g * 1e-3 : 3.1e-4);
  if (!(set.seed_mass_g > 0))
    fs.notes.push_back("experiment.seed_mass_g not given: the reduced model uses 0.31 g");
  // group recordings into conditions, in manifest order
  std::vector<std::pair<std::string, std::vector<const Recording*>>> groups;
  for (const Recording& r : set.recordings) {
    if (r.kind == Kind::repose) {
      fs.notes.push_back(
          "repose recording '" + r.file +
          "' read; the reduced model has no pile: compared with repose runs of the full "
          "scenarios as a held-out experiment (diagnose --full)");
      continue;
    }
    const std::string key = condition_key(r);
    auto it = std::find_if(groups.begin(), groups.end(), [&](auto& g) { return g.first == key; });
    if (it == groups.end()) {
      groups.push_back({key, {}});
      it = groups.end() - 1;
    }
    it->second.push_back(&r);
  }
  auto held_out = [&](const std::string& key) {
    return std::find(held_out_conditions.begin(), held_out_conditions.end(), key) !=
           held_out_conditions.end();
  };
  {
    std::string labels;
    for (const auto& g : groups) labels += (labels.empty() ? "'" : ", '") + g.first + "'";
    for (const std::string& h : held_out_conditions)
      if (std::none_of(groups.begin(), groups.end(), [&](const auto& g) { return g.first == h; }))
        throw InputError(set.dir,
                         "held-out condition '" + h +
                             "' is not a condition of this set (its conditions: " + labels + ")");
    if (!groups.empty() &&
        std::all_of(groups.begin(), groups.end(), [&](const auto& g) { return held_out(g.first); }))
      throw InputError(set.dir, "every condition is held out (" + labels + "): nothing to fit");
  }
  // per feature of fs: the replicate values its scatter is estimated from (the fitted ones; a
  // condition held out whole: its held-out ones)
  std::vector<std::vector<double>> all_reps;
  for (auto& [key, recs] : groups) {
    Condition c;
    c.label = key;
    c.kind = recs.front()->kind;
    c.held_out = held_out(key);
    if (c.held_out)
      fs.notes.push_back(key +
                         ": held out whole (no fit reads it; its features are compared as "
                         "held-out ones)");
    std::sort(recs.begin(), recs.end(),
              [](const Recording* a, const Recording* b) { return a->trial < b->trial; });
    c.first_feature = fs.features.size();
    std::vector<std::vector<double>> reps;       // per feature: fitted replicate values
    std::vector<std::vector<double>> reps_hold;  // per feature: held-out replicate values
    auto add = [&](Feature f, const std::vector<double>& fit_v, const std::vector<double>& ho_v) {
      f.condition = key;
      f.kind = c.kind;
      f.n_fit = static_cast<int>(fit_v.size());
      f.n_holdout = static_cast<int>(ho_v.size());
      if (!ho_v.empty())
        f.observed_holdout = std::accumulate(ho_v.begin(), ho_v.end(), 0.0) / f.n_holdout;
      f.observed = f.n_fit > 0 ? std::accumulate(fit_v.begin(), fit_v.end(), 0.0) / f.n_fit
                               : f.observed_holdout;
      fs.features.push_back(f);
      reps.push_back(c.held_out ? ho_v : fit_v);
      reps_hold.push_back(ho_v);
    };
    if (c.kind == Kind::slide) {
      const Recording& r = *recs.front();
      std::vector<double> fit_v(r.angle_deg), ho_v;
      if (c.held_out) {
        std::swap(fit_v, ho_v);
        c.holdout = {&r};
      } else {
        if (holdout == Holdout::replicates && fit_v.size() >= 3) {
          ho_v.push_back(fit_v.back());
          fit_v.pop_back();
        }
        c.fit = {&r};
      }
      Feature f;
      f.phase = "static";
      f.name = "slip angle";
      f.unit = "deg";
      f.window_unit = "deg";
      f.window_lo = *std::min_element(r.angle_deg.begin(), r.angle_deg.end());
      f.window_hi = *std::max_element(r.angle_deg.begin(), r.angle_deg.end());
      f.floor = 0.05;
      f.type = "slip angle";
      add(f, fit_v, ho_v);
      for (std::size_t i = 1; i < recs.size(); ++i)
        fs.notes.push_back("slide recording '" + recs[i]->file + "' duplicates '" + r.file +
                           "' and is left out");
    } else {
      for (std::size_t i = 0; i < recs.size(); ++i) {
        const bool ho = c.held_out || (holdout == Holdout::replicates && recs.size() >= 3 &&
                                       i + 1 == recs.size());
        (ho ? c.holdout : c.fit).push_back(recs[i]);
      }
      if (c.kind == Kind::compression) {
        const double depth = c.template_recording().max_depth_mm * 1e-3;
        std::vector<CompressionValues> fv, hv;
        for (const Recording* r : c.fit)
          fv.push_back(
              compression_values(r->time, r->displacement, r->force, depth, true, r->path));
        for (const Recording* r : c.holdout)
          hv.push_back(
              compression_values(r->time, r->displacement, r->force, depth, true, r->path));
        const std::vector<CompressionValues>& tv = fv.empty() ? hv : fv;  // the template's side
        double noise = 0;
        bool tared = false;
        for (const auto& v : tv) {
          noise = std::max(noise, v.noise);
          tared = tared || v.n_ref == 0;
        }
        c.unknown_offset = tared;
        c.touch_observed = 0;
        for (const auto& v : tv) c.touch_observed += v.touch / static_cast<double>(tv.size());
        fs.notes.push_back(key + ": force noise " + io::format_double(noise * 1e3) +
                           (tared ? " mN (median absolute deviation after detachment); no approach "
                                    "samples, so no offset is removed from the recording (after "
                                    "detachment the seed may still hold soil) and the load cell's "
                                    "offset is taken from the force at first touch instead"
                                  : " mN (median absolute deviation without contact), offset "
                                    "removed"));
        if (tared)
          fs.notes.push_back(key + ": force at first touch " +
                             io::format_double(std::round(c.touch_observed * 1e5) / 100) +
                             " mN (the load cell's offset is the recorded minus the simulated)");
        const std::size_t nl = kLoadLevels.size(), nu = kUnloadLevels.size();
        for (std::size_t k = 0; k < nl + nu + 1; ++k) {
          std::vector<double> a, b;
          for (const auto& v : fv) a.push_back(v.v[k]);
          for (const auto& v : hv) b.push_back(v.v[k]);
          Feature f;
          f.unit = "N";
          f.window_unit = "mm";
          const double level = k < nl ? kLoadLevels[k] : k < nl + nu ? kUnloadLevels[k - nl] : 0;
          if (k < nl + nu) {
            f.window_lo = (level - kHalfWindow) * depth * 1e3;
            f.window_hi = (level + kHalfWindow) * depth * 1e3;
          } else {
            f.window_lo = -1.0;
            f.window_hi = kDetachedBelow * 1e3;
          }
          const double sn = std::max(noise, 1e-5);
          f.floor =
              sn * std::sqrt(1.0 / tv.front().samples[k] + 1.0 / std::max(tv.front().n_ref, 1));
          const std::vector<double>& m_v = a.empty() ? b : a;
          const double mean = std::accumulate(m_v.begin(), m_v.end(), 0.0) / m_v.size();
          if (k < nl) {
            f.phase = "loading";
          } else if (k < nl + nu) {
            f.phase = mean < -2.0 * f.floor ? "pull-off" : "unloading";
          } else {
            f.phase = "detached";
          }
          f.name =
              k < nl + nu ? "F at " + mm(level * depth) + " mm, " + f.phase : "F after detachment";
          // the type is the level as a fraction of the depth, so compressions to different
          // depths pool their scatter level by level
          f.type = k < nl        ? "loading " + io::format_double(level)
                   : k < nl + nu ? "unloading " + io::format_double(level)
                                 : "detached";
          add(f, a, b);
        }
      } else {  // drop
        const Recording& r0 = c.template_recording();
        c.drop_height = r0.drop_height_mm * 1e-3;
        // the flight threshold: 6 pixel-noise SDs or 0.5 mm above rest, from the template
        DropValues probe = drop_values(r0.time, r0.x, r0.z, 5e-4, -1.0, r0.path);
        c.rest_offset = std::max(6.0 * probe.sigma_px, 5e-4);
        std::vector<DropValues> fv, hv;
        for (const Recording* r : c.fit)
          fv.push_back(drop_values(r->time, r->x, r->z, c.rest_offset, -1.0, r->path));
        for (const Recording* r : c.holdout)
          hv.push_back(drop_values(r->time, r->x, r->z, c.rest_offset, -1.0, r->path));
        const std::vector<DropValues>& tv = fv.empty() ? hv : fv;  // the template's side
        std::size_t k_apex = 6;
        for (const auto& v : fv) k_apex = std::min(k_apex, v.apex.size());
        for (const auto& v : hv) k_apex = std::min(k_apex, v.apex.size());
        c.n_apex = static_cast<int>(k_apex);
        double vx = 0;
        for (const auto& v : tv) vx += v.vx0;
        c.vx0 = vx / tv.size();
        fs.notes.push_back(key + ": pixel noise " + io::format_double(probe.sigma_px * 1e3) +
                           " mm (at rest), " + std::to_string(k_apex) + " bounces compared");
        const double frame = (r0.time.back() - r0.time.front()) / (r0.time.size() - 1);
        auto collect = [&](auto get, Feature f) {
          std::vector<double> a, b;
          for (const auto& v : fv) a.push_back(get(v));
          for (const auto& v : hv) b.push_back(get(v));
          add(f, a, b);
        };
        Feature f;
        f.window_unit = "s";
        f.phase = "flight";
        f.window_lo = 0;
        f.window_hi = tv.front().t_impact;
        f.name = "first-flight acceleration";
        f.type = f.name;
        f.unit = "m/s^2";
        const double tf = tv.front().t_impact;
        f.floor = probe.sigma_px * std::sqrt(180.0 / tv.front().frames_first) / (tf * tf);
        collect([](const DropValues& v) { return v.accel; }, f);
        f.name = "landing time";
        f.type = f.name;
        f.unit = "s";
        f.floor = std::max(probe.sigma_px / (9.81 * tf), 1e-6);
        (void)frame;
        collect([](const DropValues& v) { return v.t_impact; }, f);
        for (std::size_t k = 0; k < k_apex; ++k) {
          f.phase = k < 2 ? "rebound" : "low-speed rebound";
          f.name = "apex of bounce " + std::to_string(k + 1);
          f.type = f.name;
          f.unit = "m";
          f.window_lo = tv.front().run_lo[k];
          f.window_hi = tv.front().run_hi[k];
          f.floor = probe.sigma_px / std::sqrt(3.0);
          collect([k](const DropValues& v) { return v.apex[k]; }, f);
        }
        f.phase = "roll";
        f.name = "roll-out after landing";
        f.type = f.name;
        f.unit = "m";
        f.window_lo = k_apex > 0 ? tv.front().run_hi[k_apex - 1] : tv.front().t_impact;
        f.window_hi = r0.time.back();
        f.floor = probe.sigma_px;
        collect([](const DropValues& v) { return v.roll; }, f);
      }
    }
    c.n_features = fs.features.size() - c.first_feature;
    all_reps.insert(all_reps.end(), reps.begin(), reps.end());
    // Replicates are shared by all features of a condition (a stiff replicate raises every
    // loading force): their correlation, shrunk towards the diagonal, and the effective number
    // of independent features it implies are reported. They are not used in the chi-square:
    // whitening the residuals with it moved the concealed twins off (README, what is not done).
    c.corr = shrunk_correlation(reps, 4.0, &c.shrinkage);
    c.effective_features = effective_count(c.corr, c.n_features);
    if (c.n_features > 1)
      fs.notes.push_back(key + ": replicate correlation of the features shrunk by " +
                         io::format_double(std::round(c.shrinkage * 100) / 100) + ", " +
                         io::format_double(std::round(c.effective_features * 10) / 10) + " of " +
                         std::to_string(c.n_features) +
                         " features effectively independent (not used in chi2)");
    fs.conditions.push_back(c);
  }
  // after every condition: a feature's scatter is pooled over the conditions of its kind
  assign_scatter(fs.features, all_reps, fs.notes);
  if (fs.features.empty()) throw InputError(set.dir, "no recording the diagnosis can compare");
  return fs;
}

std::vector<double> FeatureSet::simulate(const ModelParams& p) const {
  ++evaluations;
  std::vector<double> out(features.size(), kNaN), touch(conditions.size(), kNaN);
  for (std::size_t ci = 0; ci < conditions.size(); ++ci) {
    const Condition& c = conditions[ci];
    const Recording& r = c.template_recording();
    double* o = out.data() + c.first_feature;
    if (c.kind == Kind::slide) {
      o[0] = simulate_slide(p, seed);
    } else if (c.kind == Kind::compression) {
      const std::vector<double> f = simulate_compression(p, seed, r.time, r.displacement);
      const CompressionValues v =
          compression_values(r.time, r.displacement, f, r.max_depth_mm * 1e-3, false, r.path);
      for (std::size_t k = 0; k < c.n_features; ++k) o[k] = v.v[k];
      touch[ci] = v.touch;
    } else {
      const DropTrajectory d = simulate_drop(p, seed, c.drop_height, c.vx0, r.time);
      // the same first-flight estimator as on the recording; apexes from the simulation's
      // exact events (the recording's parabola vertices estimate the same quantity)
      // The rest height is estimated from the simulated track as from the recording (the seed
      // rests R - delta_rest above the soil, not R: 9 um here, about one pixel-noise SD of an
      // apex estimate, so taking R biased every apex and the landing time).
      double accel = kNaN, t_imp = kNaN, roll = kNaN, z_rest = seed.radius;
      try {
        const DropValues v = drop_values(r.time, d.x, d.z, c.rest_offset, -1.0, r.path);
        accel = v.accel;
        t_imp = v.t_impact;
        roll = v.roll;
        z_rest = v.z_rest;
      } catch (const InputError&) {
        // a parameter set far off (e.g. the seed still bouncing): leave the NaNs, which the
        // objective turns into a large penalty
      }
      o[0] = accel;
      o[1] = t_imp;
      // Only flights the camera would call flights (apex above the recording's threshold) are
      // matched to the recorded bounces: a micro-flight of a few um (EEPA chatter at capture)
      // would otherwise shift every later bounce by one.
      std::vector<double> seen;
      for (double a : d.apex)
        if (a + seed.radius - z_rest > c.rest_offset) seen.push_back(a + seed.radius - z_rest);
      for (int k = 0; k < c.n_apex; ++k)
        o[2 + k] = k < static_cast<int>(seen.size()) ? seen[static_cast<std::size_t>(k)] : 0.0;
      o[2 + c.n_apex] = roll;
    }
  }
  if (discrepancy) {
    const Discrepancy& dc = *discrepancy;
    if (dc.mechanism && !dc.delta_null.empty() && dc.mechanism_centre != dc.mechanism_null) {
      const double phi = p.*(dc.mechanism);
      const double s_raw = (phi - dc.mechanism_null) / (dc.mechanism_centre - dc.mechanism_null);
      const double s = std::clamp(s_raw, 0.0, 1.0);
      std::size_t k_phi = dc.fields.size();
      for (std::size_t k = 0; k < dc.fields.size(); ++k)
        if (dc.fields[k] == dc.mechanism) k_phi = k;
      for (std::size_t f = 0; f < out.size(); ++f) {
        double v = out[f] + dc.delta_null[f] + dc.quad_a[f] * s + dc.quad_b[f] * s * s;
        if (s_raw > 1.0 && k_phi < dc.fields.size())
          v += dc.slope[k_phi][f] * (phi - dc.mechanism_centre);
        for (std::size_t k = 0; k < dc.fields.size(); ++k) {
          if (k == k_phi) continue;
          const bool two = k < dc.slope_null.size() && !dc.slope_null[k].empty();
          const double sl = two ? dc.slope_null[k][f] + s * (dc.slope[k][f] - dc.slope_null[k][f])
                                : dc.slope[k][f];
          const double ref = dc.null_centre[k] + s * (dc.centre[k] - dc.null_centre[k]);
          v += sl * (p.*(dc.fields[k]) - ref);
        }
        out[f] = v;
      }
    } else {
      for (std::size_t f = 0; f < out.size(); ++f) {
        double v = out[f] + dc.delta0[f];
        for (std::size_t k = 0; k < dc.fields.size(); ++k)
          v += dc.slope[k][f] * (p.*(dc.fields[k]) - dc.centre[k]);
        out[f] = v;
      }
    }
  }
  touch_offsets(*this, out, touch);
  return out;
}

void Discrepancy::anchor(double ModelParams::*phi, double phi_null, const ModelParams& second,
                         const std::vector<double>& delta,
                         const std::vector<std::vector<double>>& slopes_there) {
  std::size_t k_phi = fields.size();
  for (std::size_t k = 0; k < fields.size(); ++k)
    if (fields[k] == phi) k_phi = k;
  if (k_phi == fields.size()) return;  // no slope in phi: stays first-order
  mechanism = phi;
  mechanism_null = phi_null;
  mechanism_centre = centre[k_phi];
  slope_null = slopes_there;
  slope_null.resize(fields.size());
  null_centre.clear();
  for (double ModelParams::*f : fields) null_centre.push_back(second.*f);
  const double dphi = mechanism_centre - mechanism_null;
  const std::size_t nf = delta0.size();
  delta_null.resize(nf);
  quad_a.resize(nf);
  quad_b.resize(nf);
  for (std::size_t f = 0; f < nf; ++f) {
    // Q(1) = delta0, and Q'(1) such that the slope in phi at the centre is the measured one
    delta_null[f] = std::isfinite(delta[f]) ? delta[f] : delta0[f];
    double g = slope[k_phi][f] * dphi;
    for (std::size_t k = 0; k < fields.size(); ++k)
      if (k != k_phi) g += slope[k][f] * (centre[k] - null_centre[k]);
    const double d = delta0[f] - delta_null[f];
    quad_b[f] = g - d;
    quad_a[f] = d - quad_b[f];
  }
}

std::vector<double> feature_correlation(const FeatureSet& fs) {
  const std::size_t n = fs.features.size();
  std::vector<double> r(n * n, 0.0);
  for (std::size_t i = 0; i < n; ++i) r[i * n + i] = 1.0;
  for (const Condition& c : fs.conditions) {
    const std::size_t m = c.n_features, f0 = c.first_feature;
    if (c.corr.size() != m * m || f0 + m > n) continue;
    for (std::size_t i = 0; i < m; ++i)
      for (std::size_t j = 0; j < m; ++j) r[(f0 + i) * n + f0 + j] = c.corr[i * m + j];
  }
  return r;
}

void touch_offsets(const FeatureSet& fs, std::vector<double>& sim,
                   const std::vector<double>& touch_sim) {
  // A compression recorded without approach samples has a load-cell zero nothing in it
  // measures (build_features takes it as tared, and a held seed's pull after detachment is no
  // zero either), so the offset is a nuisance parameter of its condition. It is read where the
  // contact's force is known from the set-up rather than from the contact law: at first touch
  // (the recording's zero of displacement, where a texture analyser reaches its trigger force,
  // with or without adhesion), as the recorded force there minus the simulated one, and added
  // to every simulated feature of the condition. Done here, every chi^2, residual, Jacobian and
  // score of the pipeline and of the full-scenario stage sees the same offset.
  // Until 2026-12-25 the offset was profiled instead, as the sigma^-2 weighted mean of observed
  // - simulated over the condition's features. Those weights are largest on the pull-off and
  // detached forces (sigma 1.5 mN against 10-70 mN on loading), so the profiled offset took
  // the weight of the soil a seed holds after detachment for the load cell's zero: on the
  // 5-replicate full twin the model without adhesion had its withdrawal fitted by an offset of
  // -3.7 mN (the truth's is +2 mN), and a deeper compression held out whole told the two models
  // apart by a held-out chi^2 of 4 only. With approach samples (the bundled example) the offset
  // is measured and removed from the recording instead, and nothing is added here.
  if (touch_sim.size() != fs.conditions.size())
    throw std::invalid_argument("touch_offsets: one simulated touch force per condition");
  for (std::size_t ci = 0; ci < fs.conditions.size(); ++ci) {
    const Condition& c = fs.conditions[ci];
    if (!c.unknown_offset || !std::isfinite(c.touch_observed) || !std::isfinite(touch_sim[ci]))
      continue;
    const double offset = c.touch_observed - touch_sim[ci];
    for (std::size_t k = 0; k < c.n_features; ++k)
      if (std::isfinite(sim[c.first_feature + k])) sim[c.first_feature + k] += offset;
  }
}

std::vector<double> features_from_recordings(const FeatureSet& fs,
                                             const std::vector<const Recording*>& per_condition) {
  if (per_condition.size() != fs.conditions.size())
    throw std::invalid_argument("features_from_recordings: one simulated recording per condition");
  std::vector<double> out(fs.features.size(), kNaN), touch(fs.conditions.size(), kNaN);
  for (std::size_t ci = 0; ci < fs.conditions.size(); ++ci) {
    const Condition& c = fs.conditions[ci];
    if (!per_condition[ci]) continue;  // no simulation of this condition: its features stay NaN
    const Recording& r = *per_condition[ci];
    double* o = out.data() + c.first_feature;
    if (r.kind != c.kind)
      throw std::invalid_argument("features_from_recordings: " + c.label + " simulated as " +
                                  to_string(r.kind));
    if (c.kind == Kind::slide) {
      if (!r.angle_deg.empty())
        o[0] = std::accumulate(r.angle_deg.begin(), r.angle_deg.end(), 0.0) /
               static_cast<double>(r.angle_deg.size());
    } else if (c.kind == Kind::compression) {
      const double depth = c.template_recording().max_depth_mm * 1e-3;
      const CompressionValues v =
          compression_values(r.time, r.displacement, r.force, depth, false, r.path);
      for (std::size_t k = 0; k < c.n_features; ++k) o[k] = v.v[k];
      touch[ci] = v.touch;
    } else {
      try {
        const DropValues v = drop_values(r.time, r.x, r.z, c.rest_offset, -1.0, r.path);
        o[0] = v.accel;
        o[1] = v.t_impact;
        for (int k = 0; k < c.n_apex; ++k)
          o[2 + k] =
              k < static_cast<int>(v.apex.size()) ? v.apex[static_cast<std::size_t>(k)] : 0.0;
        o[2 + c.n_apex] = v.roll;
      } catch (const InputError&) {
        // no flight and landing found: the NaNs stay (reported as such)
      }
    }
  }
  touch_offsets(fs, out, touch);
  return out;
}

std::vector<double> simulate_trace(const FeatureSet& fs, const Condition& c, const ModelParams& p) {
  const Recording& r = c.template_recording();
  if (c.kind == Kind::compression) return simulate_compression(p, fs.seed, r.time, r.displacement);
  if (c.kind == Kind::drop) {
    DropTrajectory d = simulate_drop(p, fs.seed, c.drop_height, c.vx0, r.time);
    return d.z;
  }
  return {};
}

std::vector<double> observed_trace(const Condition& c, const Recording& r) {
  if (c.kind == Kind::compression) {
    const CompressionValues v =
        compression_values(r.time, r.displacement, r.force, r.max_depth_mm * 1e-3, true, r.path);
    std::vector<double> f(r.force);
    for (double& x : f) x -= v.offset;
    return f;
  }
  if (c.kind == Kind::drop) {
    const DropValues v = drop_values(r.time, r.x, r.z, c.rest_offset, -1.0, r.path);
    std::vector<double> z(r.z);
    for (double& x : z) x -= v.z_rest;  // lowest point above the soil, as simulated minus R
    return z;
  }
  return {};
}

}  // namespace seedsim::diag
