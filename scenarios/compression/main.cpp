// compression: the texture-analyser test (paper section 2.1). See compression.h.
#include <CLI/CLI.hpp>
#include <cstdio>

#include "compression.h"
#include "run.h"

int main(int argc, char** argv) {
  using namespace seedsim::scenario;
  CLI::App app{
      "compression: a maize seed on the texture analyser's probe, flat side down, pressed into a "
      "levelled soil bed and withdrawn (paper section 2.1, Figure 9). Writes <out>/compression.h5 "
      "(+ .xdmf), <out>/compression.png, <out>/recording/ (a recording set, FORMAT.md) and the "
      "JSON summary (peak_force_N, pull_off_force_N, adhesion_to_weight_ratio, "
      "hysteresis_work_J). Exit status 3: the inertia check failed (probe too fast)."};
  CommonOptions opt("compression");
  opt.add_to(app);
  CLI11_PARSE(app, argc, argv);
  try {
    const CompressionResult r = run_compression(opt);
    return r.inertia_ok ? 0 : 3;
  } catch (const Interrupted& e) {
    std::fprintf(stderr, "compression: %s\n", e.what());
    return 130;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "compression: %s\n", e.what());
    return 1;
  }
}
