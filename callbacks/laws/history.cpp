#include "laws/history.h"

namespace seedsim::law {

const char* to_string(Branch b) {
  switch (b) {
    case Branch::none:
      return "none";
    case Branch::hertz:
      return "hertz";
    case Branch::loading:
      return "loading";
    case Branch::unloading:
      return "unloading";
    case Branch::adhesive:
      return "adhesive";
  }
  return "?";
}

std::array<HistorySlot, 6> history_slots() {
  return {{
      {"delta_prev", "m", 1},
      {"delta_max", "m", 1},
      {"delta_p", "m", 1},
      {"k_adh", "N/m^chi", 1},
      {"tangential_spring", "m (total form) or N (incremental form)", 3},
      {"rolling_spring", "N m", 3},
  }};
}

void flatten(const ContactHistory& h, double* out) {
  out[0] = h.delta_prev;
  out[1] = h.delta_max;
  out[2] = h.delta_p;
  out[3] = h.k_adh;
  for (int k = 0; k < 3; ++k) out[4 + k] = h.tangential_spring[k];
  for (int k = 0; k < 3; ++k) out[7 + k] = h.rolling_spring[k];
}

}  // namespace seedsim::law
