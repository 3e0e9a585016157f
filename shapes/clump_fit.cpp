#include "shapes/clump_fit.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace seedsim::shapes {

std::string to_string(ClumpMethod method) {
  switch (method) {
    case ClumpMethod::optimized:
      return "optimized";
    case ClumpMethod::edt_greedy:
      return "edt_greedy";
    case ClumpMethod::favier:
      return "favier";
    case ClumpMethod::ferellec_mcdowell:
      return "ferellec_mcdowell";
  }
  return "?";
}

ClumpMethod parse_clump_method(const std::string& text) {
  for (auto m : {ClumpMethod::optimized, ClumpMethod::edt_greedy, ClumpMethod::favier,
                 ClumpMethod::ferellec_mcdowell}) {
    if (text == to_string(m)) return m;
  }
  throw std::invalid_argument("unknown clump method '" + text +
                              "' (expected optimized, edt_greedy, favier or ferellec_mcdowell)");
}

namespace {

// splitmix64 (Steele, Lea & Flood 2014): fully specified, so samples are the same on every
// platform (std::uniform_real_distribution is not).
struct Rng {
  std::uint64_t state;
  std::uint64_t next() {
    std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
};

Eigen::Vector3d extent_of(const TriMesh& m) {
  return m.bbox_max() - m.bbox_min();
}

}  // namespace

std::vector<SurfaceSample> sample_surface(const TriMesh& mesh, int count, std::uint64_t seed) {
  std::vector<double> cumulative;
  cumulative.reserve(mesh.triangles.size());
  double total = 0;
  for (const auto& t : mesh.triangles) {
    total += 0.5 * (mesh.vertices[static_cast<std::size_t>(t[1])] -
                    mesh.vertices[static_cast<std::size_t>(t[0])])
                       .cross(mesh.vertices[static_cast<std::size_t>(t[2])] -
                              mesh.vertices[static_cast<std::size_t>(t[0])])
                       .norm();
    cumulative.push_back(total);
  }
  Rng rng{seed};
  std::vector<SurfaceSample> out;
  out.reserve(static_cast<std::size_t>(std::max(count, 0)));
  for (int i = 0; i < count; ++i) {
    // Stratified in area: sample i falls in the i-th equal slice of the total area.
    const double u = (i + rng.uniform()) / count * total;
    const auto f = static_cast<std::size_t>(std::min<std::ptrdiff_t>(
        std::lower_bound(cumulative.begin(), cumulative.end(), u) - cumulative.begin(),
        static_cast<std::ptrdiff_t>(cumulative.size()) - 1));
    const auto& t = mesh.triangles[f];
    double a = rng.uniform(), b = rng.uniform();
    if (a + b > 1) {
      a = 1 - a;
      b = 1 - b;
    }
    const Eigen::Vector3d& p0 = mesh.vertices[static_cast<std::size_t>(t[0])];
    out.push_back({p0 + a * (mesh.vertices[static_cast<std::size_t>(t[1])] - p0) +
                       b * (mesh.vertices[static_cast<std::size_t>(t[2])] - p0),
                   mesh.face_normal(f)});
  }
  return out;
}

double union_distance(const std::vector<ClumpSphere>& spheres, const Eigen::Vector3d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& s : spheres) best = std::min(best, (p - s.center).norm() - s.radius);
  return best;
}

namespace {

// ---- shared pieces ------------------------------------------------------------------------

// Largest sphere tangent to the surface at `p` (outward normal n) that stays inside the mesh:
// centre p - r n, radius r, bisection on r (Ferellec & McDowell 2010, sect. 2). `tol` is the
// slack allowed for the faceting of the mesh.
ClumpSphere grow_tangent_sphere(const MeshQuery& q, const Eigen::Vector3d& p,
                                const Eigen::Vector3d& n, double r_max, double tol) {
  double lo = 0, hi = r_max;
  for (int it = 0; it < 28; ++it) {  // r_max / 2^28: far below any tolerance we use
    const double r = 0.5 * (lo + hi);
    if (q.signed_distance(p - r * n) >= r - tol) {
      lo = r;
    } else {
      hi = r;
    }
  }
  // Shrink to the depth the centre really has, so the sphere is inscribed.
  const Eigen::Vector3d c = p - lo * n;
  const double r = std::max(std::min(lo, q.signed_distance(c)), 1e-9);
  return {c, r};
}

struct Grid {
  Eigen::Vector3d origin;  // centre of voxel (0,0,0)
  double h = 0;
  int nx = 0, ny = 0, nz = 0;
  Eigen::Vector3d center(int i, int j, int k) const {
    return origin + h * Eigen::Vector3d(i, j, k);
  }
};

Grid grid_over(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double h) {
  Grid g;
  g.h = h;
  const Eigen::Vector3d ext = hi - lo;
  g.nx = std::max(1, static_cast<int>(std::ceil(ext.x() / h)));
  g.ny = std::max(1, static_cast<int>(std::ceil(ext.y() / h)));
  g.nz = std::max(1, static_cast<int>(std::ceil(ext.z() / h)));
  const Eigen::Vector3d span(g.nx * h, g.ny * h, g.nz * h);
  g.origin = 0.5 * (lo + hi) - 0.5 * span + Eigen::Vector3d::Constant(0.5 * h);
  return g;
}

// ---- baselines ----------------------------------------------------------------------------

std::vector<ClumpSphere> fit_edt_greedy(const MeshQuery& q, const FitOptions& o) {
  const TriMesh& m = q.mesh();
  const double h = extent_of(m).maxCoeff() / std::max(o.edt_voxels, 4);
  const Grid g = grid_over(m.bbox_min(), m.bbox_max(), h);
  std::vector<Eigen::Vector3d> centres;
  std::vector<double> depth;
  for (int i = 0; i < g.nx; ++i) {
    for (int j = 0; j < g.ny; ++j) {
      for (int k = 0; k < g.nz; ++k) {
        const Eigen::Vector3d c = g.center(i, j, k);
        const double d = q.signed_distance(c);
        if (d > 0) {
          centres.push_back(c);
          depth.push_back(d);
        }
      }
    }
  }
  std::vector<ClumpSphere> spheres;
  if (centres.empty()) {  // thinner than a voxel: one sphere at the deepest sampled point
    const Eigen::Vector3d c = 0.5 * (m.bbox_min() + m.bbox_max());
    spheres.push_back({c, std::max(q.signed_distance(c), 1e-9)});
    return spheres;
  }
  std::vector<double> current = depth;  // distance to the remaining region's boundary
  for (int s = 0; s < o.spheres; ++s) {
    const auto best = static_cast<std::size_t>(std::max_element(current.begin(), current.end()) -
                                               current.begin());
    if (!(current[best] > 0)) break;  // region exhausted
    const ClumpSphere sphere{centres[best], current[best]};
    spheres.push_back(sphere);
    const double core = sphere.radius * (1.0 - o.edt_overlap);
    for (std::size_t v = 0; v < centres.size(); ++v) {
      current[v] = std::min(current[v], (centres[v] - sphere.center).norm() - core);
    }
  }
  return spheres;
}

std::vector<ClumpSphere> fit_favier(const MeshQuery& q, const FitOptions& o) {
  const TriMesh& m = q.mesh();
  const Eigen::Vector3d lo = m.bbox_min(), hi = m.bbox_max();
  int axis = 0;
  (hi - lo).maxCoeff(&axis);
  Eigen::Vector3d mid = 0.5 * (lo + hi);
  auto at = [&](double t) {
    Eigen::Vector3d p = mid;
    p[axis] = t;
    return p;
  };
  std::vector<ClumpSphere> spheres;
  if (o.spheres <= 1) {
    spheres.push_back({mid, std::max(q.signed_distance(mid), 1e-9)});
    return spheres;
  }
  // End spheres: the axis point whose inscribed sphere just reaches the end (t - r(t) = lo).
  auto end_point = [&](double from, double to) {
    double a = from, b = 0.5 * (from + to);
    for (int it = 0; it < 50; ++it) {
      const double t = 0.5 * (a + b);
      const double r = std::max(q.signed_distance(at(t)), 0.0);
      if (std::abs(t - from) > r) {
        b = t;
      } else {
        a = t;
      }
    }
    return 0.5 * (a + b);
  };
  const double t0 = end_point(lo[axis], hi[axis]);
  const double t1 = end_point(hi[axis], lo[axis]);
  for (int s = 0; s < o.spheres; ++s) {
    const double t = t0 + (t1 - t0) * s / (o.spheres - 1);
    const Eigen::Vector3d c = at(t);
    spheres.push_back({c, std::max(q.signed_distance(c), 1e-9)});
  }
  return spheres;
}

std::vector<ClumpSphere> fit_ferellec_mcdowell(const MeshQuery& q,
                                               const std::vector<SurfaceSample>& samples,
                                               const FitOptions& o) {
  const TriMesh& m = q.mesh();
  const double scale = extent_of(m).maxCoeff();
  const double tol = 1e-4 * scale;
  std::vector<ClumpSphere> spheres;
  // The first sphere is the largest inscribed one among tangent spheres at a coarse subset.
  {
    ClumpSphere best{Eigen::Vector3d::Zero(), -1};
    const std::size_t stride = std::max<std::size_t>(1, samples.size() / 200);
    for (std::size_t k = 0; k < samples.size(); k += stride) {
      const auto s = grow_tangent_sphere(q, samples[k].point, samples[k].normal, scale, tol);
      if (s.radius > best.radius) best = s;
    }
    spheres.push_back(best);
  }
  std::vector<double> gap(samples.size());
  for (std::size_t k = 0; k < samples.size(); ++k) {
    gap[k] = (samples[k].point - spheres[0].center).norm() - spheres[0].radius;
  }
  while (static_cast<int>(spheres.size()) < o.spheres) {
    const auto worst =
        static_cast<std::size_t>(std::max_element(gap.begin(), gap.end()) - gap.begin());
    const auto s = grow_tangent_sphere(q, samples[worst].point, samples[worst].normal, scale, tol);
    spheres.push_back(s);
    for (std::size_t k = 0; k < samples.size(); ++k) {
      gap[k] = std::min(gap[k], (samples[k].point - s.center).norm() - s.radius);
    }
    gap[worst] = std::min(gap[worst], 0.0);  // never pick the same point twice
  }
  return spheres;
}

// ---- the optimised method -----------------------------------------------------------------
//
// Residuals, in units of the mesh's largest extent L (so weights are shape-independent):
//   surface  k: (min_i |p_k - c_i| - r_i) / sqrt(K)      -> sum of squares = mean sq. deviation
//   inside   i: w_in * max(0, r_i - d(c_i) - delta)       d = signed depth of c_i in the mesh
//   bbox  axis: w_box * (extent reached by the union - mesh extent), 6 sides
//   radius   i: w_in * max(0, r_min - r_i)
// Each residual depends on one sphere (the nearest, the extreme), so J^T J is block-diagonal in
// 4x4 blocks and a Levenberg-Marquardt step is 4x4 solves; the coupling comes back through the
// reassignment of nearest spheres at every iteration.
class Optimizer {
 public:
  Optimizer(const MeshQuery& q, const std::vector<SurfaceSample>& samples, const FitOptions& o)
      : q_(q), samples_(samples) {
    const TriMesh& m = q.mesh();
    lo_ = m.bbox_min();
    hi_ = m.bbox_max();
    scale_ = (hi_ - lo_).maxCoeff();
    delta_ = o.protrusion_fraction * (hi_ - lo_).minCoeff();
    r_min_ = 2e-3 * scale_;
    iterations_ = o.max_iterations;
  }

  double cost(const std::vector<ClumpSphere>& s) const { return accumulate(s, nullptr, nullptr); }

  // Runs LM from `s` in place; returns the final cost.
  double run(std::vector<ClumpSphere>& s) const {
    const std::size_t n = s.size();
    std::vector<Eigen::Matrix4d> h(n);
    std::vector<Eigen::Vector4d> g(n);
    double c = accumulate(s, &h, &g);
    double lambda = 1e-3;
    int stalls = 0;
    for (int it = 0; it < iterations_ && lambda < 1e10; ++it) {
      std::vector<ClumpSphere> trial = s;
      for (std::size_t i = 0; i < n; ++i) {
        Eigen::Matrix4d a = h[i];
        for (int d = 0; d < 4; ++d) a(d, d) += lambda * (h[i](d, d) + 1e-9);
        const Eigen::Vector4d step = a.ldlt().solve(-g[i]);
        trial[i].center += scale_ * step.head<3>();
        trial[i].radius += scale_ * step[3];
      }
      std::vector<Eigen::Matrix4d> h2(n);
      std::vector<Eigen::Vector4d> g2(n);
      const double c2 = accumulate(trial, &h2, &g2);
      if (c2 < c) {
        stalls = (c - c2 < 1e-6 * c) ? stalls + 1 : 0;
        s = std::move(trial);
        h = std::move(h2);
        g = std::move(g2);
        c = c2;
        lambda = std::max(lambda / 3.0, 1e-9);
        if (stalls >= 5) break;
      } else {
        lambda *= 4.0;
      }
    }
    for (auto& sp : s) sp.radius = std::max(sp.radius, r_min_);
    return c;
  }

  // Contribution of each sphere: the rise in the surface cost if it were removed.
  std::vector<double> usefulness(const std::vector<ClumpSphere>& s) const {
    std::vector<double> rise(s.size(), 0);
    for (const auto& smp : samples_) {
      double d1 = std::numeric_limits<double>::infinity(), d2 = d1;
      std::size_t i1 = 0;
      for (std::size_t i = 0; i < s.size(); ++i) {
        const double d = (smp.point - s[i].center).norm() - s[i].radius;
        if (d < d1) {
          d2 = d1;
          d1 = d;
          i1 = i;
        } else if (d < d2) {
          d2 = d;
        }
      }
      if (s.size() > 1) rise[i1] += (d2 * d2 - d1 * d1);
    }
    return rise;
  }

  std::size_t worst_sample(const std::vector<ClumpSphere>& s) const {
    std::size_t worst = 0;
    double worst_d = -std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < samples_.size(); ++k) {
      const double d = union_distance(s, samples_[k].point);
      if (d > worst_d) {
        worst_d = d;
        worst = k;
      }
    }
    return worst;
  }

 private:
  static constexpr double kWeightInside = 3.0;
  static constexpr double kWeightBox = 0.5;

  // Cost (sum of squared residuals) and, if asked, the 4x4 blocks of J^T J and J^T r.
  double accumulate(const std::vector<ClumpSphere>& s, std::vector<Eigen::Matrix4d>* h,
                    std::vector<Eigen::Vector4d>* g) const {
    const std::size_t n = s.size();
    if (h != nullptr) {
      for (std::size_t i = 0; i < n; ++i) {
        (*h)[i].setZero();
        (*g)[i].setZero();
      }
    }
    double cost = 0;
    auto add = [&](std::size_t i, double r, const Eigen::Vector4d& jac) {
      cost += r * r;
      if (h != nullptr) {
        (*h)[i] += jac * jac.transpose();
        (*g)[i] += r * jac;
      }
    };
    const double w_s = 1.0 / std::sqrt(static_cast<double>(samples_.size()));
    for (const auto& smp : samples_) {
      double best = std::numeric_limits<double>::infinity();
      std::size_t bi = 0;
      for (std::size_t i = 0; i < n; ++i) {
        const double d = (smp.point - s[i].center).norm() - s[i].radius;
        if (d < best) {
          best = d;
          bi = i;
        }
      }
      Eigen::Vector3d u = smp.point - s[bi].center;
      const double len = u.norm();
      u = len > 0 ? Eigen::Vector3d(u / len) : smp.normal;
      Eigen::Vector4d jac;
      jac << -u, -1.0;
      add(bi, w_s * best / scale_, w_s * jac);
    }
    for (std::size_t i = 0; i < n; ++i) {
      const MeshQuery::Closest cl = q_.closest(s[i].center);
      const double excess = s[i].radius - cl.distance - delta_;
      if (excess > 0) {
        Eigen::Vector3d grad = s[i].center - cl.point;  // gradient of the signed depth
        const double len = grad.norm();
        grad = len > 1e-12 * scale_ ? Eigen::Vector3d((cl.distance > 0 ? 1.0 : -1.0) * grad / len)
                                    : Eigen::Vector3d(-cl.normal);
        Eigen::Vector4d jac;
        jac << -grad, 1.0;
        add(i, kWeightInside * excess / scale_, kWeightInside * jac);
      }
      if (s[i].radius < r_min_) {
        Eigen::Vector4d jac(0, 0, 0, -1.0);
        add(i, kWeightInside * (r_min_ - s[i].radius) / scale_, kWeightInside * jac);
      }
    }
    for (int axis = 0; axis < 3; ++axis) {
      for (double side : {1.0, -1.0}) {
        double reach = -std::numeric_limits<double>::infinity();
        std::size_t bi = 0;
        for (std::size_t i = 0; i < n; ++i) {
          const double e = side * s[i].center[axis] + s[i].radius;
          if (e > reach) {
            reach = e;
            bi = i;
          }
        }
        const double target = side > 0 ? hi_[axis] : -lo_[axis];
        Eigen::Vector4d jac = Eigen::Vector4d::Zero();
        jac[axis] = side * kWeightBox;
        jac[3] = kWeightBox;
        add(bi, kWeightBox * (reach - target) / scale_, jac);
      }
    }
    return cost;
  }

  const MeshQuery& q_;
  const std::vector<SurfaceSample>& samples_;
  Eigen::Vector3d lo_, hi_;
  double scale_ = 1, delta_ = 0, r_min_ = 0;
  int iterations_ = 0;
};

// Start for the optimiser: choose N of many inscribed candidate spheres (maximal tangent balls
// at surface points and smaller balls tangent at the same points, a discrete sampling of the
// medial-axis transform, cf. Bradshaw & O'Sullivan 2004, ACM TOG 23(1)) by greedy forward
// selection on the figure we care about, the mean squared gap from surface points to the
// union, then improve the selection by single swaps. Unlike Ferellec-McDowell's "cover the next
// uncovered point", every step weighs the whole surface.
std::vector<ClumpSphere> select_inscribed(const MeshQuery& q,
                                          const std::vector<SurfaceSample>& samples,
                                          const FitOptions& o) {
  const double scale = extent_of(q.mesh()).maxCoeff();
  const double tol = 1e-4 * scale;
  std::vector<ClumpSphere> cand;
  const std::size_t points = std::min<std::size_t>(samples.size(), 600);
  const std::size_t stride = std::max<std::size_t>(1, samples.size() / points);
  for (std::size_t k = 0; k < samples.size(); k += stride) {
    const auto big = grow_tangent_sphere(q, samples[k].point, samples[k].normal, scale, tol);
    cand.push_back(big);
    for (double f : {0.7, 0.45}) {
      const double r = f * big.radius;
      cand.push_back({samples[k].point - r * samples[k].normal, r});
    }
  }
  const std::size_t m = cand.size(), ns = samples.size();
  // gap[c][k]: positive part of the distance from sample k to candidate c, squared.
  std::vector<float> gap2(m * ns);
  for (std::size_t c = 0; c < m; ++c) {
    for (std::size_t k = 0; k < ns; ++k) {
      const double d = std::max(0.0, (samples[k].point - cand[c].center).norm() - cand[c].radius);
      gap2[c * ns + k] = static_cast<float>(d * d);
    }
  }
  const auto n = static_cast<std::size_t>(std::min<int>(o.spheres, static_cast<int>(m)));
  std::vector<std::size_t> chosen;
  std::vector<float> cur(ns, std::numeric_limits<float>::infinity());
  std::vector<char> used(m, 0);
  while (chosen.size() < n) {
    double best = std::numeric_limits<double>::infinity();
    std::size_t pick = 0;
    for (std::size_t c = 0; c < m; ++c) {
      if (used[c]) continue;
      double total = 0;
      const float* g = &gap2[c * ns];
      for (std::size_t k = 0; k < ns; ++k) total += static_cast<double>(std::min(cur[k], g[k]));
      if (total < best) {
        best = total;
        pick = c;
      }
    }
    used[pick] = 1;
    chosen.push_back(pick);
    for (std::size_t k = 0; k < ns; ++k) cur[k] = std::min(cur[k], gap2[pick * ns + k]);
  }
  // Swap passes: replace one chosen sphere by the candidate that lowers the total most.
  auto total_of = [&](const std::vector<std::size_t>& set) {
    double t = 0;
    for (std::size_t k = 0; k < ns; ++k) {
      float b = std::numeric_limits<float>::infinity();
      for (auto c : set) b = std::min(b, gap2[c * ns + k]);
      t += static_cast<double>(b);
    }
    return t;
  };
  double current = total_of(chosen);
  for (int pass = 0; pass < 2 && n > 1; ++pass) {
    bool improved = false;
    for (std::size_t i = 0; i < chosen.size(); ++i) {
      std::vector<float> without(ns, std::numeric_limits<float>::infinity());
      for (std::size_t j = 0; j < chosen.size(); ++j) {
        if (j == i) continue;
        for (std::size_t k = 0; k < ns; ++k) {
          without[k] = std::min(without[k], gap2[chosen[j] * ns + k]);
        }
      }
      double best = current;
      std::size_t pick = chosen[i];
      for (std::size_t c = 0; c < m; ++c) {
        if (used[c]) continue;
        double t = 0;
        const float* g = &gap2[c * ns];
        for (std::size_t k = 0; k < ns && t < best; ++k)
          t += static_cast<double>(std::min(without[k], g[k]));
        if (t < best * (1 - 1e-9)) {
          best = t;
          pick = c;
        }
      }
      if (pick != chosen[i]) {
        used[chosen[i]] = 0;
        used[pick] = 1;
        chosen[i] = pick;
        current = best;
        improved = true;
      }
    }
    if (!improved) break;
  }
  std::vector<ClumpSphere> out;
  for (auto c : chosen) out.push_back(cand[c]);
  return out;
}

std::vector<ClumpSphere> fit_optimized(const MeshQuery& q,
                                       const std::vector<SurfaceSample>& samples,
                                       const FitOptions& o) {
  const Optimizer opt(q, samples, o);
  std::vector<ClumpSphere> best = select_inscribed(q, samples, o);
  double best_cost = opt.run(best);
  const double scale = extent_of(q.mesh()).maxCoeff();
  for (int round = 0; round < o.reseed_rounds && best.size() > 1; ++round) {
    // Move the least useful sphere to the worst-covered surface point and refit.
    std::vector<ClumpSphere> trial = best;
    const auto rise = opt.usefulness(trial);
    const auto weakest =
        static_cast<std::size_t>(std::min_element(rise.begin(), rise.end()) - rise.begin());
    trial.erase(trial.begin() + static_cast<std::ptrdiff_t>(weakest));
    const std::size_t k = opt.worst_sample(trial);
    trial.push_back(
        grow_tangent_sphere(q, samples[k].point, samples[k].normal, scale, 1e-4 * scale));
    const double c = opt.run(trial);
    if (c < best_cost * (1 - 1e-4)) {
      best = std::move(trial);
      best_cost = c;
    } else {
      break;
    }
  }
  return best;
}

}  // namespace

std::vector<ClumpSphere> fit_spheres(const MeshQuery& query, const FitOptions& options) {
  if (options.spheres < 1) throw std::invalid_argument("a clump needs at least one sphere");
  switch (options.method) {
    case ClumpMethod::edt_greedy:
      return fit_edt_greedy(query, options);
    case ClumpMethod::favier:
      return fit_favier(query, options);
    case ClumpMethod::ferellec_mcdowell: {
      const auto samples = sample_surface(query.mesh(), options.fit_samples, options.seed);
      return fit_ferellec_mcdowell(query, samples, options);
    }
    case ClumpMethod::optimized: {
      const auto samples = sample_surface(query.mesh(), options.fit_samples, options.seed);
      return fit_optimized(query, samples, options);
    }
  }
  return {};
}

Fidelity evaluate_fidelity(const MeshQuery& query, const std::vector<ClumpSphere>& spheres,
                           double density, const Eigen::Vector3d& mesh_moments,
                           const FidelityOptions& options) {
  const TriMesh& m = query.mesh();
  Fidelity f;
  f.sphere_count = static_cast<int>(spheres.size());
  f.mesh_volume = compute_mass_properties(m).volume;
  f.mesh_bbox = extent_of(m);
  f.mesh_principal_moments = mesh_moments;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (const auto& s : spheres) {
    lo = lo.cwiseMin(s.center - Eigen::Vector3d::Constant(s.radius));
    hi = hi.cwiseMax(s.center + Eigen::Vector3d::Constant(s.radius));
    f.max_protrusion = std::max(f.max_protrusion, s.radius - query.signed_distance(s.center));
  }
  f.max_protrusion = std::max(f.max_protrusion, 0.0);
  f.union_bbox = hi - lo;
  // Union volume and second moments by voxel count (midpoint rule), cell self-inertia added.
  const double h = f.mesh_bbox.maxCoeff() / std::max(options.voxels_along_longest, 8);
  f.voxel_size = h;
  const Grid g = grid_over(lo, hi, h);
  std::vector<unsigned char> mark(static_cast<std::size_t>(g.nx) * static_cast<std::size_t>(g.ny) *
                                      static_cast<std::size_t>(g.nz),
                                  0);
  for (const auto& s : spheres) {
    const Eigen::Vector3d rel = (s.center - g.origin) / h;
    const double rr = s.radius / h;
    const int i0 = std::max(0, static_cast<int>(std::ceil(rel.x() - rr)));
    const int i1 = std::min(g.nx - 1, static_cast<int>(std::floor(rel.x() + rr)));
    for (int i = i0; i <= i1; ++i) {
      const double dx = i - rel.x();
      const double ry2 = rr * rr - dx * dx;
      if (ry2 < 0) continue;
      const double ry = std::sqrt(ry2);
      const int j0 = std::max(0, static_cast<int>(std::ceil(rel.y() - ry)));
      const int j1 = std::min(g.ny - 1, static_cast<int>(std::floor(rel.y() + ry)));
      for (int j = j0; j <= j1; ++j) {
        const double dy = j - rel.y();
        const double rz2 = ry2 - dy * dy;
        if (rz2 < 0) continue;
        const double rz = std::sqrt(rz2);
        const int k0 = std::max(0, static_cast<int>(std::ceil(rel.z() - rz)));
        const int k1 = std::min(g.nz - 1, static_cast<int>(std::floor(rel.z() + rz)));
        const std::size_t row = (static_cast<std::size_t>(i) * static_cast<std::size_t>(g.ny) +
                                 static_cast<std::size_t>(j)) *
                                static_cast<std::size_t>(g.nz);
        for (int k = k0; k <= k1; ++k) mark[row + static_cast<std::size_t>(k)] = 1;
      }
    }
  }
  // Moments in grid-index units (plain scalars: this loop visits millions of cells and must
  // stay cheap in unoptimised sanitizer builds too), converted to metres below.
  double count = 0, sx = 0, sy = 0, sz = 0, sxx = 0, syy = 0, szz = 0, sxy = 0, sxz = 0, syz = 0;
  for (int i = 0; i < g.nx; ++i) {
    for (int j = 0; j < g.ny; ++j) {
      const std::size_t row = (static_cast<std::size_t>(i) * static_cast<std::size_t>(g.ny) +
                               static_cast<std::size_t>(j)) *
                              static_cast<std::size_t>(g.nz);
      double n_row = 0, sk = 0, skk = 0;
      for (int k = 0; k < g.nz; ++k) {
        if (mark[row + static_cast<std::size_t>(k)] == 0) continue;
        n_row += 1;
        sk += k;
        skk += static_cast<double>(k) * k;
      }
      if (n_row == 0) continue;
      count += n_row;
      sx += i * n_row;
      sy += j * n_row;
      sz += sk;
      sxx += static_cast<double>(i) * i * n_row;
      syy += static_cast<double>(j) * j * n_row;
      szz += skk;
      sxy += static_cast<double>(i) * j * n_row;
      sxz += i * sk;
      syz += j * sk;
    }
  }
  const double cell = h * h * h;
  f.union_volume = count * cell;
  f.volume_error = (f.union_volume - f.mesh_volume) / f.mesh_volume;
  if (count > 0) {
    // Index moments -> positions x = origin + h * index.
    const Eigen::Vector3d mean_index(sx / count, sy / count, sz / count);
    Eigen::Matrix3d idx_cov;
    idx_cov << sxx, sxy, sxz, sxy, syy, syz, sxz, syz, szz;
    idx_cov = idx_cov / count - mean_index * mean_index.transpose();
    Eigen::Matrix3d cov = idx_cov * (h * h) * f.union_volume;  // int (x - com)(x - com)^T dV
    cov += Eigen::Matrix3d::Identity() * (f.union_volume * h * h / 12.0);  // cell self-moment
    const Eigen::Matrix3d inertia = density * (cov.trace() * Eigen::Matrix3d::Identity() - cov);
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(inertia);
    Eigen::Vector3d moments = eig.eigenvalues();
    closest_proper_frame(eig.eigenvectors(), moments);
    f.union_principal_moments = moments;
  }
  // Surface deviation from independent samples of the mesh surface.
  const auto samples = sample_surface(m, options.surface_samples, options.seed);
  double sum = 0;
  for (const auto& s : samples) {
    const double d = std::abs(union_distance(spheres, s.point));
    sum += d;
    f.max_surface_deviation = std::max(f.max_surface_deviation, d);
  }
  f.surface_samples = static_cast<int>(samples.size());
  f.mean_surface_deviation = samples.empty() ? 0 : sum / static_cast<double>(samples.size());
  return f;
}

Clump make_clump(const TriMesh& mesh, const ClumpRequest& request) {
  const MassProperties mp = compute_mass_properties(mesh);
  Clump c;
  c.name = request.name;
  c.volume = mp.volume;
  if (request.mass > 0) {
    c.mass = request.mass;
    c.density = request.mass / mp.volume;
  } else if (request.density > 0) {
    c.density = request.density;
    c.mass = request.density * mp.volume;
  } else {
    throw std::invalid_argument("give the clump a positive mass or density");
  }
  c.principal_moments = c.density * mp.principal_unit_density;
  c.rotation_mesh_to_body = mp.rotation_mesh_to_body;
  c.com_in_mesh_frame = mp.centroid;
  c.method = to_string(request.fit.method);
  TriMesh body = mesh;
  body.transform(mp.rotation_mesh_to_body, -mp.rotation_mesh_to_body * mp.centroid);
  const MeshQuery query(body);
  c.spheres = fit_spheres(query, request.fit);
  c.fidelity =
      evaluate_fidelity(query, c.spheres, c.density, c.principal_moments, request.fidelity);
  return c;
}

Clump make_clump_to_target(const TriMesh& mesh, ClumpRequest request, const FidelityTarget& target,
                           int max_spheres, std::vector<Fidelity>* tried) {
  Clump last;
  for (int n = 1; n <= max_spheres; ++n) {
    request.fit.spheres = n;
    last = make_clump(mesh, request);
    if (tried != nullptr) tried->push_back(last.fidelity);
    if (target.met(last.fidelity)) return last;
  }
  return last;
}

}  // namespace seedsim::shapes
