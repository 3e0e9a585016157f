#pragma once
// Instability detection: a run that has gone wrong stops at the step where it went wrong,
// with a sentence that names the step, the body and the contact, and the likely cause, and
// with the state written beside it for inspection. Three symptoms are watched:
//
//   1. a non-finite position, velocity, angular velocity, force or torque of a free body;
//   2. a contact overlap above `max_overlap_fraction` of the smaller child-sphere radius of the
//      contact (a wall counts as infinitely large): Hertz and EEPA are small-strain laws, and
//      a well-resolved contact of seeds and soil stays at a few percent of the radius; an
//      overlap of half the radius means the contact was crossed in too few steps;
//   3. energy created from nothing: kinetic + stored energy above what the run started with
//      plus the potential energy released and the work of moving walls and prescribed bodies
//      since (dissipation only lowers it), by more than `max_energy_growth` of that budget. An
//      explicit integrator with too large a step for a contact throws the body back faster
//      than it came; this check does not rely on the dissipation books, which such a step
//      corrupts as well.
//
// The check runs every `interval` steps (1: every step) and once in initialize(), which takes
// the energy reference. A set-up that places bodies deeper than the limit (random packings in
// the physics tests do, up to 1.6 radii) gets a warning, and the run is then watched for
// overlaps 1.25 times deeper than the deepest placed one: pushing such bodies apart creates
// deep new contacts for a few steps, which is the set-up's doing, not an instability. No work is
// added inside the force loop: per check, one sum over the bodies' state (a NaN anywhere makes it
// non-finite) and one compare per contact record against the overlap limit of the smallest sphere;
// the exact figures are computed only when one of those trips. The same pass sums the translational
// kinetic energy, which alone may not exceed the energy budget; the full books (a second pass)
// are read every `energy_interval` checks and whenever that quick test trips. In
// ContactMode::bullet only symptom 1 is watched (Bullet's solver keeps no energy books and corrects
// overlaps itself).
//
// The likely cause is worked out from numbers, not guessed: the time step against the Rayleigh
// step, the contact's own oscillation period 2 pi sqrt(m*/k) against dt (k from the contact's
// force and overlap, the EEPA unloading branch k1/(1 - lambda_p) included), and whether the
// worst overlap was already there at the start.
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace seedsim {

class World;

struct StabilityConfig {
  bool enabled = true;
  int interval = 1;                   ///< steps between checks of NaN and overlaps (1: every step)
  int energy_interval = 10;           ///< checks between energy checks (1: at every check)
  double max_overlap_fraction = 0.5;  ///< of the smaller child-sphere radius of a contact (-)
  double max_energy_growth = 0.5;     ///< energy created / energy budget that stops a run (-)
  /// Where the state is written when a run stops (created if missing); empty: the system's
  /// temporary directory.
  std::filesystem::path dump_dir;
};

/// A run stopped by the monitor. what() is the whole message; the fields are for tests and for
/// callers that record failed runs (a sweep).
class InstabilityError : public std::runtime_error {
 public:
  enum class Kind { non_finite, overlap, energy };
  InstabilityError(Kind kind, std::int64_t step, const std::string& what,
                   std::filesystem::path dump)
      : std::runtime_error(what), kind_(kind), step_(step), dump_(std::move(dump)) {}
  Kind kind() const { return kind_; }
  std::int64_t step() const { return step_; }
  /// The checkpoint written for inspection (empty when it could not be written).
  const std::filesystem::path& dump() const { return dump_; }

 private:
  Kind kind_;
  std::int64_t step_;
  std::filesystem::path dump_;
};

const char* to_string(InstabilityError::Kind k);

class StabilityMonitor {
 public:
  explicit StabilityMonitor(StabilityConfig config) : config_(std::move(config)) {}
  /// Called by World::step() after every step; checks every `interval` steps.
  void after_step(const World& w) {
    if (!config_.enabled || ++since_ < config_.interval) return;
    since_ = 0;
    check(w);
  }
  /// Checks now; throws InstabilityError after writing the state. The first call takes the
  /// energy reference and the initial worst overlap.
  void check(const World& w);
  const StabilityConfig& config() const { return config_; }

 private:
  [[noreturn]] void fail(const World& w, InstabilityError::Kind kind, const std::string& what,
                         long body, long contact) const;
  std::string causes(const World& w, long contact) const;

  StabilityConfig config_;
  int since_ = 0;
  int energy_since_ = 0;
  double r_min_ = 0.0;  ///< smallest child-sphere radius of the world (m)
  bool have_reference_ = false;
  double mechanical_ref_ = 0.0;  ///< kinetic + stored energy at the first check (J)
  double potential_ref_ = 0.0;   ///< potential energy at the first check (J)
  double boundary_ref_ = 0.0;    ///< EnergyTally::boundary_work at the first check (J)
  double work_seen_ = 0.0;  ///< boundary work since the first check, at the last full check (J)
  std::vector<char> free_;  ///< per body: BodyMotion::free
  /// The overlap limit in use: max_overlap_fraction, or 1.25 times the deepest overlap the
  /// set-up placed when that is deeper (over the radius).
  double overlap_limit_ = 0.0;
  double energy_floor_ = 0.0;     ///< below this, energy errors are round-off (J)
  double initial_overlap_ = 0.0;  ///< worst overlap / radius at the first check (-)
  std::int64_t initial_step_ = 0;
};

}  // namespace seedsim
