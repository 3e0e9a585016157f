// The contact pipeline of ContactMode::dem, one step, in one OpenMP team (World::advance):
//   0. motion: each body's opening half-kick and drift (or its prescribed pose), its child
//      spheres placed, its force set to gravity, and per thread the largest sphere
//      displacement since the list was built. One barrier.
//   1. candidates: child-sphere pairs and sphere-wall pairs within a margin, from Bullet
//      (callbacks/bullet_glue.h), sorted by key. With a skin the list is kept until some
//      sphere or moving wall has moved half the skin (the Verlet-list criterion: two spheres
//      closing in can only meet after one of them moved skin/2); without one it is rebuilt
//      every step with zero margin, which is the per-step Bullet path. A rebuild: Bullet's AABB
//      tree updated on one thread, its walk shared out in parts, the reports merged and sorted
//      on one thread (three barriers).
//   2. narrowphase: the exact overlap of each candidate, in fixed blocks of kBlock candidates,
//      so contacts come out sorted by key. Both paths run this same code, hence the same
//      contacts and forces. One barrier, then the blocks' offsets on one thread, one barrier.
//   3. merge and laws, per block: the block's contacts against the last step's contacts in the
//      block's key range (one binary search, then a linear pass): matched keys keep their
//      history, new ones start virgin, the rest ended and close their books; then every
//      contact evaluated on its own. One barrier.
//   4. the energy tallies on one thread; accumulation per body, each body's contributions in
//      key order (where it is body b first, then its own run as body a), then its closing
//      half-kick.
// Every sum is taken in an order fixed by the keys and the block size, never by the thread
// count, so the results are bit for bit the same with any number of threads. Who does what
// is decided by measured cost only (block_split, split_bodies): each thread takes a run of
// blocks for 2 and 3, and a run of bodies for 4, of equal cost in the last step, which keeps
// the bottom of a settling bed, where the contacts are, from landing on one thread. A team of
// passively waiting threads is woken once per step and meets at four barriers; on a shared
// machine the waits for a descheduled partner, not the work, are what a second thread loses
// (bench --stages shows both per thread).
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <stdexcept>

#include "engine/world.h"

#ifdef SEEDSIM_OPENMP
#include <omp.h>
#endif

namespace seedsim {

namespace {
/// Candidates per block of the narrowphase and the laws: fixed, so that the contacts, their
/// order and every per-block sum are the same whatever the thread count.
constexpr std::size_t kBlock = 256;

using Clock = std::chrono::steady_clock;

double thread_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

/// One thread's stopwatch for StageProfile: lap(stage) books the time since the last lap.
/// Thread CPU time is a system call here (about 2 us): profiling costs some 30 us per step.
struct Laps {
  std::array<double, StageProfile::count>* row = nullptr;
  std::array<double, StageProfile::count>* cpu_row = nullptr;
  Clock::time_point last;
  double last_cpu = 0.0;
  void lap(int stage) {
    if (!row) return;
    const Clock::time_point now = Clock::now();
    const double cpu = thread_cpu_seconds();
    (*row)[static_cast<std::size_t>(stage)] += std::chrono::duration<double>(now - last).count();
    (*cpu_row)[static_cast<std::size_t>(stage)] += cpu - last_cpu;
    last = now;
    last_cpu = cpu;
  }
  /// A lap of two interleaved stages: `part` wall seconds of it (timed by the wall clock
  /// alone) go to stage `b`, the rest to `a`; the thread CPU time is split in that proportion.
  void lap_split(int a, int b, double part) {
    if (!row) return;
    const Clock::time_point now = Clock::now();
    const double cpu = thread_cpu_seconds();
    const double wall = std::chrono::duration<double>(now - last).count();
    const double share = wall > 0.0 ? std::min(1.0, part / wall) : 0.0;
    (*row)[static_cast<std::size_t>(a)] += wall - share * wall;
    (*row)[static_cast<std::size_t>(b)] += share * wall;
    (*cpu_row)[static_cast<std::size_t>(a)] += (1.0 - share) * (cpu - last_cpu);
    (*cpu_row)[static_cast<std::size_t>(b)] += share * (cpu - last_cpu);
    last = now;
    last_cpu = cpu;
  }
};
}  // namespace

const char* StageProfile::name(int stage) {
  static const char* const names[count] = {"start",        "motion", "motion wait", "rebuild",
                                           "rebuild wait", "narrow", "narrow wait", "offsets",
                                           "offsets wait", "laws",   "laws wait",   "tallies",
                                           "accumulate",   "join",   "serial"};
  return stage >= 0 && stage < count ? names[stage] : "?";
}

World::CandidateReport World::pair_report(std::size_t sa, std::size_t sb) const {
  std::size_t a = static_cast<std::size_t>(sphere_body_[sa]);
  std::size_t b = static_cast<std::size_t>(sphere_body_[sb]);
  if (a > b) {
    std::swap(a, b);
    std::swap(sa, sb);
  }
  const ContactKey key{
      static_cast<std::uint32_t>(a), static_cast<std::uint32_t>(sa - sphere_begin_[a]),
      static_cast<std::uint32_t>(b), static_cast<std::uint32_t>(sb - sphere_begin_[b])};
  return {key, static_cast<std::uint32_t>(sa), static_cast<std::uint32_t>(sb), -1};
}

World::CandidateReport World::wall_report(std::size_t s, std::size_t w, int triangle) const {
  const std::size_t b = static_cast<std::size_t>(sphere_body_[s]);
  const ContactKey key{static_cast<std::uint32_t>(b),
                       static_cast<std::uint32_t>(s - sphere_begin_[b]),
                       static_cast<std::uint32_t>(w) | ContactKey::kWallBit, 0};
  return {key, static_cast<std::uint32_t>(s), static_cast<std::uint32_t>(w), triangle};
}

void World::report_pair_candidate(std::size_t sa, std::size_t sb) {
  reports_.push_back(pair_report(sa, sb));
}

void World::report_wall_candidate(std::size_t s, std::size_t w, int triangle) {
  reports_.push_back(wall_report(s, w, triangle));
}

void World::update_wall_frames() {
  wall_frames_.resize(walls_.size());
  for (std::size_t w = 0; w < walls_.size(); ++w) {
    const Pose p = wall_pose(static_cast<int>(w));
    wall_frames_[w].position = p.position;
    wall_frames_[w].rotation = p.orientation.toRotationMatrix();
  }
}

std::size_t World::begin_rebuild(int team_size, Staleness why) {
  candidate_margin_ = skin_length_;
  reports_.clear();
  const std::size_t nbody = x_.size();
  partial_ = false;
  if (why == Staleness::bodies && config_.partial_rebuild && bullet_->can_refresh()) {
    refresh_bodies_.clear();
    for (const std::vector<std::uint32_t>& m : moved_by_thread_)
      refresh_bodies_.insert(refresh_bodies_.end(), m.begin(), m.end());
    partial_ =
        refresh_bodies_.size() * 4 <= nbody && candidate_tris_.size() <= 2 * live_tris_ + 256;
  }
  if (partial_) {
    // The bodies that moved, alone: their new positions become their build positions, and
    // Bullet is asked for their pairs with every other body as it stands in the tree (at its
    // own build position). On this thread: the refreshed bodies are few.
    std::sort(refresh_bodies_.begin(), refresh_bodies_.end());
    refresh_flag_.resize(nbody, 0);
    for (const std::uint32_t b : refresh_bodies_) {
      refresh_flag_[b] = 1;
      build_x_[b] = x_[b];
      build_q_[b] = q_[b];
      for (std::size_t s = sphere_begin_[b]; s < sphere_begin_[b + 1]; ++s)
        build_sphere_pos_[s] = sphere_pos_[s];
    }
    bullet_->refresh_candidates(candidate_margin_);
    return 0;
  }
  build_sphere_pos_ = sphere_pos_;
  build_x_ = x_;
  build_q_ = q_;
  build_wall_pose_.resize(walls_.size());
  for (std::size_t w = 0; w < walls_.size(); ++w)
    build_wall_pose_[w] = wall_pose(static_cast<int>(w));
  thread_reports_.resize(static_cast<std::size_t>(team_size));
  // Room for about as many reports as the last list had candidates, at once: a list grown by
  // doubling copies its reports again and again, and holds the old copy and the new at once.
  const std::size_t expect =
      (candidates_.size() + candidates_.size() / 8) / static_cast<std::size_t>(team_size) + 1024;
  for (std::vector<CandidateReport>& r : thread_reports_) {
    r.clear();
    r.reserve(expect);
  }
  return bullet_->begin_detection(candidate_margin_);
}

void World::append_candidates(const std::vector<CandidateReport>& reports,
                              std::vector<Candidate>& out) {
  // `reports` sorted by key and triangle. A mesh candidate's triangles go to the end of
  // candidate_tris_, where its tri_begin points.
  const std::size_t first = out.size();
  for (const CandidateReport& r : reports) {
    if (out.size() > first && out.back().key == r.key) {
      if (r.tri >= 0 && candidate_tris_.back() != r.tri) {  // another triangle of that mesh
        candidate_tris_.push_back(r.tri);
        ++out.back().tri_count;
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
    out.push_back(c);
  }
}

void World::merge_refreshed_candidates() {
  // The refreshed bodies' candidates, in key order, merged into the last list without theirs,
  // in place: no key is in both (every new one has a refreshed body, no kept one has). The
  // triangles of dropped mesh candidates stay in candidate_tris_ unused until the next whole
  // rebuild, which comes once they outnumber the used ones (begin_rebuild).
  std::vector<Candidate> fresh;
  append_candidates(reports_, fresh);
  std::size_t kept = 0;
  live_tris_ = 0;
  for (const Candidate& c : fresh) live_tris_ += static_cast<std::size_t>(c.tri_count);
  for (std::size_t i = 0; i < candidates_.size(); ++i) {
    const ContactKey& k = candidates_[i].key;
    if (refresh_flag_[k.body_a] != 0 || (!k.is_wall() && refresh_flag_[k.body_b] != 0)) continue;
    live_tris_ += static_cast<std::size_t>(candidates_[i].tri_count);
    candidates_[kept++] = candidates_[i];
  }
  candidates_.resize(kept + fresh.size());
  std::size_t i = kept, j = fresh.size(), out = kept + fresh.size();
  while (j > 0) {
    if (i > 0 && fresh[j - 1].key < candidates_[i - 1].key)
      candidates_[--out] = candidates_[--i];
    else
      candidates_[--out] = fresh[--j];
  }
}

void World::finish_rebuild() {
  const auto by_key = [](const CandidateReport& x, const CandidateReport& y) {
    return x.key < y.key || (x.key == y.key && x.tri < y.tri);
  };
  if (partial_) {
    std::sort(reports_.begin(), reports_.end(), by_key);
    merge_refreshed_candidates();
  } else {
    // The threads' reports into one list, without a second copy of them all: one thread's
    // list is taken as it is; several are copied into a list of the exact size, each freed as
    // soon as it is copied (the reports, some 100 bytes per sphere, are the rebuild's peak of
    // memory).
    std::size_t total = reports_.size(), lists = 0;
    for (const std::vector<CandidateReport>& r : thread_reports_) {
      total += r.size();
      lists += r.empty() ? 0 : 1;
    }
    if (reports_.empty() && lists == 1) {
      for (std::vector<CandidateReport>& r : thread_reports_)
        if (!r.empty()) reports_.swap(r);
    } else if (lists > 0) {
      reports_.reserve(total);
      for (std::vector<CandidateReport>& r : thread_reports_) {
        reports_.insert(reports_.end(), r.begin(), r.end());
        std::vector<CandidateReport>().swap(r);
      }
    }
    std::sort(reports_.begin(), reports_.end(), by_key);
    candidates_.clear();
    candidate_tris_.clear();
    append_candidates(reports_, candidates_);
    live_tris_ = candidate_tris_.size();
  }
  // Each body's candidates as body a (one run: the list is sorted by key) and as body b, for
  // the accumulation, which then needs no per-step sorting or counting of contacts.
  const std::size_t nbody = x_.size(), ncand = candidates_.size();
  cand_a_begin_.assign(nbody + 1, 0);
  cand_b_begin_.assign(nbody + 1, 0);
  for (const Candidate& c : candidates_) {
    ++cand_a_begin_[c.key.body_a + 1];
    if (!c.key.is_wall()) ++cand_b_begin_[c.key.body_b + 1];
  }
  for (std::size_t b = 0; b < nbody; ++b) {
    cand_a_begin_[b + 1] += cand_a_begin_[b];
    cand_b_begin_[b + 1] += cand_b_begin_[b];
  }
  cand_b_list_.resize(cand_b_begin_[nbody]);
  {
    std::vector<std::uint32_t> fill(cand_b_begin_.begin(), cand_b_begin_.end() - 1);
    for (std::size_t ci = 0; ci < ncand; ++ci) {
      const ContactKey& k = candidates_[ci].key;
      if (!k.is_wall()) cand_b_list_[fill[k.body_b]++] = static_cast<std::uint32_t>(ci);
    }
  }
  cand_first_.assign(ncand + 1, 0);
  const std::size_t blocks = std::max<std::size_t>(1, (ncand + kBlock - 1) / kBlock);
  block_raw_.resize(blocks);
  block_offset_.resize(blocks + 1);
  block_ended_.resize(blocks);
  block_freed_.resize(blocks);
  block_born_.resize(blocks);
  block_cost_.assign(blocks, 0.0);
  block_cost_next_.assign(blocks, 0.0);
  // The histories back in key order once a list's worth of new contacts has scattered them:
  // the laws then read the pool in order, as they read the contacts. At 50,000 spheres the
  // pool (224 bytes a contact) is far larger than the cache, and the laws' cost per contact
  // rose with it. Where a history lives changes no result.
  if (born_since_order_ * 8 > active_keys_.size()) order_history_pool();
  candidates_valid_ = skin_length_ > 0.0;
  ++rebuilds_;
  prepare_drift();
  if (partial_) {
    ++partial_rebuilds_;
    refreshed_bodies_ += static_cast<std::int64_t>(refresh_bodies_.size());
    for (const std::uint32_t b : refresh_bodies_) refresh_flag_[b] = 0;
  }
  if (candidates_valid_) {
    // A list is kept for a hundred steps or so: the reports it was made from are not (about
    // 100 bytes per sphere). The per-step path keeps their storage from step to step.
    std::vector<CandidateReport>().swap(reports_);
    for (std::vector<CandidateReport>& r : thread_reports_) std::vector<CandidateReport>().swap(r);
  }
}

void World::order_history_pool() {
  born_since_order_ = 0;
  const std::size_t n = active_keys_.size(), pool = hist_pool_.size();
  if (n + free_slots_.size() != pool) return;  // not a partition of the pool: leave it
  // src[i]: the slot whose history goes to slot i (contacts first, then the free slots), a
  // permutation of the pool, applied cycle by cycle with one history in hand.
  std::vector<std::uint32_t> src(pool);
  std::copy(active_slot_.begin(), active_slot_.end(), src.begin());
  std::copy(free_slots_.begin(), free_slots_.end(), src.begin() + static_cast<std::ptrdiff_t>(n));
  for (std::size_t i = 0; i < pool; ++i) {
    if (src[i] == i) continue;
    const law::ContactHistory held = hist_pool_[i];
    std::size_t k = i;
    while (src[k] != i) {
      const std::size_t j = src[k];
      hist_pool_[k] = hist_pool_[j];
      src[k] = static_cast<std::uint32_t>(k);
      k = j;
    }
    hist_pool_[k] = held;
    src[k] = static_cast<std::uint32_t>(k);
  }
  for (std::size_t i = 0; i < n; ++i) active_slot_[i] = static_cast<std::uint32_t>(i);
  free_slots_.resize(pool - n);  // the lowest free slot is taken first
  for (std::size_t k = 0; k < pool - n; ++k)
    free_slots_[k] = static_cast<std::uint32_t>(pool - 1 - k);
}

void World::block_split(int team_size, std::vector<std::size_t>& split) const {
  const std::size_t nb = block_raw_.size(), nt = static_cast<std::size_t>(team_size);
  split.assign(nt + 1, nb);
  split[0] = 0;
  if (nt == 1) return;
  // A new list has no costs yet: its candidates stand for them.
  const std::size_t ncand = candidates_.size();
  const auto cost = [&](std::size_t blk) {
    if (block_cost_[blk] > 0.0) return block_cost_[blk];
    return 1e-9 *
           static_cast<double>(std::min(ncand, (blk + 1) * kBlock) - std::min(ncand, blk * kBlock));
  };
  double total = 0.0;
  for (std::size_t blk = 0; blk < nb; ++blk) total += cost(blk);
  double sum = 0.0;
  std::size_t t = 1;
  for (std::size_t blk = 0; blk < nb && t < nt; ++blk) {
    sum += cost(blk);
    while (t < nt && sum >= total * static_cast<double>(t) / static_cast<double>(nt))
      split[t++] = blk + 1;
  }
}

void World::split_bodies(int team_size) {
  // The cost of the bodies is taken as uniform within each thread's run, at the rate the run
  // took in the last step; the new runs cut that cost into equal parts (halfway, against
  // noise). Which thread accumulates a body changes no result.
  const std::size_t nt = static_cast<std::size_t>(team_size);
  if (nt < 2) return;
  double total = 0.0;
  for (std::size_t t = 0; t < nt; ++t) total += acc_cost_[t];
  if (!(total > 0.0)) return;
  split_old_.assign(body_split_.begin(), body_split_.end());
  double before = 0.0;  // cost of the runs before run t
  std::size_t t = 0;
  for (std::size_t k = 1; k < nt; ++k) {
    const double target = total * static_cast<double>(k) / static_cast<double>(nt);
    while (t < nt && before + acc_cost_[t] < target) before += acc_cost_[t++];
    const std::size_t b0 = split_old_[t], b1 = split_old_[std::min(t + 1, nt)];
    const double frac = acc_cost_[t] > 0.0 ? (target - before) / acc_cost_[t] : 0.0;
    const std::size_t cut = b0 + static_cast<std::size_t>(frac * static_cast<double>(b1 - b0));
    body_split_[k] = std::max(body_split_[k - 1], (cut + split_old_[k]) / 2);
  }
}

World::Staleness World::candidates_stale(int team_size) const {
  const double limit2 = 0.25 * skin_length_ * skin_length_;
  double worst = 0.0;
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (int t = 0; t < team_size; ++t) {  // max and min are exact: any order gives the same
    const Extent& e = extents_[static_cast<std::size_t>(t)];
    worst = std::max(worst, e.worst);
    lo = lo.cwiseMin(e.lo);
    hi = hi.cwiseMax(e.hi);
  }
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
    if (moved * moved > limit2) return Staleness::all;
  }
  if (worst <= limit2) return Staleness::fresh;
  return drift_active_ && drift_keeps_list(team_size) ? Staleness::fresh : Staleness::bodies;
}

bool World::clear_of_unlisted_walls(std::size_t s) const {
  const double r = sphere_radius_[s];
  const double tol = 1e-9 * skin_length_;
  for (std::size_t w = 0; w < walls_.size(); ++w) {
    if ((wall_listed_[s] >> w) & 1u) continue;
    const WallDef& def = walls_[w];
    if (def.kind == WallKind::mesh) return false;  // its distance is not worth it here
    const WallFrame& f = wall_frames_[w];
    const Vec3 local = f.rotation.transpose() * (sphere_pos_[s] - f.position);
    if (!(closest_on_analytic_wall(def, local).distance - r > tol)) return false;
  }
  return true;
}

bool World::drift_keeps_list(int team_size) const {
  // (3) The spheres that moved past their clearance: none touches a wall it is not listed
  // against, at the walls' frames of this step.
  for (int t = 0; t < team_size; ++t)
    for (const std::uint32_t s : wall_check_[static_cast<std::size_t>(t)])
      if (!clear_of_unlisted_walls(s)) return false;
  const double inf = std::numeric_limits<double>::infinity();
  static thread_local std::vector<CellBox> cells;  // the team's boxes, merged
  cells.assign(cell_count_, CellBox::empty());
  for (int t = 0; t < team_size; ++t) {  // min and max are exact: any order gives the same
    const std::vector<CellBox>& mine = cell_boxes_[static_cast<std::size_t>(t)];
    for (std::size_t c = 0; c < cell_count_; ++c) {
      cells[c].lo = cells[c].lo.cwiseMin(mine[c].lo);
      cells[c].hi = cells[c].hi.cwiseMax(mine[c].hi);
      cells[c].now_lo = cells[c].now_lo.cwiseMin(mine[c].now_lo);
      cells[c].now_hi = cells[c].now_hi.cwiseMax(mine[c].now_hi);
    }
  }
  // An unlisted pair was at least r_a + r_b + skin apart at the list, so it touches now only
  // if their displacements differ by more than the skin. (1) Pairs in the same or
  // neighbouring cells (the 26 around): the box of the displacements of both cells bounds the
  // difference.
  const double skin2 = skin_length_ * skin_length_;
  const std::size_t nx = cell_dims_[0], ny = cell_dims_[1], nz = cell_dims_[2];
  for (std::size_t iz = 0; iz < nz; ++iz)
    for (std::size_t iy = 0; iy < ny; ++iy)
      for (std::size_t ix = 0; ix < nx; ++ix) {
        const CellBox& a = cells[cell_index(ix, iy, iz)];
        if (!(a.now_lo.x() <= a.now_hi.x())) continue;  // empty
        if (!((a.hi - a.lo).squaredNorm() < skin2)) return false;
        // The 13 neighbours after it in (z, y, x) order: each neighbouring pair once.
        for (int dz = 0; dz <= 1; ++dz)
          for (int dy = dz == 0 ? 0 : -1; dy <= 1; ++dy)
            for (int dx = dz == 0 && dy == 0 ? 1 : -1; dx <= 1; ++dx) {
              const std::size_t jx = ix + static_cast<std::size_t>(dx);
              const std::size_t jy = iy + static_cast<std::size_t>(dy);
              const std::size_t jz = iz + static_cast<std::size_t>(dz);
              if (jx >= nx || jy >= ny || jz >= nz) continue;  // wraps below 0 too
              const CellBox& b = cells[cell_index(jx, jy, jz)];
              if (!(b.now_lo.x() <= b.now_hi.x())) continue;
              const Vec3 lo = a.lo.cwiseMin(b.lo), hi = a.hi.cwiseMax(b.hi);
              if (!((hi - lo).squaredNorm() < skin2)) return false;
            }
      }
  // (2) Pairs two or more cells apart along some axis: they cannot touch while, along that
  // axis, the spheres of every layer of cells lie a diameter beyond those of the layers two
  // or more before it.
  const double tol = 1e-9 * skin_length_;
  static thread_local std::vector<double> lo, hi;
  for (int axis = 0; axis < 3; ++axis) {
    const std::size_t n = cell_dims_[static_cast<std::size_t>(axis)];
    if (n < 3) continue;
    lo.assign(n, inf);
    hi.assign(n, -inf);
    for (std::size_t c = 0; c < cell_count_; ++c) {
      const std::size_t k = axis == 0 ? c % nx : axis == 1 ? c / nx % ny : c / (nx * ny);
      lo[k] = std::min(lo[k], cells[c].now_lo[axis]);
      hi[k] = std::max(hi[k], cells[c].now_hi[axis]);
    }
    double below = -inf;  // the farthest sphere of the layers k <= m - 2
    for (std::size_t m = 2; m < n; ++m) {
      below = std::max(below, hi[m - 2]);
      if (lo[m] <= hi[m] && !(below < lo[m] - drift_reach_ - tol)) return false;
    }
  }
  return true;
}

void World::prepare_drift() {
  drift_ready_ = false;
  const std::size_t ns = sphere_pos_.size(), nw = walls_.size();
  if (!config_.drift_staleness || !candidates_valid_ || nw > 32) return;
  const bool whole = !partial_ || sphere_cell_.size() != ns;
  const double inf = std::numeric_limits<double>::infinity();
  if (whole) {
    sphere_cell_.assign(ns, 0);
    wall_safe2_.assign(ns, 0.0);
    wall_listed_.assign(ns, 0);
    Vec3 lo = Vec3::Constant(inf), hi = -lo;
    double r_max = 0.0;
    for (std::size_t s = 0; s < ns; ++s) {
      lo = lo.cwiseMin(build_sphere_pos_[s]);
      hi = hi.cwiseMax(build_sphere_pos_[s]);
      r_max = std::max(r_max, sphere_radius_[s]);
    }
    if (ns == 0) lo = hi = Vec3::Zero();
    // Cells a diameter and two skins high, so that most pairs that can touch are in
    // neighbouring ones, and at least that wide; at most one layer per 16 spheres and one cell
    // per 32 (or 8 layers and 64 cells), so that the check stays cheap.
    drift_reach_ = 2.0 * r_max;
    cell_origin_ = lo;
    const double c = drift_reach_ + 2.0 * skin_length_;
    const auto layers = [&](double span, std::size_t cap) {
      const double k = span / c;
      return k + 1.0 < static_cast<double>(cap) ? static_cast<std::size_t>(k) + 1 : cap;
    };
    const std::size_t nz = layers(hi.z() - lo.z(), std::max<std::size_t>(8, ns / 16));
    const std::size_t per_layer = std::max<std::size_t>(1, std::max<std::size_t>(64, ns / 32) / nz);
    const std::size_t side = std::max<std::size_t>(
        1, static_cast<std::size_t>(std::sqrt(static_cast<double>(per_layer))));
    cell_dims_ = {layers(hi.x() - lo.x(), side), layers(hi.y() - lo.y(), side), nz};
    for (int a = 0; a < 3; ++a) {
      const std::size_t n = cell_dims_[static_cast<std::size_t>(a)];
      const double span = hi[a] - lo[a];
      // n layers of c cover the span, or n - 1 wider ones reach its far end.
      cell_size_[a] = n < 2                                     ? inf
                      : span / c + 1.0 < static_cast<double>(n) ? c
                                                                : span / static_cast<double>(n - 1);
    }
    cell_count_ = cell_dims_[0] * cell_dims_[1] * cell_dims_[2];
  }
  const auto cell_of = [&](const Vec3& p) {
    std::size_t index[3];
    for (int a = 0; a < 3; ++a) {
      const std::size_t n = cell_dims_[static_cast<std::size_t>(a)];
      // A refreshed sphere may lie outside: any cell would do, the nearest is best.
      const double k = std::floor((p[a] - cell_origin_[a]) / cell_size_[a]);
      index[a] = !(k > 0.0) ? 0 : static_cast<std::size_t>(std::min(k, static_cast<double>(n - 1)));
    }
    return static_cast<std::uint32_t>(cell_index(index[0], index[1], index[2]));
  };
  // The clearance of each sphere from the walls it is not listed against, at the list: no
  // sphere that has moved less than that (less half the skin a moving wall may have moved)
  // touches one. A mesh counts from its bounding box. Half the skin is always safe.
  bool moving = false;
  for (const WallDef& def : walls_) moving = moving || !def.motion.empty();
  const double slack = (moving ? 0.5 : 0.0) * skin_length_ + 1e-9 * skin_length_;
  const double limit2 = 0.25 * skin_length_ * skin_length_;
  std::vector<Eigen::Matrix3d> to_local(nw);
  std::vector<Vec3> mesh_lo(nw, Vec3::Constant(inf)), mesh_hi(nw, Vec3::Constant(-inf));
  for (std::size_t w = 0; w < nw; ++w) {
    to_local[w] = build_wall_pose_[w].orientation.toRotationMatrix().transpose();
    for (const Vec3& v : walls_[w].vertices) {
      mesh_lo[w] = mesh_lo[w].cwiseMin(v);
      mesh_hi[w] = mesh_hi[w].cwiseMax(v);
    }
  }
  // Every body at a whole rebuild, the refreshed ones at a partial one: their spheres' cells,
  // the walls they are listed against (their wall candidates are theirs as body a) and
  // clearances. A body that neither forces nor moves has no contact physics with a wall: as
  // if listed against every one.
  const auto prepare_body = [&](std::size_t b) {
    const std::size_t s0 = sphere_begin_[b], s1 = sphere_begin_[b + 1];
    for (std::size_t s = s0; s < s1; ++s) {
      sphere_cell_[s] = cell_of(build_sphere_pos_[s]);
      wall_listed_[s] = is_free(b) ? 0u : ~0u;
    }
    for (std::size_t k = cand_a_begin_[b]; k < cand_a_begin_[b + 1]; ++k) {
      const Candidate& c = candidates_[k];
      if (c.key.is_wall()) wall_listed_[c.sphere_a] |= 1u << c.key.wall();
    }
    for (std::size_t s = s0; s < s1; ++s) {
      double clear = inf;
      for (std::size_t w = 0; w < nw; ++w) {
        if ((wall_listed_[s] >> w) & 1u) continue;
        const Vec3 local = to_local[w] * (build_sphere_pos_[s] - build_wall_pose_[w].position);
        const double d = walls_[w].kind == WallKind::mesh
                             ? (local - local.cwiseMax(mesh_lo[w]).cwiseMin(mesh_hi[w])).norm()
                             : closest_on_analytic_wall(walls_[w], local).distance;
        clear = std::min(clear, d - sphere_radius_[s]);
      }
      const double safe = clear - slack;
      wall_safe2_[s] = std::max(limit2, safe > 0.0 ? safe * safe : 0.0);
    }
  };
  if (whole) {
    for (std::size_t b = 0; b < x_.size(); ++b) prepare_body(b);
  } else {
    for (const std::uint32_t b : refresh_bodies_) prepare_body(b);
  }
  drift_ready_ = true;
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
  return c;
}

void World::narrowphase_range(std::size_t begin, std::size_t end, std::vector<RawContact>& out,
                              std::vector<SurfacePoint>& mesh_points) {
  for (std::size_t ci = begin; ci < end; ++ci) {
    cand_first_[ci] = static_cast<std::uint32_t>(out.size());  // within the block for now
    narrow_candidate(ci, out, mesh_points);
  }
}

void World::narrow_candidate(std::size_t ci, std::vector<RawContact>& out,
                             std::vector<SurfacePoint>& mesh_points) const {
  const Candidate& cd = candidates_[ci];
  if (!cd.key.is_wall()) {
    const std::size_t sa = cd.sphere_a, sb = cd.other;
    const Vec3 d = sphere_pos_[sb] - sphere_pos_[sa];
    const double ra = sphere_radius_[sa], rb = sphere_radius_[sb];
    const double rs = ra + rb;
    const double dist2 = d.squaredNorm();
    if (dist2 >= rs * rs) return;
    const double dist = std::sqrt(dist2);
    if (dist == 0.0) return;  // coincident centres: no defined normal
    RawContact c;
    c.key = cd.key;
    c.normal = d / dist;
    c.overlap = rs - dist;
    c.point = sphere_pos_[sa] + (ra - 0.5 * c.overlap) * c.normal;
    c.radius_eff = cd.radius_eff;
    c.mass_eff = cd.mass_eff;
    out.push_back(c);
    return;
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
    return;
  }
  const SurfacePoint sp = closest_on_analytic_wall(def, local);
  if (sp.distance < r) {
    out.push_back(wall_contact(s, w, sp, 0));
    out.back().radius_eff = cd.radius_eff;
    out.back().mass_eff = cd.mass_eff;
  }
}

law::ContactResult World::evaluate(const RawContact& c, law::ContactHistory& h) const {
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
  return law::evaluate_contact(law, g, h);
}

void World::contact_block(std::size_t blk, const std::vector<RawContact>& raw, bool direct) {
  std::vector<law::EnergyStep>& ended = block_ended_[blk];
  std::vector<std::uint32_t>& freed = block_freed_[blk];
  std::vector<Born>& born = block_born_[blk];
  ended.clear();
  freed.clear();
  born.clear();
  const std::size_t ncand = candidates_.size();
  const std::size_t c0 = std::min(ncand, blk * kBlock), c1 = std::min(ncand, (blk + 1) * kBlock);
  const std::uint32_t off = block_offset_[blk];
  for (std::size_t ci = c0; ci < c1; ++ci) cand_first_[ci] += off;
  // The block owns the keys from its first candidate's up to the next block's first candidate's
  // (the first block from the lowest key, the last to the highest): every contact it found, and
  // every contact of the last step in that range, which has ended unless it is found again.
  const auto key_less = [](const ContactKey& x, const ContactKey& y) { return x < y; };
  const std::size_t j0 =
      blk == 0 ? 0
               : static_cast<std::size_t>(std::lower_bound(active_keys_.begin(), active_keys_.end(),
                                                           candidates_[c0].key, key_less) -
                                          active_keys_.begin());
  const std::size_t j1 =
      c1 >= ncand
          ? active_keys_.size()
          : static_cast<std::size_t>(std::lower_bound(active_keys_.begin() + j0, active_keys_.end(),
                                                      candidates_[c1].key, key_less) -
                                     active_keys_.begin());
  const auto finish = [&](std::size_t j) {
    // A contact of the last step not in contact now has ended: close its books.
    const ContactKey& key = active_keys_[j];
    const law::ContactHistory& h = hist_pool_[active_slot_[j]];
    const int tb = key.is_wall() ? walls_[key.wall()].type : type_[key.body_b];
    // The step that ended it moved the bodies by their current (half-step) velocities.
    law::ContactGeometry last;
    const Vec3 va = v_[key.body_a] + w_[key.body_a].cross(h.last_point - x_[key.body_a]);
    last.velocity = va - point_velocity_b(key, h.last_point);
    last.omega_i = w_[key.body_a];
    if (!key.is_wall()) last.omega_j = w_[key.body_b];
    last.dt = config_.dt;
    ended.push_back(law::finish_contact(laws_[pair_index(type_[key.body_a], tb)], h, &last));
    freed.push_back(active_slot_[j]);
  };
  const bool record = config_.record_contacts;
  std::size_t j = j0;
  for (std::size_t k = 0; k < raw.size(); ++k) {
    const RawContact& c = raw[k];
    const std::size_t i = off + k;
    while (j < j1 && active_keys_[j] < c.key) finish(j++);
    law::ContactResult r;
    if (j < j1 && active_keys_[j] == c.key) {  // a contact that persists: history in place
      const std::uint32_t slot = active_slot_[j++];
      law::ContactHistory& h = hist_pool_[slot];
      r = evaluate(c, h);
      h.last_point = c.point;
      next_slot_[i] = slot;
    } else {  // a new contact: its history gets a slot after the loop, on one thread
      born.push_back({static_cast<std::uint32_t>(i), law::ContactHistory{}});
      law::ContactHistory& h = born.back().history;
      r = evaluate(c, h);
      h.last_point = c.point;
    }
    next_keys_[i] = c.key;
    if (!direct) {  // one thread reads them from the history (h.force_prev ...) instead
      ContactForce& out = forces_[i];
      out.force = r.force;
      out.point = c.point;
      out.torque_i = r.torque_i;
      out.torque_j = r.torque_j;
    }
    overlaps_[i] = c.overlap;
    if (record) {  // the rest of the record is in the history, forces_ and the narrowphase
      normal_forces_[i] = r.normal_force;
      sliding_[i] = r.sliding ? 1 : 0;
    }
    // Work by walls and prescribed bodies: the power they deliver is (force on the other
    // body) . (their material velocity at the contact); here with half-step velocities.
    const std::size_t a = c.key.body_a;
    double boundary_work = 0.0;
    if (c.key.is_wall() || !is_free(c.key.body_b)) {
      boundary_work += r.force.dot(point_velocity_b(c.key, c.point)) * config_.dt;
    }
    if (!is_free(a)) {
      const Vec3 va = v_[a] + w_[a].cross(c.point - x_[a]);
      boundary_work -= r.force.dot(va) * config_.dt;
    }
    if (direct) {  // the sums of the tally pass below (advance), in the same order
      tally_.add(r.energy);
      step_stored_[0] += r.stored_normal;
      step_stored_[1] += r.stored_tangential;
      step_stored_[2] += r.stored_rolling;
      if (boundary_work != 0.0) tally_.boundary_work += boundary_work;
      continue;
    }
    ContactEnergy& e = energies_[i];
    e.step = r.energy;
    e.stored_normal = r.stored_normal;
    e.stored_tangential = r.stored_tangential;
    e.stored_rolling = r.stored_rolling;
    e.boundary_work = boundary_work;
  }
  while (j < j1) finish(j++);
}

void World::size_contact_arrays(std::size_t n, bool direct) {
  next_slot_.resize(n);
  next_keys_.resize(n);
  forces_.resize(direct ? 0 : n);
  overlaps_.resize(n);
  normal_forces_.resize(config_.record_contacts ? n : 0);
  sliding_.resize(config_.record_contacts ? n : 0);
}

const std::vector<ContactRecord>& World::contacts() const {
  if (config_.mode == ContactMode::bullet || !records_stale_) return records_;
  records_.clear();
  records_stale_ = false;
  if (!config_.record_contacts || contact_count_ == 0) return records_;
  // The narrowphase again, on the positions it ran on (they have not moved since): the same
  // contacts in the same order, their point, normal and overlap to the same bits.
  records_.reserve(contact_count_);
  std::vector<RawContact> raw;
  std::vector<SurfacePoint> mesh_points;
  for (std::size_t ci = 0; ci < candidates_.size(); ++ci) {
    raw.clear();
    narrow_candidate(ci, raw, mesh_points);
    for (const RawContact& c : raw) {
      const std::size_t i = records_.size();
      if (i >= contact_count_ || !(c.key == active_keys_[i]))
        throw std::logic_error("World::contacts: the narrowphase did not find the step's contacts");
      ContactRecord rec;
      rec.key = c.key;
      const law::ContactHistory& h = hist_pool_[active_slot_[i]];
      const Applied a = applied(i, active_slot_, forces_in_history_);
      rec.point = a.point;
      rec.normal = c.normal;
      rec.overlap = c.overlap;
      rec.force = a.force;
      rec.normal_force = normal_forces_[i];
      rec.branch = h.branch;
      rec.sliding = sliding_[i] != 0;
      records_.push_back(rec);
    }
  }
  if (records_.size() != contact_count_)
    throw std::logic_error("World::contacts: the narrowphase did not find the step's contacts");
  return records_;
}

void World::advance(bool integrate) {
  const double h = config_.dt;
  const std::size_t nbody = x_.size();
  // A team for a world big enough to share; the results are the same either way.
  const bool team = threads_ > 1 && nbody >= 128;
  const int team_max = team ? threads_ : 1;
  update_wall_frames();
  extents_.resize(static_cast<std::size_t>(team_max));
  moved_by_thread_.resize(static_cast<std::size_t>(team_max));
  cell_boxes_.resize(static_cast<std::size_t>(team_max));
  wall_check_.resize(static_cast<std::size_t>(team_max));
  // A body is refreshed by a partial rebuild once it has moved a quarter of the skin.
  const double refresh2 = 0.0625 * skin_length_ * skin_length_;
  const double t_mid = std::max(0.0, time_ - 0.5 * h);
  const bool list_valid = candidates_valid_;
  // The drift criterion's boxes are gathered only once the fastest sphere is near half the
  // skin (0.4 of it at the last step), and only while an eighth of the bodies or more have
  // moved a quarter of it: until then the list is fresh by the fastest sphere, or the few
  // bodies that moved are cheaply asked for alone (a partial rebuild), and a step that passes
  // half the skin without the boxes asks Bullet again, as without the criterion.
  const bool drift = list_valid && drift_ready_ &&
                     last_worst_ > 0.16 * skin_length_ * skin_length_ && last_moved_ * 8 >= nbody;
  drift_active_ = drift;
  const std::int64_t rebuilds_before = rebuilds_;
  std::size_t nc = 0;
  const std::ptrdiff_t nbs = static_cast<std::ptrdiff_t>(nbody);
  const bool prof = config_.profile_stages;
  if (prof && profile_.seconds.size() < static_cast<std::size_t>(team_max)) {
    profile_.seconds.resize(static_cast<std::size_t>(team_max), {});
    profile_.cpu_seconds.resize(static_cast<std::size_t>(team_max), 0.0);
    profile_.cpu.resize(static_cast<std::size_t>(team_max), {});
  }
  if (body_split_.size() != static_cast<std::size_t>(team_max) + 1) {
    body_split_.resize(static_cast<std::size_t>(team_max) + 1);
    for (std::size_t t = 0; t <= static_cast<std::size_t>(team_max); ++t)
      body_split_[t] = nbody * t / static_cast<std::size_t>(team_max);
    acc_cost_.assign(static_cast<std::size_t>(team_max), 0.0);
  }
  const Clock::time_point launch = prof ? Clock::now() : Clock::time_point{};
  Clock::time_point master_end{};
#ifdef SEEDSIM_OPENMP
#pragma omp parallel num_threads(team_max) if (team)
#endif
  {
#ifdef SEEDSIM_OPENMP
    const int tid = omp_get_thread_num();
    const int team_size = omp_get_num_threads();
#else
    const int tid = 0;
    const int team_size = 1;
#endif
    Laps laps;
    double cpu0 = 0.0;
    if (prof) {
      cpu0 = thread_cpu_seconds();
      laps.row = &profile_.seconds[static_cast<std::size_t>(tid)];
      laps.cpu_row = &profile_.cpu[static_cast<std::size_t>(tid)];
      laps.last = launch;
      laps.last_cpu = cpu0;
      laps.lap(StageProfile::start);
    }
    // 0. motion, sphere placement, forces reset; this thread's displacement and extent.
    Extent ext;
    ext.lo = Vec3::Constant(std::numeric_limits<double>::infinity());
    ext.hi = -ext.lo;
    std::vector<std::uint32_t>& moved = moved_by_thread_[static_cast<std::size_t>(tid)];
    moved.clear();
    std::vector<CellBox>& boxes = cell_boxes_[static_cast<std::size_t>(tid)];
    std::vector<std::uint32_t>& wall_check = wall_check_[static_cast<std::size_t>(tid)];
    if (drift) {
      boxes.assign(cell_count_, CellBox::empty());
      wall_check.clear();
    }
#ifdef SEEDSIM_OPENMP
#pragma omp for schedule(static) nowait
#endif
    for (std::ptrdiff_t bi = 0; bi < nbs; ++bi) {
      const std::size_t b = static_cast<std::size_t>(bi);
      move_body(b, h, integrate, t_mid);
      place_spheres(b);
      f_[b] = is_free(b) ? Vec3(mass_[b] * config_.gravity) : Vec3::Zero();
      t_[b].setZero();
      double body_worst = 0.0;
      for (std::size_t s = sphere_begin_[b]; s < sphere_begin_[b + 1]; ++s) {
        const Vec3& p = sphere_pos_[s];
        if (list_valid) {
          const Vec3 d = p - build_sphere_pos_[s];
          const double d2 = d.squaredNorm();
          body_worst = std::max(body_worst, d2);
          if (drift) {
            CellBox& box = boxes[sphere_cell_[s]];
            box.lo = box.lo.cwiseMin(d);
            box.hi = box.hi.cwiseMax(d);
            box.now_lo = box.now_lo.cwiseMin(p);
            box.now_hi = box.now_hi.cwiseMax(p);
            if (d2 > wall_safe2_[s]) wall_check.push_back(static_cast<std::uint32_t>(s));
          }
        }
        ext.lo = ext.lo.cwiseMin(p);
        ext.hi = ext.hi.cwiseMax(p);
      }
      ext.worst = std::max(ext.worst, body_worst);
      if (body_worst > refresh2) moved.push_back(static_cast<std::uint32_t>(b));
    }
    extents_[static_cast<std::size_t>(tid)] = ext;
    laps.lap(StageProfile::motion);
#ifdef SEEDSIM_OPENMP
#pragma omp barrier
#endif
    laps.lap(StageProfile::motion_wait);
    // 1. Every thread reaches the same verdict from the same extents. Bullet's tree is
    // updated on one thread, its search is shared out in parts, the reports merged on one.
    const Staleness why = list_valid ? candidates_stale(team_size) : Staleness::all;
    if (why != Staleness::fresh) {
#ifdef SEEDSIM_OPENMP
#pragma omp single nowait
#endif
      {
        detect_parts_ = begin_rebuild(team_size, why);
        laps.lap(StageProfile::rebuild);
      }
#ifdef SEEDSIM_OPENMP
#pragma omp barrier
#endif
      laps.lap(StageProfile::rebuild_wait);
      const std::ptrdiff_t parts = static_cast<std::ptrdiff_t>(detect_parts_);
#ifdef SEEDSIM_OPENMP
#pragma omp for schedule(dynamic, 1) nowait
#endif
      for (std::ptrdiff_t k = 0; k < parts; ++k)
        bullet_->detect_part(static_cast<std::size_t>(k), tid);
      laps.lap(StageProfile::rebuild);
#ifdef SEEDSIM_OPENMP
#pragma omp barrier
#endif
      laps.lap(StageProfile::rebuild_wait);
#ifdef SEEDSIM_OPENMP
#pragma omp single nowait
#endif
      {
        finish_rebuild();
        laps.lap(StageProfile::rebuild);
      }
#ifdef SEEDSIM_OPENMP
#pragma omp barrier
#endif
      laps.lap(StageProfile::rebuild_wait);
    }
    const std::size_t tid_u = static_cast<std::size_t>(tid);
    static thread_local std::vector<std::size_t> split;
    std::vector<SurfacePoint> mesh_points;
    const bool direct = team_size == 1;
    if (direct) {
      // 2.-3. for one thread, per block: its narrowphase, then at once its merge and laws,
      // while its contacts are still in the cache. The blocks run in key order, so each
      // block's first contact index is the count so far, and the energies go straight into
      // the tallies in the order of the tally pass below: one block's contacts are kept
      // (raw_scratch_), not the whole step's, and no energy record per contact.
      const std::size_t ncand = candidates_.size(), nb = block_raw_.size();
      step_stored_[0] = step_stored_[1] = step_stored_[2] = 0.0;
      std::uint32_t off = 0;
      double narrow_seconds = 0.0;
      for (std::size_t blk = 0; blk < nb; ++blk) {
        const Clock::time_point t0 = prof ? Clock::now() : Clock::time_point{};
        raw_scratch_.clear();
        narrowphase_range(std::min(ncand, blk * kBlock), std::min(ncand, (blk + 1) * kBlock),
                          raw_scratch_, mesh_points);
        if (prof) narrow_seconds += std::chrono::duration<double>(Clock::now() - t0).count();
        block_offset_[blk] = off;
        off += static_cast<std::uint32_t>(raw_scratch_.size());
        if (next_keys_.size() < off || overlaps_.size() < off) size_contact_arrays(off, true);
        contact_block(blk, raw_scratch_, true);
      }
      block_offset_[nb] = off;
      nc = off;
      cand_first_[ncand] = off;
      size_contact_arrays(nc, true);
      laps.lap_split(StageProfile::laws, StageProfile::narrowphase, narrow_seconds);
    } else {
      // 2. narrowphase, fixed blocks of candidates. The blocks are handed out in contiguous
      // runs of equal cost, as the narrowphase and the laws of each block took in the last
      // step (every thread finds the same runs from the same costs). Which thread does a block
      // changes no result. Handed out by candidate counts, the thread with the bottom of a
      // settling bed did twice the other's work: per contact, the cost differs with its kind
      // and age (new and ended contacts, sliding, walls), not only with the number of contacts.
      block_split(team_size, split);
      for (std::size_t blk = split[tid_u]; blk < split[tid_u + 1]; ++blk) {
        const Clock::time_point t0 = Clock::now();
        const std::size_t ncand = candidates_.size();
        block_raw_[blk].clear();
        narrowphase_range(std::min(ncand, blk * kBlock), std::min(ncand, (blk + 1) * kBlock),
                          block_raw_[blk], mesh_points);
        block_cost_next_[blk] = std::chrono::duration<double>(Clock::now() - t0).count();
      }
      laps.lap(StageProfile::narrowphase);
#ifdef SEEDSIM_OPENMP
#pragma omp barrier
#endif
      laps.lap(StageProfile::narrowphase_wait);
#ifdef SEEDSIM_OPENMP
#pragma omp single nowait
#endif
      {
        block_offset_[0] = 0;
        for (std::size_t blk = 0; blk < block_raw_.size(); ++blk)
          block_offset_[blk + 1] =
              block_offset_[blk] + static_cast<std::uint32_t>(block_raw_[blk].size());
        nc = block_offset_[block_raw_.size()];
        cand_first_[candidates_.size()] = static_cast<std::uint32_t>(nc);
        size_contact_arrays(nc, false);
        energies_.resize(nc);
        laps.lap(StageProfile::offsets);
      }
#ifdef SEEDSIM_OPENMP
#pragma omp barrier
#endif
      laps.lap(StageProfile::offsets_wait);
      // 3. merge and laws per block, this thread's run of blocks
      for (std::size_t blk = split[tid_u]; blk < split[tid_u + 1]; ++blk) {
        const Clock::time_point t0 = Clock::now();
        contact_block(blk, block_raw_[blk], false);
        block_cost_next_[blk] += std::chrono::duration<double>(Clock::now() - t0).count();
      }
      laps.lap(StageProfile::laws);
#ifdef SEEDSIM_OPENMP
#pragma omp barrier
#endif
      laps.lap(StageProfile::laws_wait);
    }
    // 4. the tallies in block order (one thread), and each body's forces in key order
#ifdef SEEDSIM_OPENMP
#pragma omp single nowait
#endif
    {
      double stored_n = step_stored_[0], stored_t = step_stored_[1], stored_r = step_stored_[2];
      for (std::size_t i = 0; i < (direct ? 0 : nc); ++i) {
        const ContactEnergy& e = energies_[i];
        tally_.add(e.step);
        stored_n += e.stored_normal;
        stored_t += e.stored_tangential;
        stored_r += e.stored_rolling;
        if (e.boundary_work != 0.0) tally_.boundary_work += e.boundary_work;
      }
      tally_.stored_normal = stored_n;
      tally_.stored_tangential = stored_t;
      tally_.stored_rolling = stored_r;
      // History slots: those of the ended contacts are freed, the new contacts take them
      // (any slot serves: a slot only says where a history lives, not what it holds).
      for (const std::vector<std::uint32_t>& freed : block_freed_)
        free_slots_.insert(free_slots_.end(), freed.begin(), freed.end());
      forces_in_history_ = direct;
      for (std::vector<Born>& born : block_born_) {
        born_since_order_ += born.size();
        for (Born& n : born) {
          std::uint32_t slot;
          if (!free_slots_.empty()) {
            slot = free_slots_.back();
            free_slots_.pop_back();
            hist_pool_[slot] = n.history;
          } else {
            slot = static_cast<std::uint32_t>(hist_pool_.size());
            hist_pool_.push_back(n.history);
          }
          next_slot_[n.contact] = slot;
        }
      }
      for (const std::vector<law::EnergyStep>& ended : block_ended_) {
        for (const law::EnergyStep& e : ended) {
          tally_.hysteresis += e.hysteresis;
          tally_.sliding += e.sliding;
          tally_.rolling += e.rolling;
          tally_.numerical += e.numerical;
        }
      }
      laps.lap(StageProfile::tallies);
    }
    // Bodies in runs of equal cost (body_split_, from the last step's times): split by bodies,
    // the thread with the bed's bottom and its contacts had 1.7 times the other's work.
    const Clock::time_point acc_start = Clock::now();
    for (std::size_t b = body_split_[tid_u]; b < body_split_[tid_u + 1]; ++b) {
      // A body's contributions arrive in the order of the sorted contacts that involve it:
      // first those where it is body b (their body a is lower, so they sort first), then its
      // own run as body a; the same order as one pass over the contacts would take.
      Vec3 f = f_[b], t = t_[b];
      for (std::uint32_t k = cand_b_begin_[b]; k < cand_b_begin_[b + 1]; ++k) {
        const std::uint32_t ci = cand_b_list_[k];
        const std::uint32_t i = cand_first_[ci];
        if (cand_first_[ci + 1] == i) continue;  // not in contact
        const Applied r = applied(i, next_slot_, direct);
        f -= r.force;
        t += (r.point - x_[b]).cross(-r.force) + r.torque_j;
      }
      const std::uint32_t i0 = cand_first_[cand_a_begin_[b]],
                          i1 = cand_first_[cand_a_begin_[b + 1]];
      for (std::uint32_t i = i0; i < i1; ++i) {
        const Applied r = applied(i, next_slot_, direct);
        f += r.force;
        t += (r.point - x_[b]).cross(r.force) + r.torque_i;
      }
      f_[b] = f;
      t_[b] = t;
      if (integrate && is_free(b)) {  // the closing half-kick
        v_[b] += (0.5 * h / mass_[b]) * f;
        L_[b] += 0.5 * h * t;
        w_[b] =
            isotropic_[b] ? Vec3(L_[b] / inertia_[b].x()) : omega_from_momentum(b, q_[b], L_[b]);
      }
    }
    acc_cost_[tid_u] = std::chrono::duration<double>(Clock::now() - acc_start).count();
    laps.lap(StageProfile::accumulate);
    if (prof) {
      profile_.cpu_seconds[static_cast<std::size_t>(tid)] += thread_cpu_seconds() - cpu0;
      if (tid == 0) master_end = laps.last;
    }
  }
  if (prof) {
    profile_.seconds[0][StageProfile::join] +=
        std::chrono::duration<double>(Clock::now() - master_end).count();
    ++profile_.steps;
  }
  contact_count_ = nc;
  records_stale_ = true;
  last_worst_ = 0.0;  // since the list the step ends with was built
  last_moved_ = 0;
  if (rebuilds_ == rebuilds_before)
    for (int t = 0; t < team_max; ++t) {
      last_worst_ = std::max(last_worst_, extents_[static_cast<std::size_t>(t)].worst);
      last_moved_ += moved_by_thread_[static_cast<std::size_t>(t)].size();
    }
  block_cost_.swap(block_cost_next_);
  split_bodies(team_max);
  active_keys_.swap(next_keys_);
  active_slot_.swap(next_slot_);
}

}  // namespace seedsim
