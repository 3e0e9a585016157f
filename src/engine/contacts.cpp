// The contact pipeline of ContactMode::dem, one step:
//   1. candidates: child-sphere pairs and sphere-wall pairs within a margin, from Bullet
//      (callbacks/bullet_glue.h), sorted by key. With a skin the list is kept until some
//      sphere or moving wall has moved half the skin (the Verlet-list criterion: two spheres
//      closing in can only meet after one of them moved skin/2); without one it is rebuilt
//      every step with zero margin, which is the per-step Bullet path.
//   2. narrowphase: the exact overlap of each candidate, in candidate order, so contacts come
//      out sorted by key. Both paths run this same code, hence the same contacts and forces.
//   3. merge: the sorted contacts of this step against the sorted contacts of the last one, in
//      one linear pass: matched keys keep their history, new ones start virgin, the rest ended.
//   4. laws: every contact evaluated independently (in parallel when threads > 1).
//   5. accumulation of forces, torques and energy tallies in key order, on one thread, so the
//      sums and therefore the results do not depend on the thread count.
#include <algorithm>
#include <cmath>
#include <limits>

#include "engine/world.h"

#ifdef SEEDSIM_OPENMP
#include <omp.h>
#endif

namespace seedsim {

namespace {
constexpr std::uint32_t kNewContact = 0xffffffffu;  ///< hist_src_: no history yet
}  // namespace

void World::report_pair_candidate(std::size_t sa, std::size_t sb) {
  std::size_t a = static_cast<std::size_t>(sphere_body_[sa]);
  std::size_t b = static_cast<std::size_t>(sphere_body_[sb]);
  if (a > b) {
    std::swap(a, b);
    std::swap(sa, sb);
  }
  const ContactKey key{
      static_cast<std::uint32_t>(a), static_cast<std::uint32_t>(sa - sphere_begin_[a]),
      static_cast<std::uint32_t>(b), static_cast<std::uint32_t>(sb - sphere_begin_[b])};
  reports_.push_back({key, static_cast<std::uint32_t>(sa), static_cast<std::uint32_t>(sb), -1});
}

void World::report_wall_candidate(std::size_t s, std::size_t w, int triangle) {
  const std::size_t b = static_cast<std::size_t>(sphere_body_[s]);
  const ContactKey key{static_cast<std::uint32_t>(b),
                       static_cast<std::uint32_t>(s - sphere_begin_[b]),
                       static_cast<std::uint32_t>(w) | ContactKey::kWallBit, 0};
  reports_.push_back({key, static_cast<std::uint32_t>(s), static_cast<std::uint32_t>(w), triangle});
}

void World::update_wall_frames() {
  wall_frames_.resize(walls_.size());
  for (std::size_t w = 0; w < walls_.size(); ++w) {
    const Pose p = wall_pose(static_cast<int>(w));
    wall_frames_[w].position = p.position;
    wall_frames_[w].rotation = p.orientation.toRotationMatrix();
  }
}

void World::rebuild_candidates() {
  candidate_margin_ = skin_length_;
  reports_.clear();
  bullet_->detect_candidates(candidate_margin_);
  std::sort(reports_.begin(), reports_.end(),
            [](const CandidateReport& x, const CandidateReport& y) {
              return x.key < y.key || (x.key == y.key && x.tri < y.tri);
            });
  candidates_.clear();
  candidate_tris_.clear();
  for (std::size_t k = 0; k < reports_.size(); ++k) {
    const CandidateReport& r = reports_[k];
    if (!candidates_.empty() && candidates_.back().key == r.key) {
      if (r.tri >= 0 && candidate_tris_.back() != r.tri) {  // another triangle of that mesh
        candidate_tris_.push_back(r.tri);
        ++candidates_.back().tri_count;
      }
      continue;  // the same pair reported twice (two broadphase pairs cannot, but be safe)
    }
    // Two bodies that neither forces nor moves (a fixed or prescribed body against a wall or
    // against another such body) have no contact physics: m* would be infinite and the damping
    // force inf * 0. Such pairs are not candidates.
    const std::size_t ba = r.key.body_a;
    if (!is_free(ba) && (r.key.is_wall() || !is_free(r.key.body_b))) continue;
    Candidate c;
    c.key = r.key;
    c.sphere_a = r.sphere_a;
    c.other = r.other;
    // R* and m* of the pair, once per list instead of once per contact and step (the same
    // functions of the same constants, so the same bits).
    const double mass_a = is_free(ba) ? mass_[ba] : std::numeric_limits<double>::infinity();
    if (r.key.is_wall()) {
      c.radius_eff = law::effective_radius(sphere_radius_[r.sphere_a], 0.0);
      c.mass_eff = law::effective_mass(mass_a, std::numeric_limits<double>::infinity());
    } else {
      const std::size_t bb = r.key.body_b;
      const double mass_b = is_free(bb) ? mass_[bb] : std::numeric_limits<double>::infinity();
      c.radius_eff = law::effective_radius(sphere_radius_[r.sphere_a], sphere_radius_[r.other]);
      c.mass_eff = law::effective_mass(mass_a, mass_b);
    }
    if (r.tri >= 0) {
      c.tri_begin = static_cast<std::int32_t>(candidate_tris_.size());
      c.tri_count = 1;
      candidate_tris_.push_back(r.tri);
    }
    candidates_.push_back(c);
  }
  build_sphere_pos_ = sphere_pos_;
  build_wall_pose_.resize(walls_.size());
  for (std::size_t w = 0; w < walls_.size(); ++w)
    build_wall_pose_[w] = wall_pose(static_cast<int>(w));
  candidates_valid_ = skin_length_ > 0.0;
  ++rebuilds_;
}

bool World::candidates_stale() {
  if (!candidates_valid_) return true;
  const double limit2 = 0.25 * skin_length_ * skin_length_;
  double worst = 0.0;
  double lx = std::numeric_limits<double>::infinity(), ly = lx, lz = lx, hx = -lx, hy = -lx,
         hz = -lx;
  const std::ptrdiff_t m = static_cast<std::ptrdiff_t>(sphere_pos_.size());
#ifdef SEEDSIM_OPENMP
#pragma omp parallel for schedule(static) num_threads(threads_) if (threads_ > 1 && m > 4096) \
    reduction(max                                                                             \
              : worst, hx, hy, hz) reduction(min                                              \
                                             : lx, ly, lz)
#endif
  for (std::ptrdiff_t i = 0; i < m; ++i) {
    const std::size_t s = static_cast<std::size_t>(i);
    const Vec3& p = sphere_pos_[s];
    worst = std::max(worst, (p - build_sphere_pos_[s]).squaredNorm());
    lx = std::min(lx, p.x());
    ly = std::min(ly, p.y());
    lz = std::min(lz, p.z());
    hx = std::max(hx, p.x());
    hy = std::max(hy, p.y());
    hz = std::max(hz, p.z());
  }
  const Vec3 lo(lx, ly, lz), hi(hx, hy, hz);
  if (worst > limit2) return true;
  // A moving wall: its points near the spheres moved at most |dx| + angle * (distance from
  // its origin to the far corner of the spheres' bounding box).
  for (std::size_t w = 0; w < walls_.size(); ++w) {
    if (walls_[w].motion.empty()) continue;
    const Pose now = wall_pose(static_cast<int>(w));
    const Pose& then = build_wall_pose_[w];
    const double angle = now.orientation.angularDistance(then.orientation);
    const Vec3 c = 0.5 * (lo + hi);
    const double reach = (c - now.position).norm() + 0.5 * (hi - lo).norm();
    const double moved = (now.position - then.position).norm() + angle * reach;
    if (moved * moved > limit2) return true;
  }
  return false;
}

RawContact World::wall_contact(std::size_t s, std::size_t w, const SurfacePoint& sp,
                               std::uint32_t slot) const {
  const double r = sphere_radius_[s];
  const WallFrame& f = wall_frames_[w];
  const Vec3 local = f.rotation.transpose() * (sphere_pos_[s] - f.position);
  Vec3 n_local;
  const Vec3 diff = sp.point - local;
  const double len = diff.norm();
  if (len > 1e-14 * r) {
    n_local = sp.distance >= 0 ? Vec3(diff / len) : Vec3(-diff / len);
  } else {
    n_local = Vec3(0, 0, -1);  // centre exactly on a plane-like surface: push along +z
  }
  const std::size_t b = static_cast<std::size_t>(sphere_body_[s]);
  RawContact c;
  c.key = {static_cast<std::uint32_t>(b), static_cast<std::uint32_t>(s - sphere_begin_[b]),
           static_cast<std::uint32_t>(w) | ContactKey::kWallBit, slot};
  c.normal = f.rotation * n_local;
  c.overlap = r - sp.distance;
  c.point = sphere_pos_[s] + (r - 0.5 * c.overlap) * c.normal;
  c.radius_a = r;
  c.radius_b = 0.0;
  return c;
}

void World::narrowphase_range(std::size_t begin, std::size_t end, std::vector<RawContact>& out,
                              std::vector<SurfacePoint>& mesh_points) const {
  for (std::size_t ci = begin; ci < end; ++ci) {
    const Candidate& cd = candidates_[ci];
    if (!cd.key.is_wall()) {
      const std::size_t sa = cd.sphere_a, sb = cd.other;
      const Vec3 d = sphere_pos_[sb] - sphere_pos_[sa];
      const double ra = sphere_radius_[sa], rb = sphere_radius_[sb];
      const double rs = ra + rb;
      const double dist2 = d.squaredNorm();
      if (dist2 >= rs * rs) continue;
      const double dist = std::sqrt(dist2);
      if (dist == 0.0) continue;  // coincident centres: no defined normal
      RawContact c;
      c.key = cd.key;
      c.normal = d / dist;
      c.overlap = rs - dist;
      c.point = sphere_pos_[sa] + (ra - 0.5 * c.overlap) * c.normal;
      c.radius_a = ra;
      c.radius_b = rb;
      c.radius_eff = cd.radius_eff;
      c.mass_eff = cd.mass_eff;
      out.push_back(c);
      continue;
    }
    const std::size_t s = cd.sphere_a, w = cd.other;
    const WallDef& def = walls_[w];
    const WallFrame& f = wall_frames_[w];
    const double r = sphere_radius_[s];
    const Vec3 local = f.rotation.transpose() * (sphere_pos_[s] - f.position);
    if (def.kind == WallKind::mesh) {
      mesh_surface_points(def, candidate_tris_.data() + cd.tri_begin,
                          static_cast<std::size_t>(cd.tri_count), local, r, mesh_points);
      for (std::size_t k = 0; k < mesh_points.size(); ++k) {
        out.push_back(wall_contact(s, w, mesh_points[k], static_cast<std::uint32_t>(k)));
        out.back().radius_eff = cd.radius_eff;
        out.back().mass_eff = cd.mass_eff;
      }
      continue;
    }
    const SurfacePoint sp = closest_on_analytic_wall(def, local);
    if (sp.distance < r) {
      out.push_back(wall_contact(s, w, sp, 0));
      out.back().radius_eff = cd.radius_eff;
      out.back().mass_eff = cd.mass_eff;
    }
  }
}

void World::narrowphase() {
  raw_.clear();
  const std::size_t n = candidates_.size();
  // Fixed blocks of candidates, independent of the thread count; each block's contacts are
  // appended in block order, so the list is the same (and sorted) however many threads ran.
  constexpr std::size_t kBlock = 256;
  const std::size_t blocks = (n + kBlock - 1) / kBlock;
  if (threads_ <= 1 || blocks <= 1) {
    std::vector<SurfacePoint> mesh_points;
    narrowphase_range(0, n, raw_, mesh_points);
    return;
  }
  block_raw_.resize(blocks);
  const std::ptrdiff_t nb = static_cast<std::ptrdiff_t>(blocks);
#ifdef SEEDSIM_OPENMP
#pragma omp parallel for schedule(static) num_threads(threads_)
#endif
  for (std::ptrdiff_t bi = 0; bi < nb; ++bi) {
    const std::size_t b = static_cast<std::size_t>(bi);
    std::vector<SurfacePoint> mesh_points;
    block_raw_[b].clear();
    narrowphase_range(b * kBlock, std::min(n, (b + 1) * kBlock), block_raw_[b], mesh_points);
  }
  for (const std::vector<RawContact>& part : block_raw_)
    raw_.insert(raw_.end(), part.begin(), part.end());
}

void World::compute_forces() {
  const std::ptrdiff_t nb = static_cast<std::ptrdiff_t>(x_.size());
  for (std::ptrdiff_t i = 0; i < nb; ++i) {
    const std::size_t b = static_cast<std::size_t>(i);
    f_[b] = is_free(b) ? Vec3(mass_[b] * config_.gravity) : Vec3::Zero();
    t_[b].setZero();
  }
  update_wall_frames();
  if (candidates_stale()) rebuild_candidates();
  narrowphase();

  // 3. merge with the previous step's contacts (both sorted by key). Only the index of each
  // contact's history in the last step's table is recorded here; the law loop reads it from
  // there and writes the updated record into the new table, one pass over the histories.
  const std::size_t nc = raw_.size();
  next_hist_.resize(nc);
  hist_src_.resize(nc);
  ended_keys_.clear();
  ended_hist_.clear();
  {
    std::size_t j = 0;
    for (std::size_t i = 0; i < nc; ++i) {
      while (j < active_keys_.size() && active_keys_[j] < raw_[i].key) {
        ended_keys_.push_back(active_keys_[j]);
        ended_hist_.push_back(active_hist_[j]);
        ++j;
      }
      if (j < active_keys_.size() && active_keys_[j] == raw_[i].key) {
        hist_src_[i] = static_cast<std::uint32_t>(j++);
      } else {
        hist_src_[i] = kNewContact;
      }
    }
    for (; j < active_keys_.size(); ++j) {
      ended_keys_.push_back(active_keys_[j]);
      ended_hist_.push_back(active_hist_[j]);
    }
  }

  // 4. the laws, each contact on its own
  results_.resize(nc);
  records_.resize(config_.record_contacts ? nc : 0);
  const std::ptrdiff_t ncs = static_cast<std::ptrdiff_t>(nc);
#ifdef SEEDSIM_OPENMP
#pragma omp parallel for schedule(static) num_threads(threads_) if (threads_ > 1 && nc > 256)
#endif
  for (std::ptrdiff_t i = 0; i < ncs; ++i) {
    const RawContact& c = raw_[static_cast<std::size_t>(i)];
    const std::size_t a = c.key.body_a;
    const bool wall = c.key.is_wall();
    const std::size_t b = wall ? 0 : c.key.body_b;
    const int type_b = wall ? walls_[c.key.wall()].type : type_[b];
    const law::PairLaw& law = laws_[pair_index(type_[a], type_b)];
    law::ContactGeometry g;
    g.overlap = c.overlap;
    g.normal = c.normal;
    const Vec3 va = v_[a] + w_[a].cross(c.point - x_[a]);
    g.velocity =
        va - (wall ? point_velocity_b(c.key, c.point) : Vec3(v_[b] + w_[b].cross(c.point - x_[b])));
    g.omega_i = w_[a];
    g.arm_i = (c.point - x_[a]).norm();
    g.mass_eff = c.mass_eff;
    g.radius_eff = c.radius_eff;
    g.rolling_inertia_i = is_free(a) ? inertia_[a].mean() + mass_[a] * g.arm_i * g.arm_i : 0.0;
    if (!wall) {
      g.omega_j = w_[b];
      g.arm_j = (c.point - x_[b]).norm();
      g.rolling_inertia_j = is_free(b) ? inertia_[b].mean() + mass_[b] * g.arm_j * g.arm_j : 0.0;
    }
    g.j_is_wall = wall;
    g.dt = config_.dt;
    const std::uint32_t src = hist_src_[static_cast<std::size_t>(i)];
    law::ContactHistory h = src == kNewContact ? law::ContactHistory{} : active_hist_[src];
    law::ContactResult& r = results_[static_cast<std::size_t>(i)];
    r = law::evaluate_contact(law, g, h);
    h.last_point = c.point;
    next_hist_[static_cast<std::size_t>(i)] = h;
    if (config_.record_contacts) {
      ContactRecord& rec = records_[static_cast<std::size_t>(i)];
      rec.key = c.key;
      rec.point = c.point;
      rec.normal = c.normal;
      rec.overlap = c.overlap;
      rec.force = r.force;
      rec.normal_force = r.normal_force;
      rec.branch = r.branch;
      rec.sliding = r.sliding;
    }
  }

  // 5. accumulation in key order. A body's contributions arrive in the order of the sorted
  // contacts that involve it: first those where it is body b (their body a is lower, so they
  // sort first), then those where it is body a (one contiguous run). Each body sums its own
  // contributions in exactly that order, so the bodies can be summed in parallel and the sums
  // are bit for bit those of one pass over the contacts on one thread.
  const std::size_t nbody = x_.size();
  as_a_begin_.assign(nbody + 1, 0);
  as_b_begin_.assign(nbody + 1, 0);
  for (std::size_t i = 0; i < nc; ++i) {
    const ContactKey& k = raw_[i].key;
    ++as_a_begin_[k.body_a + 1];
    if (!k.is_wall()) ++as_b_begin_[k.body_b + 1];
  }
  for (std::size_t b = 0; b < nbody; ++b) {
    as_a_begin_[b + 1] += as_a_begin_[b];
    as_b_begin_[b + 1] += as_b_begin_[b];
  }
  as_b_list_.resize(as_b_begin_[nbody]);
  as_b_fill_.assign(as_b_begin_.begin(), as_b_begin_.end() - 1);
  for (std::size_t i = 0; i < nc; ++i) {
    const ContactKey& k = raw_[i].key;
    if (!k.is_wall()) as_b_list_[as_b_fill_[k.body_b]++] = static_cast<std::uint32_t>(i);
  }
  const std::ptrdiff_t nbs = static_cast<std::ptrdiff_t>(nbody);
#ifdef SEEDSIM_OPENMP
#pragma omp parallel for schedule(static) num_threads(threads_) if (threads_ > 1 && nbody > 2048)
#endif
  for (std::ptrdiff_t bi = 0; bi < nbs; ++bi) {
    const std::size_t b = static_cast<std::size_t>(bi);
    Vec3 f = f_[b], t = t_[b];
    for (std::uint32_t k = as_b_begin_[b]; k < as_b_begin_[b + 1]; ++k) {
      const std::size_t i = as_b_list_[k];
      const law::ContactResult& r = results_[i];
      f -= r.force;
      t += (raw_[i].point - x_[b]).cross(-r.force) + r.torque_j;
    }
    for (std::uint32_t i = as_a_begin_[b]; i < as_a_begin_[b + 1]; ++i) {
      const law::ContactResult& r = results_[i];
      f += r.force;
      t += (raw_[i].point - x_[b]).cross(r.force) + r.torque_i;
    }
    f_[b] = f;
    t_[b] = t;
  }
  double stored_n = 0.0, stored_t = 0.0, stored_r = 0.0;
  for (std::size_t i = 0; i < nc; ++i) {
    const RawContact& c = raw_[i];
    const law::ContactResult& r = results_[i];
    const std::size_t a = c.key.body_a;
    const bool wall = c.key.is_wall();
    tally_.normal_damping += r.energy.normal_damping;
    tally_.tangential_damping += r.energy.tangential_damping;
    tally_.sliding += r.energy.sliding;
    tally_.rolling += r.energy.rolling;
    tally_.hysteresis += r.energy.hysteresis;
    tally_.numerical += r.energy.numerical;
    stored_n += r.stored_normal;
    stored_t += r.stored_tangential;
    stored_r += r.stored_rolling;
    // Work by walls and prescribed bodies: the power they deliver is (force on the other
    // body) . (their material velocity at the contact); here with half-step velocities.
    const bool b_infinite = wall || !is_free(c.key.body_b);
    if (b_infinite) {
      tally_.boundary_work += r.force.dot(point_velocity_b(c.key, c.point)) * config_.dt;
    }
    if (!is_free(a)) {
      const Vec3 va = v_[a] + w_[a].cross(c.point - x_[a]);
      tally_.boundary_work -= r.force.dot(va) * config_.dt;
    }
  }
  contact_count_ = nc;
  tally_.stored_normal = stored_n;
  tally_.stored_tangential = stored_t;
  tally_.stored_rolling = stored_r;

  // Contacts of the last step not in contact now have ended: close their books (key order).
  for (std::size_t k = 0; k < ended_keys_.size(); ++k) {
    const ContactKey& key = ended_keys_[k];
    const law::ContactHistory& h = ended_hist_[k];
    const int tb = key.is_wall() ? walls_[key.wall()].type : type_[key.body_b];
    // The step that ended it moved the bodies by their current (half-step) velocities.
    law::ContactGeometry last;
    const Vec3 va = v_[key.body_a] + w_[key.body_a].cross(h.last_point - x_[key.body_a]);
    last.velocity = va - point_velocity_b(key, h.last_point);
    last.omega_i = w_[key.body_a];
    if (!key.is_wall()) last.omega_j = w_[key.body_b];
    last.dt = config_.dt;
    const law::EnergyStep e =
        law::finish_contact(laws_[pair_index(type_[key.body_a], tb)], h, &last);
    tally_.hysteresis += e.hysteresis;
    tally_.sliding += e.sliding;
    tally_.rolling += e.rolling;
    tally_.numerical += e.numerical;
  }
  active_keys_.resize(nc);
  for (std::size_t i = 0; i < nc; ++i) active_keys_[i] = raw_[i].key;
  active_hist_.swap(next_hist_);
}

}  // namespace seedsim
