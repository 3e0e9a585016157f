#pragma once
// The DEM world: bodies (spheres and sphere clumps), walls, the contact table and the
// integrator. Bullet finds which child spheres are near each other and near walls
// (callbacks/bullet_glue.h); our laws (callbacks/laws) compute every force. In
// ContactMode::bullet the same bodies are handed to Bullet's own rigid-body solver instead,
// with restitution, friction and rolling friction mapped from the same interaction table, so a
// scenario can show what Bullet's impulses get wrong.
//
// Integration: velocity Verlet for translation; for rotation the angular momentum L is kicked
// by the torque and the orientation is advanced by a midpoint rotation with
// omega = R I_body^-1 R^T L, so the full inertia tensor and the gyroscopic term of a clump are
// exact in the equations and second order in time. Forces at step n+1 use the positions of
// n+1 and the half-step velocities (as LIGGGHTS does).
//
// Determinism: contacts are sorted by key before forces are accumulated, so the result does
// not depend on the order in which Bullet reports pairs.
#include <array>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "bullet_glue.h"
#include "engine/motion.h"
#include "engine/stability.h"
#include "engine/walls.h"
#include "laws/contact_law.h"

namespace seedsim {

enum class ContactMode { dem, bullet };
const char* to_string(ContactMode m);

enum class BodyMotion { free, fixed, prescribed };

struct SphereChild {
  Vec3 offset{0, 0, 0};  ///< centre in the body frame (unit: m)
  double radius = 0.0;   ///< (unit: m)
};

struct BodyDef {
  std::vector<SphereChild> spheres;
  double mass = 0.0;  ///< (unit: kg)
  /// Inertia tensor about the centre of mass in the body frame (unit: kg m^2), as the caller
  /// computed it (from the mesh for a clump). It need not be diagonal: the world diagonalises
  /// it and turns the body frame onto the principal axes. Never Bullet's box estimate.
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
  int type = 0;
  Vec3 position{0, 0, 0};  ///< centre of mass (unit: m)
  Quat orientation = Quat::Identity();
  Vec3 velocity{0, 0, 0};          ///< (unit: m/s)
  Vec3 angular_velocity{0, 0, 0};  ///< world frame (unit: rad/s)
  BodyMotion motion = BodyMotion::free;
  Motion prescribed;  ///< for BodyMotion::prescribed
};

/// A solid sphere body of this radius, density and material type.
BodyDef sphere_body(double radius, double density, int type, const Vec3& position);

struct WorldConfig {
  double dt = 0.0;            ///< 0: use default_dt_fraction of the Rayleigh step (s)
  Vec3 gravity{0, 0, -9.81};  ///< (unit: m/s^2)
  ContactMode mode = ContactMode::dem;
  double default_dt_fraction = 0.2;  ///< EDEM's recommendation for dense packings
  /// Refuse larger steps (EDEM's upper "normal" bound). ContactMode::dem only: it bounds the
  /// stability of our elastic laws, and Bullet's contacts have no stiffness.
  double max_dt_fraction = 0.4;
  /// ContactMode::bullet: the step is bounded by travel instead. After every step, no body
  /// point (|v| + |omega| * bounding radius) may have moved more than this fraction of the
  /// smallest sphere radius (-). Bullet's discrete contacts see an overlap only once it exists,
  /// so a body that travels a large part of a radius per step penetrates that deep before the
  /// solver answers, and one that travels a diameter passes through; Bullet itself suggests
  /// continuous collision detection from a travel of one radius per step. 0.25 keeps 4x below.
  double bullet_max_travel_fraction = 0.25;
  /// The name the caller's users know the step by (a config key), put in the travel error.
  std::string dt_parameter = "dt";
  bool allow_unsafe_dt = false;  ///< explicit override; prints a warning to stderr
  /// Broadphase padding as a fraction of the smallest sphere radius. Bullet's defaults
  /// (gDbvtMargin 0.05 m, gContactBreakingThreshold 0.02 m) are set for metre-sized bodies
  /// and make every millimetre sphere a candidate of every other.
  double broadphase_padding = 0.05;
  /// A whole list rebuild refits Bullet's AABB tree (the leaves' volumes set, the internal
  /// nodes' merged again, the topology kept, built anew top-down once the walk's cost has
  /// doubled) instead of removing and inserting each leaf that moved. The same candidates
  /// either way; false: the leaves moved one by one, as btDbvtBroadphase moves them.
  bool tree_refit = true;
  /// Keep what World::contacts() needs (each contact's normal force and sliding flag) for
  /// output and tests; the records themselves are built only when asked for.
  bool record_contacts = true;
  /// Neighbour-list skin as a fraction of the smallest sphere radius. > 0: Bullet is asked
  /// for candidate child-sphere pairs within the skin only when some sphere (or moving wall)
  /// has moved half the skin since the last list; the exact overlaps of the listed pairs are
  /// computed every step. 0: Bullet's broadphase and the near callback run every step (the
  /// per-step path; the same contacts and forces, for comparison and benchmarks).
  double skin = 0.4;
  /// With a skin: when only some bodies have moved far enough to make the list stale, ask
  /// Bullet again for those bodies alone (each body's list is checked against its own last
  /// position, and the pairs of the bodies that did not move are kept) instead of for every
  /// body. A body is refreshed once it has moved a quarter of the skin, so that the next
  /// refresh is not due at once; more than a quarter of the bodies, or a moving wall that has
  /// moved half the skin, give a whole rebuild. The same contacts and forces either way.
  bool partial_rebuild = true;
  /// With a skin: keep the list while the spheres' displacements since it was asked for
  /// cannot have brought an unlisted pair into touch, even after some sphere has moved half
  /// the skin. The spheres are put in cells by their positions at the list (a diameter and
  /// two skins high, wider across) and the list is kept while (1) for every cell and every
  /// two neighbouring cells the box of the displacements has a diagonal below the skin (no
  /// two spheres there closed by the skin), (2) along each axis, the spheres of every layer
  /// of cells lie a diameter beyond those of the layers two or more before it, and (3) no
  /// sphere that moved farther than its clearance from the walls it was not listed against
  /// touches one now. A bed that settles or falls as a whole moves far with little relative
  /// motion: the list is then asked for less often. The boxes are gathered only once the
  /// fastest sphere nears half the skin while an eighth of the bodies have moved a quarter of
  /// it (fewer are asked for alone, cheaply). The same contacts and forces either way.
  /// false: the fastest sphere decides (half the skin).
  bool drift_staleness = true;
  /// The naive use of Bullet, kept as the baseline of benchmarks and of the equivalence test:
  /// with skin 0, Bullet's own narrowphase (its dispatcher, collision algorithms and contact
  /// manifolds, compound against compound child by child) runs on every overlapping body pair
  /// every step, and the child-sphere pairs in contact are read from its manifold points. The
  /// laws then act on those pairs exactly as on the others: the same contacts and forces as the
  /// other paths. Walls are found by seedsim's exact wall test on every path. Needs skin = 0
  /// and ContactMode::dem.
  bool bullet_narrowphase = false;
  /// Threads for the force loop (OpenMP); 0 = all cores. Results do not depend on it:
  /// contacts are evaluated independently and summed in key order on one thread.
  int threads = 1;
  /// Time every stage of the step on every thread (World::stage_profile(), bench --stages).
  /// Costs a clock read per stage; results are the same either way.
  bool profile_stages = false;
  /// Instability detection after every step (engine/stability.h): NaN, overlaps, energy.
  StabilityConfig stability;
};

/// Energy bookkeeping of the whole world (unit: J). Everything but `kinetic`, `potential` and
/// the stored terms is cumulative since the start.
struct EnergyTally {
  double kinetic = 0.0;
  double potential = 0.0;  ///< gravity, -m g.x summed over free bodies
  double stored_normal = 0.0;
  double stored_tangential = 0.0;
  double stored_rolling = 0.0;
  double normal_damping = 0.0;
  double tangential_damping = 0.0;
  double sliding = 0.0;
  double rolling = 0.0;
  double hysteresis = 0.0;     ///< EEPA plastic + adhesive loss
  double boundary_work = 0.0;  ///< work done on the bodies by walls and prescribed bodies
  /// Integration residual of contacts born or ended within a step (law::EnergyStep::numerical):
  /// not a loss, it is what the discrete step did beyond the exact integral; shrinks with dt.
  double numerical = 0.0;
  double dissipated() const {
    return normal_damping + tangential_damping + sliding + rolling + hysteresis;
  }
  /// One contact's losses and residual of one step, added to the books.
  void add(const law::EnergyStep& e) {
    normal_damping += e.normal_damping;
    tangential_damping += e.tangential_damping;
    sliding += e.sliding;
    rolling += e.rolling;
    hysteresis += e.hysteresis;
    numerical += e.numerical;
  }
  /// Conserved: kinetic + potential + stored + dissipated + numerical - boundary_work.
  double balance() const {
    return kinetic + potential + stored_normal + stored_tangential + stored_rolling + dissipated() +
           numerical - boundary_work;
  }
};

/// Where the time of the steps went, per thread of the team (WorldConfig::profile_stages):
/// the wall-clock seconds each thread spent in each stage of the pipeline (contacts.cpp), its
/// work and its waits at the barrier after it counted apart, and its thread CPU time.
struct StageProfile {
  enum Stage {
    start,         ///< from the team's launch by thread 0 until this thread runs
    motion,        ///< half-kick, drift, sphere placement, displacement
    motion_wait,   ///< at the barrier after it
    rebuild,       ///< the list rebuild (Bullet, sort), on the thread that does it
    rebuild_wait,  ///< the others, waiting for it
    narrowphase,
    narrowphase_wait,
    offsets,  ///< the blocks' contact offsets and array sizes (one thread)
    offsets_wait,
    laws,  ///< merge with the last step's contacts, the laws
    laws_wait,
    tallies,     ///< energy tallies and history slots (one thread)
    accumulate,  ///< forces per body and the closing half-kick
    join,        ///< thread 0: from its last work until the whole team is done
    serial,      ///< thread 0, outside the team: stability monitor, step bookkeeping
    count
  };
  static const char* name(int stage);
  std::vector<std::array<double, count>> seconds;  ///< [thread][stage] (unit: s)
  std::vector<std::array<double, count>> cpu;      ///< [thread][stage] thread CPU time (s)
  std::vector<double> cpu_seconds;  ///< [thread] thread CPU time inside the team (unit: s)
  std::int64_t steps = 0;
};

/// Identifies one child-sphere contact: (body, child) against (body, child) with the lower
/// body first, or (body, child) against (wall, slot). Walls carry kWallBit.
struct ContactKey {
  static constexpr std::uint32_t kWallBit = 0x80000000u;
  std::uint32_t body_a = 0, child_a = 0, body_b = 0, child_b = 0;
  bool is_wall() const { return (body_b & kWallBit) != 0; }
  std::uint32_t wall() const { return body_b & ~kWallBit; }
  friend bool operator==(const ContactKey&, const ContactKey&) = default;
  friend auto operator<=>(const ContactKey&, const ContactKey&) = default;
};

/// One child-sphere contact of one step, as the narrowphase finds it.
struct RawContact {
  ContactKey key;
  Vec3 point{0, 0, 0};      ///< middle of the overlap (unit: m)
  Vec3 normal{0, 0, 1};     ///< from body a to b / into the wall
  double overlap = 0.0;     ///< (unit: m)
  double radius_eff = 0.0;  ///< R* of the pair (unit: m)
  double mass_eff = 0.0;    ///< m* of the pair (unit: kg)
};

/// A contact of the last step, for output and tests (World::contacts(), built on demand).
struct ContactRecord {
  ContactKey key;
  Vec3 point{0, 0, 0};
  Vec3 normal{0, 0, 1};
  double overlap = 0.0;
  Vec3 force{0, 0, 0};  ///< on body a (unit: N)
  double normal_force = 0.0;
  law::Branch branch = law::Branch::none;
  bool sliding = false;
};

class World {
 public:
  explicit World(WorldConfig config);
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  // ---- set-up (before the first step) ----------------------------------------------------------
  int add_type(const std::string& name, const law::Material& material);
  /// The interaction of two types (symmetric). Every pair of types that can meet needs one.
  void set_interaction(int type_a, int type_b, const law::Interaction& p);
  int add_body(const BodyDef& def);
  int add_wall(const WallDef& def);
  /// Validates every parameter (all problems at once, as seedsim::ParameterError), picks or
  /// checks the time step, builds the Bullet world. Called by the first step() if not before.
  void initialize();

  // ---- running ----------------------------------------------------------------------------------
  void step();
  void run(std::int64_t steps);

  // ---- state ----------------------------------------------------------------------------------
  double time() const { return time_; }
  std::int64_t step_count() const { return step_; }
  double dt() const { return config_.dt; }
  double rayleigh_time_step() const { return rayleigh_; }
  const WorldConfig& config() const { return config_; }
  std::size_t body_count() const { return x_.size(); }
  std::size_t sphere_count() const { return sphere_radius_.size(); }
  std::size_t wall_count() const { return walls_.size(); }
  const Vec3& position(int b) const { return x_[b]; }
  const Quat& orientation(int b) const { return q_[b]; }
  const Vec3& velocity(int b) const { return v_[b]; }
  const Vec3& angular_velocity(int b) const { return w_[b]; }
  const Vec3& force(int b) const { return f_[b]; }   ///< last step's total force (N)
  const Vec3& torque(int b) const { return t_[b]; }  ///< last step's total torque (N m)
  double mass(int b) const { return mass_[b]; }
  const Vec3& principal_moments(int b) const { return inertia_[b]; }
  int body_type(int b) const { return type_[b]; }
  BodyMotion body_motion(int b) const { return motion_[b]; }
  std::size_t first_sphere(int b) const { return sphere_begin_[b]; }
  std::size_t sphere_count(int b) const { return sphere_begin_[b + 1] - sphere_begin_[b]; }
  const Vec3& sphere_position(std::size_t s) const { return sphere_pos_[s]; }
  double sphere_radius(std::size_t s) const { return sphere_radius_[s]; }
  int sphere_body(std::size_t s) const { return sphere_body_[s]; }
  Pose wall_pose(int w) const;
  const WallDef& wall(int w) const { return walls_[w]; }
  void set_velocity(int b, const Vec3& v) { v_[b] = v; }
  void set_angular_velocity(int b, const Vec3& w);
  void set_position(int b, const Vec3& x);

  /// The contacts of the last step in key order. ContactMode::dem builds them on the first
  /// call after a step (from the forces and flags kept per contact and the same narrowphase,
  /// so the same bits), because nothing needs them at every step: a world of 50,000 spheres
  /// would keep 112 bytes per contact for nothing. Not to be called from two threads at once.
  /// Empty with WorldConfig::record_contacts false, and after load_checkpoint until a step.
  const std::vector<ContactRecord>& contacts() const;
  std::size_t contact_count() const { return contact_count_; }
  /// Contact i of the last step (i < contact_count()) without building the records: its key,
  /// overlap (m) and force on body a (N). What the stability monitor reads every step.
  const ContactKey& contact_key(std::size_t i) const {
    return config_.mode == ContactMode::bullet ? records_[i].key : active_keys_[i];
  }
  double contact_overlap(std::size_t i) const {
    return config_.mode == ContactMode::bullet ? records_[i].overlap : overlaps_[i];
  }
  const Vec3& contact_force(std::size_t i) const {
    if (config_.mode == ContactMode::bullet) return records_[i].force;
    return applied(i, active_slot_, forces_in_history_).force;
  }
  /// Broadphase candidate pairs of the last step (bodies and walls).
  std::size_t candidate_pair_count() const;
  /// Energy tally; kinetic and potential are of the current state.
  EnergyTally energy() const;
  const std::vector<std::string>& type_names() const { return type_names_; }
  const law::PairLaw& pair_law(int a, int b) const { return laws_[pair_index(a, b)]; }
  bool has_interaction(int a, int b) const { return has_law_[pair_index(a, b)]; }
  std::size_t type_count() const { return materials_.size(); }
  const law::Material& material(int type) const { return materials_[type]; }
  double kinetic_energy() const;

  // ---- checkpoints --------------------------------------------------------------------------
  /// Writes everything a continuation needs (time, step, every body's state and last forces,
  /// the contact history table, the energy tally) atomically (temporary file + rename). Walls
  /// and prescribed bodies move as closed-form functions of time, so they need no state.
  void save_checkpoint(const std::filesystem::path& path) const;
  /// Restores a checkpoint into a world set up identically (same types, interactions, bodies,
  /// walls, time step); a different set-up is refused (InputError naming the file). The
  /// continued run is bit-identical to the uninterrupted one.
  void load_checkpoint(const std::filesystem::path& path);
  /// FNV-1a hash of the set-up (types, interactions, bodies, walls, dt) and of the state.
  std::uint64_t setup_hash() const;
  std::uint64_t state_hash() const;

  // ---- for the glue ---------------------------------------------------------------------------
  /// Distance beyond touching within which the glue reports candidates (unit: m).
  double candidate_margin() const { return candidate_margin_; }
  /// A child-sphere pair within the margin (sphere indices, any order).
  void report_pair_candidate(std::size_t sphere_a, std::size_t sphere_b);
  /// A sphere within the margin of a wall; `triangle` is the mesh triangle, -1 otherwise.
  void report_wall_candidate(std::size_t sphere, std::size_t wall, int triangle);
  /// Neighbour-list rebuilds so far (the per-step path rebuilds every step).
  std::int64_t candidate_rebuilds() const { return rebuilds_; }
  /// Of those, the partial ones (WorldConfig::partial_rebuild), and the bodies they refreshed.
  std::int64_t partial_rebuilds() const { return partial_rebuilds_; }
  std::int64_t refreshed_bodies() const { return refreshed_bodies_; }
  /// Times Bullet's AABB tree was built anew (WorldConfig::tree_refit; BulletBackend).
  int tree_builds() const;
  std::size_t candidate_count() const { return candidates_.size(); }
  /// Per-thread, per-stage times since initialize() (empty unless WorldConfig::profile_stages).
  const StageProfile& stage_profile() const { return profile_; }

 private:
  friend class BulletBackend;
  friend struct BulletBackend::Impl;
  std::size_t pair_index(int a, int b) const {
    return static_cast<std::size_t>(a) * materials_.size() + static_cast<std::size_t>(b);
  }
  void update_spheres();
  void update_kinematics();
  /// One pass of the contact pipeline (contacts.cpp), in one OpenMP team: with `integrate` the
  /// opening half-kick and drift before it and the closing half-kick after it.
  void advance(bool integrate);
  void choose_time_step();
  /// ContactMode::bullet: refuses (or, with allow_unsafe_dt, warns once of) a step in which a
  /// body moved more than bullet_max_travel_fraction of the smallest sphere radius.
  void check_bullet_travel();
  /// An unsafe step: throws ParameterError(why + advice), or with allow_unsafe_dt warns on stderr.
  void refuse_unsafe_step(const std::string& why, const std::string& advice) const;
  Vec3 omega_from_momentum(std::size_t b, const Quat& q, const Vec3& L) const;
  bool is_free(std::size_t b) const { return motion_[b] == BodyMotion::free; }
  Vec3 point_velocity_b(const ContactKey& k, const Vec3& p) const;

  WorldConfig config_;
  bool initialized_ = false;
  double time_ = 0.0;
  std::int64_t step_ = 0;
  double rayleigh_ = 0.0;

  std::vector<std::string> type_names_;
  std::vector<law::Material> materials_;
  std::vector<law::Interaction> pending_interactions_;
  std::vector<std::pair<int, int>> pending_pairs_;
  std::vector<law::PairLaw> laws_;
  std::vector<char> has_law_;

  // bodies, structure of arrays
  std::vector<Vec3> x_, v_, w_, L_, f_, t_, inertia_;
  std::vector<Quat> q_;
  std::vector<double> mass_;
  std::vector<int> type_;
  std::vector<BodyMotion> motion_;
  std::vector<Motion> prescribed_;
  std::vector<Pose> initial_pose_;
  std::vector<double> bounding_radius_;
  double r_min_ = 0.0;  ///< smallest sphere radius (m)
  bool travel_warned_ = false;
  std::vector<char> isotropic_;   ///< principal moments equal: omega = L / I
  std::vector<char> point_body_;  ///< a single sphere at the centre of mass
  // child spheres
  std::vector<std::size_t> sphere_begin_{0};
  std::vector<Vec3> sphere_offset_, sphere_pos_;
  std::vector<double> sphere_radius_;
  std::vector<int> sphere_body_;

  std::vector<WallDef> walls_;

  // Candidates: child-sphere pairs and sphere-wall pairs within the margin, sorted by key.
  struct Candidate {
    ContactKey key;
    std::uint32_t sphere_a = 0;
    std::uint32_t other = 0;                    ///< sphere b, or the wall index
    std::int32_t tri_begin = 0, tri_count = 0;  ///< mesh triangles in candidate_tris_
    double radius_eff = 0.0, mass_eff = 0.0;    ///< R*, m* of the pair (unit: m, kg)
  };
  struct CandidateReport {
    ContactKey key;
    std::uint32_t sphere_a, other;
    std::int32_t tri;
  };
  struct WallFrame {
    Vec3 position{0, 0, 0};
    Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  ///< local -> world
  };
  /// Per thread of the team: the largest squared sphere displacement since the list was
  /// built and the spheres' bounding box (one cache line each: no false sharing).
  struct alignas(64) Extent {
    double worst = 0.0;
    Vec3 lo{0, 0, 0}, hi{0, 0, 0};
  };
  /// A contact's energy of this step, kept so that the tallies are summed on one thread in key
  /// order (contacts, then the ended ones): the same sums however the work was split, and
  /// however the neighbour list was cut into blocks (a resumed run rebuilds it elsewhere).
  struct ContactEnergy {
    law::EnergyStep step;
    double stored_normal = 0.0, stored_tangential = 0.0, stored_rolling = 0.0;
    double boundary_work = 0.0;  ///< (unit: J)
  };
  /// What the accumulation needs of a contact (unit: N, m, N m).
  struct ContactForce {
    Vec3 force{0, 0, 0}, point{0, 0, 0}, torque_i{0, 0, 0}, torque_j{0, 0, 0};
  };
  /// Contact i's force on body a, its point and the rolling torques on a and b, read where
  /// they are kept: its history (one thread: `slot` is the step's slot table) or forces_ (a
  /// team).
  struct Applied {
    const Vec3 &force, &point, &torque_i, &torque_j;
  };
  Applied applied(std::size_t i, const std::vector<std::uint32_t>& slot, bool in_history) const {
    if (in_history) {
      const law::ContactHistory& h = hist_pool_[slot[i]];
      return {h.force_prev, h.last_point, h.torque_i_prev, h.torque_j_prev};
    }
    const ContactForce& r = forces_[i];
    return {r.force, r.point, r.torque_i, r.torque_j};
  }
  void move_body(std::size_t b, double h, bool integrate, double t_mid);
  void place_spheres(std::size_t b);
  /// The list rebuild in three parts (the middle one, BulletBackend::detect_part, on any
  /// threads): returns the number of parts of Bullet's search.
  /// Which list the step needs: the last one, one refreshed for the bodies that moved, or a
  /// new one.
  enum class Staleness { fresh, bodies, all };
  std::size_t begin_rebuild(int team_size, Staleness why);
  void finish_rebuild();
  Staleness candidates_stale(int team_size) const;
  /// WorldConfig::drift_staleness: the cells, clearances and listed walls of the spheres at
  /// the list just built (every sphere, or a partial rebuild's refreshed bodies'), on the
  /// thread that finishes the rebuild.
  void prepare_drift();
  /// Whether the list is still valid by the drift criterion, from this step's cell boxes and
  /// the spheres that moved past their wall clearance (every thread reaches the same verdict).
  bool drift_keeps_list(int team_size) const;
  /// Sphere s touches none of the walls it was not listed against, at their current frames.
  bool clear_of_unlisted_walls(std::size_t s) const;
  /// Candidates from reports sorted by key, appended to `out` (their triangles to
  /// candidate_tris_).
  void append_candidates(const std::vector<CandidateReport>& reports, std::vector<Candidate>& out);
  /// The partial rebuild's list: the last list's candidates of the bodies that were not
  /// refreshed and the candidates of the new reports, merged in key order.
  void merge_refreshed_candidates();
  /// Thread t's blocks of this step: [split[t], split[t + 1]), runs of equal cost.
  void block_split(int team_size, std::vector<std::size_t>& split) const;
  void narrowphase_range(std::size_t begin, std::size_t end, std::vector<RawContact>& out,
                         std::vector<SurfacePoint>& mesh_points);
  /// The exact contacts of candidate ci, appended to out (narrowphase_range and contacts()).
  void narrow_candidate(std::size_t ci, std::vector<RawContact>& out,
                        std::vector<SurfacePoint>& mesh_points) const;
  /// Merge and laws of one block of candidates whose contacts are `raw`. `direct`: add the
  /// energies to the tallies here (one thread, blocks in order: the same order of sums as the
  /// tally pass over energies_, which a team needs).
  void contact_block(std::size_t block, const std::vector<RawContact>& raw, bool direct);
  /// The per-contact arrays of this step sized for n contacts; `direct`: one thread, whose
  /// accumulation reads each contact's force from its history (no forces_).
  void size_contact_arrays(std::size_t n, bool direct);
  law::ContactResult evaluate(const RawContact& c, law::ContactHistory& h) const;
  void update_wall_frames();
  RawContact wall_contact(std::size_t s, std::size_t w, const SurfacePoint& sp,
                          std::uint32_t slot) const;

  CandidateReport pair_report(std::size_t sphere_a, std::size_t sphere_b) const;
  CandidateReport wall_report(std::size_t sphere, std::size_t wall, int triangle) const;

  std::vector<CandidateReport> reports_;
  std::vector<std::vector<CandidateReport>> thread_reports_;  ///< per thread of a rebuild
  std::size_t detect_parts_ = 0;
  std::vector<Candidate> candidates_;
  std::vector<int> candidate_tris_;
  // Per list: each body's run of candidates as body a, and its candidates as body b (CSR,
  // candidate order, i.e. key order).
  std::vector<std::uint32_t> cand_a_begin_, cand_b_begin_, cand_b_list_;
  /// The accumulation's bodies for thread t of the team: [body_split_[t], body_split_[t + 1]),
  /// and each thread's wall seconds for them in the last step.
  std::vector<std::size_t> body_split_;
  std::vector<double> acc_cost_;
  std::vector<std::size_t> split_old_;  ///< split_bodies' copy of the last runs
  void split_bodies(int team_size);
  // Per step: index of the first contact of each candidate (candidates_.size() + 1 entries;
  // a candidate's contacts are [cand_first_[c], cand_first_[c + 1])).
  std::vector<std::uint32_t> cand_first_;
  // Where each sphere, body and wall was when its candidates were last asked for: Bullet's
  // search and the near test run on these (the current positions in a whole rebuild).
  std::vector<Vec3> build_sphere_pos_, build_x_;
  std::vector<Quat> build_q_;
  std::vector<Pose> build_wall_pose_;
  // The partial rebuild: each thread's bodies past the refresh distance in this step's
  // motion, the step's refreshed bodies (ascending) and a flag per body.
  std::vector<std::vector<std::uint32_t>> moved_by_thread_;
  std::vector<std::uint32_t> refresh_bodies_;
  std::vector<unsigned char> refresh_flag_;
  bool partial_ = false;
  std::size_t live_tris_ = 0;  ///< candidate_tris_ in use after a partial rebuild
  std::int64_t partial_rebuilds_ = 0;
  std::int64_t refreshed_bodies_ = 0;
  std::vector<WallFrame> wall_frames_;
  // The drift criterion (WorldConfig::drift_staleness). Per thread of the team: for the
  // spheres of each cell, the box of their displacements since the list and of their
  // positions now, and the spheres that moved past their wall clearance. Per sphere: its cell
  // (by its position at the list), the squared displacement below which no unlisted wall can
  // be touched, and the walls it is listed against (a bit each).
  struct CellBox {
    Vec3 lo, hi;          ///< of the displacements (unit: m)
    Vec3 now_lo, now_hi;  ///< of the positions now (unit: m)
    static CellBox empty() {
      const Vec3 inf = Vec3::Constant(std::numeric_limits<double>::infinity());
      return {inf, -inf, inf, -inf};
    }
  };
  std::size_t cell_index(std::size_t ix, std::size_t iy, std::size_t iz) const {
    return (iz * cell_dims_[1] + iy) * cell_dims_[0] + ix;
  }
  std::vector<std::vector<CellBox>> cell_boxes_;
  std::vector<std::vector<std::uint32_t>> wall_check_;
  std::vector<std::uint32_t> sphere_cell_;
  std::vector<double> wall_safe2_;
  std::vector<std::uint32_t> wall_listed_;
  Vec3 cell_origin_{0, 0, 0}, cell_size_{0, 0, 0};  ///< (unit: m)
  std::array<std::size_t, 3> cell_dims_{1, 1, 1};
  std::size_t cell_count_ = 0;
  double drift_reach_ = 0.0;  ///< the largest sphere diameter (unit: m)
  bool drift_ready_ = false;
  bool drift_active_ = false;   ///< this step gathers the boxes
  double last_worst_ = 0.0;     ///< the last step's largest squared displacement (unit: m^2)
  std::size_t last_moved_ = 0;  ///< bodies past a quarter of the skin at the last step
  double candidate_margin_ = 0.0;
  double skin_length_ = 0.0;
  int threads_ = 1;
  bool candidates_valid_ = false;
  std::int64_t rebuilds_ = 0;
  // Contacts in contact, sorted by key, with the slot of their history in a stable pool (no
  // hashing per step: each block of candidates merges its sorted contacts with the last
  // step's in its key range; a history is updated in place, never copied from table to table).
  std::vector<ContactKey> active_keys_, next_keys_;
  std::vector<std::uint32_t> active_slot_, next_slot_;
  /// The histories in pages that never move: the pool grows a page at a time, without the
  /// copy of a std::vector's growth, which held the old and the new pool at once (at 50,000
  /// spheres some 30 MB each, a peak of the resident memory).
  class HistoryPool {
   public:
    std::size_t size() const { return size_; }
    law::ContactHistory& operator[](std::size_t s) { return pages_[s >> kShift][s & kMask]; }
    const law::ContactHistory& operator[](std::size_t s) const {
      return pages_[s >> kShift][s & kMask];
    }
    void push_back(const law::ContactHistory& h) {
      if (size_ == pages_.size() << kShift)
        pages_.push_back(std::make_unique<law::ContactHistory[]>(std::size_t{1} << kShift));
      (*this)[size_++] = h;
    }
    void clear() { size_ = 0; }  ///< keeps the pages

   private:
    static constexpr std::size_t kShift = 11, kMask = (std::size_t{1} << kShift) - 1;
    std::vector<std::unique_ptr<law::ContactHistory[]>> pages_;
    std::size_t size_ = 0;
  };
  HistoryPool hist_pool_;
  /// New contacts since the pool was last put in key order: they take freed slots anywhere.
  std::size_t born_since_order_ = 0;
  /// Moves every history to the slot of its contact's index (key order), in place.
  void order_history_pool();
  std::vector<std::uint32_t> free_slots_;
  struct Born {
    std::uint32_t contact;
    law::ContactHistory history;
  };
  // Fixed blocks of kBlock candidates (independent of the thread count): their contacts, the
  // index of their first contact in this step's list, and the books of the contacts that
  // ended in their key range.
  std::vector<std::vector<RawContact>> block_raw_;  ///< a team's; one thread uses raw_scratch_
  std::vector<RawContact> raw_scratch_;
  std::vector<std::uint32_t> block_offset_;
  /// Per block: wall seconds of its narrowphase and laws in the last step (0: not yet run),
  /// and in this step (written while the hand-out reads the last step's).
  std::vector<double> block_cost_, block_cost_next_;
  std::vector<std::vector<law::EnergyStep>> block_ended_;  ///< contacts ended, key order
  std::vector<std::vector<std::uint32_t>> block_freed_;    ///< their history slots
  std::vector<std::vector<Born>> block_born_;              ///< contacts new this step
  std::vector<ContactEnergy> energies_;      ///< a team's only (one thread sums them at once)
  double step_stored_[3] = {0.0, 0.0, 0.0};  ///< one thread: this step's stored energies (J)
  std::vector<Extent> extents_;
  /// A team's: what its accumulation reads of each contact, while one thread still gives the
  /// new contacts their history slots. One thread reads the same values from the histories
  /// (force_prev, last_point, torque_i_prev, torque_j_prev: the law and the world set them to
  /// this step's), 96 bytes a contact less.
  std::vector<ContactForce> forces_;
  bool forces_in_history_ = false;
  std::vector<double> overlaps_;       ///< per contact of the last step (unit: m)
  std::vector<double> normal_forces_;  ///< with record_contacts (unit: N)
  std::vector<std::uint8_t> sliding_;  ///< with record_contacts
  /// ContactMode::bullet: the glue's records of every step; dem: contacts()' cache.
  mutable std::vector<ContactRecord> records_;
  mutable bool records_stale_ = false;
  std::size_t contact_count_ = 0;
  EnergyTally tally_;

  StageProfile profile_;

  std::unique_ptr<BulletBackend> bullet_;
  std::unique_ptr<StabilityMonitor> stability_;
};

}  // namespace seedsim
