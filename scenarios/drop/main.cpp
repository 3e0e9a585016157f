// drop: a seed released above the soil bed (the bedding stage). See drop.h.
#include <CLI/CLI.hpp>
#include <cstdio>

#include "drop.h"
#include "run.h"

int main(int argc, char** argv) {
  using namespace seedsim::scenario;
  CLI::App app{
      "drop: a maize seed released at rest above a levelled soil bed bounces and comes to rest "
      "(the bedding stage). Writes <out>/drop.h5 (+ .xdmf), <out>/drop.png, <out>/recording/ (a "
      "recording set, FORMAT.md) and the JSON summary (impact_speed_m_s, rebound_height_mm, "
      "bounce_count, rest_displacement_mm, time_to_rest_s)."};
  CommonOptions opt("drop");
  opt.add_to(app);
  CLI11_PARSE(app, argc, argv);
  try {
    run_drop(opt);
    return 0;
  } catch (const Interrupted& e) {
    std::fprintf(stderr, "drop: %s\n", e.what());
    return 130;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "drop: %s\n", e.what());
    return 1;
  }
}
