#pragma once
// Per-contact history. It lives in the world's own contact table, keyed by (body, child sphere,
// body or wall, child sphere or wall slot), never on a Bullet manifold point: Bullet's
// sphere-sphere algorithm clears its manifold every step, so a manifold point never persists.
//
// Each law family names the slots it uses (history_slots()), so the HDF5 writer and the
// diagnosis can read them by name. All slots are zero when a contact is created; the whole
// record is erased when the contact ends (overlap <= 0), as EEPA requires (eepa.md 4.7).
#include <array>
#include <cstddef>
#include <cstdint>

#include "laws/geometry.h"

namespace seedsim::law {

enum class Branch : int { none = 0, hertz = 1, loading = 2, unloading = 3, adhesive = 4 };
const char* to_string(Branch b);

struct ContactHistory {
  // normal (EEPA)
  double delta_prev = 0.0;  ///< overlap at the previous step (unit: m)
  double delta_max = 0.0;   ///< largest overlap reached on the virgin branch (unit: m)
  double delta_p = 0.0;     ///< plastic overlap, zero of the current k2 line (unit: m)
  double k_adh = 0.0;       ///< adhesive stiffness in use (unit: N/m^chi)
  // tangential: displacement (m) in total form, spring force (N) in incremental form
  Vec3 tangential_spring{0, 0, 0};
  Vec3 rolling_spring{0, 0, 0};  ///< Type C spring torque (unit: N m)
  // energy bookkeeping (not physics state; kept here so a contact's tally survives restarts)
  double f_hys_prev = 0.0;          ///< spring normal force at the previous step (unit: N)
  double f_damp_prev = 0.0;         ///< normal damping force at the previous step (unit: N)
  Vec3 last_point{0, 0, 0};         ///< contact point at the last evaluation (set by the world)
  Vec3 force_prev{0, 0, 0};         ///< total force on i at the previous step (unit: N)
  Vec3 torque_i_prev{0, 0, 0};      ///< rolling torque on i at the previous step (unit: N m)
  Vec3 torque_j_prev{0, 0, 0};      ///< rolling torque on j at the previous step (unit: N m)
  double normal_stored_prev = 0.0;  ///< stored normal elastic energy at the previous step (J)
  double tangential_stored = 0.0;   ///< stored tangential elastic energy now (unit: J)
  double rolling_stored = 0.0;      ///< stored rolling elastic energy now (unit: J)
  std::uint32_t steps = 0;          ///< steps since the contact was created
  Branch branch = Branch::none;     ///< branch at the last evaluation
};

struct HistorySlot {
  const char* name;
  const char* unit;
  std::size_t size;  ///< number of doubles
};
/// Named slots for output and diagnosis, in the order flatten() writes them.
std::array<HistorySlot, 6> history_slots();
constexpr std::size_t kHistoryDoubles = 10;
/// Writes the slots' values in history_slots() order to out[0..kHistoryDoubles).
void flatten(const ContactHistory& h, double* out);

}  // namespace seedsim::law
