#pragma once
// The composed contact law of one pair of types. Families are evaluated in a fixed order:
//   1. normal spring (Hertz or EEPA three-branch, updating the plastic history),
//   2. normal damping from the restitution coefficient,
//   3. the Coulomb limit from the spring normal force (adhesion-augmented for EEPA),
//   4. tangential spring + damping under that limit,
//   5. rolling resistance (constant torque or Type C),
//   6. energy tallies of the step.
// The friction limit uses the spring force, not spring + damping: Coulomb's law relates friction
// to the contact's elastic load, and a damping-dependent limit would make friction depend on
// the approach speed (LIGGGHTS includes damping; EDEM does not say). Thakur's EEPA limit is in
// terms of f_hys as well, so both laws are treated alike.
#include "laws/geometry.h"
#include "laws/history.h"
#include "laws/normal.h"
#include "laws/parameters.h"
#include "laws/tangential.h"

namespace seedsim::law {

/// Energy of one contact step (unit: J). Dissipations are >= 0 up to round-off.
struct EnergyStep {
  double normal_damping = 0.0;
  double tangential_damping = 0.0;
  double sliding = 0.0;
  double rolling = 0.0;
  /// Work done on the normal spring minus its change of stored energy: the EEPA hysteresis
  /// (plastic and adhesive loss). Zero for Hertz up to the O(dt^2) trapezoid error.
  double hysteresis = 0.0;
  /// Integration residual at contact birth and death: the work the discrete (velocity Verlet)
  /// step does on a contact that starts or ends within the step, beyond the exact integral
  /// along the law. Not a physical loss; it closes the energy balance and shrinks with dt.
  double numerical = 0.0;
};

struct ContactResult {
  Vec3 force{0, 0, 0};             ///< total contact force on body i at the contact point (unit: N)
  Vec3 normal_force_vec{0, 0, 0};  ///< its normal part (unit: N)
  Vec3 torque_i{0, 0, 0};          ///< torque on i besides (p - x_i) x force: rolling (unit: N m)
  Vec3 torque_j{0, 0, 0};          ///< same for j (unit: N m)
  double normal_force = 0.0;       ///< signed scalar, + repulsive, damping included (unit: N)
  double f_spring = 0.0;           ///< spring part of it (unit: N)
  double k_tangent = 0.0;          ///< active normal tangent stiffness (unit: N/m)
  Branch branch = Branch::none;
  bool sliding = false;
  double stored_normal = 0.0, stored_tangential = 0.0, stored_rolling = 0.0;  ///< (unit: J)
  EnergyStep energy;
};

/// Constants of one pair of types, computed once from the two materials.
struct PairLaw {
  Interaction p;
  double e_star = 0.0;  ///< E* (unit: Pa)
  double g_star = 0.0;  ///< G* (unit: Pa)
  double beta = 0.0;    ///< Tsuji's beta from the restitution
  /// EEPA constants of the pair at R* = 1 m: the roots of the exponents taken once, so that
  /// each contact and step only rescales k1 to its R* (eepa_constants_at).
  EepaConstants eepa;
};
PairLaw make_pair_law(const Interaction& p, const Material& a, const Material& b);

/// Evaluate one contact for one step and update its history.
ContactResult evaluate_contact(const PairLaw& law, const ContactGeometry& g, ContactHistory& h);

/// A contact ended (overlap <= 0): close its energy books. The last segment of normal work
/// down to zero overlap goes to hysteresis; the energy left in the tangential and rolling
/// springs is lost with the contact and goes to sliding and rolling. `last_step`, when given,
/// holds the relative velocity, angular velocities and dt of the step in which the contact
/// ended; the difference between that step's discrete work and the exact tallies then goes to
/// `numerical`.
EnergyStep finish_contact(const PairLaw& law, const ContactHistory& h,
                          const ContactGeometry* last_step = nullptr);

}  // namespace seedsim::law
