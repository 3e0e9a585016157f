// synthesize: twin data. A recording set from a true parameter set and a measurement model,
// with the truth in a separate file the diagnosis never reads.
#include <CLI/CLI.hpp>
#include <iostream>

#include "common/error.h"
#include "diagnosis/synthesize.h"

int main(int argc, char** argv) {
  using namespace seedsim;
  CLI::App app{
      "synthesize: write a recording set (../shared/recordings/FORMAT.md) from the reduced "
      "single-contact model with a true parameter set and a measurement model (noise, offset, "
      "frame rate, quantisation, missing frames, replicate scatter); the truth goes to a "
      "separate JSON file."};
  std::string spec_file, out, truth;
  unsigned noise_seed = 0;
  app.add_option("--spec", spec_file, "twin spec (TOML; see src/diagnosis/README.md)")->required();
  app.add_option("--out", out, "recording set folder to write")->required();
  app.add_option("--truth", truth, "truth JSON to write (keep it outside the set)")->required();
  app.add_option("--noise-seed", noise_seed, "overrides [experiment] noise_seed");
  CLI11_PARSE(app, argc, argv);
  try {
    diag::TwinSpec spec = diag::read_twin_spec(spec_file);
    if (noise_seed > 0) spec.seed = noise_seed;
    diag::write_twin(spec, out, truth);
    std::cout << "wrote " << out << " and " << truth << "\n";
    return 0;
  } catch (const InputError& e) {
    std::cerr << "synthesize: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "synthesize: " << e.what() << "\n";
    return 1;
  }
}
