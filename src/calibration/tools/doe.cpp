// doe: write a design of experiments as a CSV design file (see src/calibration/README.md).
#include <CLI/CLI.hpp>
#include <iostream>

#include "calibration/design.h"
#include "calibration/design_csv.h"
#include "tool_common.h"

using namespace seedsim::calibration;

int main(int argc, char** argv) {
  CLI::App app{
      "doe - generate a design of experiments as a CSV file a person can edit.\n"
      "Factors are given as name:unit:low:high, e.g. --factor static_friction:-:0.05:0.2"};
  app.require_subcommand(1);
  std::vector<std::string> factor_specs;
  std::size_t centre = 0;
  std::uint64_t seed = 1;
  bool standard_order = false;
  std::string out;
  auto common = [&](CLI::App* sub) {
    sub->add_option("-f,--factor", factor_specs, "factor as name:unit:low:high (repeat)")
        ->required();
    sub->add_option("-c,--centre", centre, "number of centre points")->capture_default_str();
    sub->add_option("-s,--seed", seed, "seed of the randomised run order (std::mt19937_64)")
        ->capture_default_str();
    sub->add_flag("--standard-order", standard_order, "keep the standard order (no randomisation)");
    sub->add_option("-o,--out", out, "output CSV (default: standard output)");
  };
  std::size_t runs = 12;
  auto* pb = app.add_subcommand("pb",
                                "Plackett-Burman screening design (12, 20 or 24 runs); "
                                "unused columns become dummy factors");
  pb->add_option("-n,--runs", runs, "12, 20 or 24")->capture_default_str();
  common(pb);
  std::vector<std::string> generators;
  auto* fact = app.add_subcommand("factorial",
                                  "two-level full factorial, or a 2^(k-p) fraction "
                                  "with --generator");
  fact->add_option("-g,--generator", generators,
                   "extra factor as a product of base-factor letters, e.g. ABC or -AB (repeat)");
  common(fact);
  std::string ccd_type = "circumscribed";
  double alpha = 0.0;
  auto* ccd = app.add_subcommand("ccd", "central composite design");
  ccd->add_option("-t,--type", ccd_type, "circumscribed | inscribed | face_centred")
      ->capture_default_str();
  ccd->add_option("-a,--alpha", alpha,
                  "axial distance (default: rotatable (2^k)^(1/4); 1 for face_centred)");
  common(ccd);
  auto* bbd = app.add_subcommand("bbd", "Box-Behnken design (3 to 5 factors)");
  common(bbd);

  CLI11_PARSE(app, argc, argv);
  try {
    std::vector<Factor> factors;
    for (const auto& s : factor_specs) factors.push_back(tools::parse_factor_spec(s));
    std::optional<Design> d;
    if (app.got_subcommand(pb)) {
      d = plackett_burman(runs, factors, centre);
    } else if (app.got_subcommand(fact)) {
      d = generators.empty() ? full_factorial(factors, centre)
                             : fractional_factorial(factors, generators, centre);
    } else if (app.got_subcommand(ccd)) {
      const auto t = composite_type_from_string(ccd_type);
      if (!t)
        throw std::invalid_argument("--type must be circumscribed, inscribed or face_centred");
      d = central_composite(factors, *t, centre,
                            alpha > 0.0 ? std::optional<double>(alpha) : std::nullopt);
    } else {
      d = box_behnken(factors, centre);
    }
    if (!standard_order) d->randomise(seed);
    if (out.empty()) {
      write_design_csv(*d, std::cout);
    } else {
      write_design_csv(*d, std::filesystem::path(out));
      std::cerr << "wrote " << d->run_count() << " runs to " << out << "\n";
    }
  } catch (const std::exception& e) {
    std::cerr << "doe: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
