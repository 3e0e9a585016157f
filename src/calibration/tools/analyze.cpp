// analyze: fit a design file's response, print the ANOVA, draw the figures, and (with
// --target) report the family of parameter sets that hit the target and the one chosen.
#include <CLI/CLI.hpp>
#include <fstream>
#include <iostream>

#include "calibration/design.h"
#include "calibration/design_csv.h"
#include "calibration/model.h"
#include "calibration/optimise.h"
#include "calibration/plots.h"
#include "calibration/report.h"
#include "tool_common.h"

using namespace seedsim::calibration;

int main(int argc, char** argv) {
  CLI::App app{
      "analyze - least-squares model, Type III ANOVA, Pareto and contour PNGs, and the\n"
      "family of parameter sets that reach a target response, for a design CSV file."};
  std::string design_file, response, model = "auto", factors_arg, json_out, text_out, pareto_out,
                                     contour_prefix, family_csv, criterion = "centre",
                                     second_response;
  double confidence = 0.95;
  std::optional<double> target, second_target;
  app.add_option("design", design_file, "design CSV with a response column")->required();
  app.add_option("-r,--response", response, "response column (default: the only one)");
  app.add_option("-m,--model", model,
                 "linear | interaction | quadratic | auto (linear for "
                 "screening and factorial designs, quadratic otherwise)")
      ->capture_default_str();
  app.add_option("--factors", factors_arg,
                 "comma-separated model factors (default: all non-dummy)");
  app.add_option("--confidence", confidence, "confidence level of the intervals")
      ->capture_default_str();
  app.add_option("--text", text_out, "write the text report here too");
  app.add_option("--json", json_out, "write the JSON report");
  app.add_option("--pareto", pareto_out, "Pareto chart of standardised effects (PNG)");
  app.add_option("--contour-prefix", contour_prefix,
                 "contour PNGs <prefix>_<x>_<y>.png for every pair of model factors");
  app.add_option("-t,--target", target, "target response: report the parameter sets that hit it");
  app.add_option("--criterion", criterion,
                 "choose one set by: centre (closest to the design "
                 "centre) | second (second response nearest its target)")
      ->capture_default_str();
  app.add_option("--second-response", second_response, "second response column (criterion second)");
  app.add_option("--second-target", second_target, "its target value");
  app.add_option("--family-csv", family_csv, "write the sampled family (actual units) as CSV");
  CLI11_PARSE(app, argc, argv);

  try {
    const Design d = read_design_csv(design_file);
    if (response.empty()) {
      if (d.responses().size() != 1) {
        throw std::invalid_argument("the design has " + std::to_string(d.responses().size()) +
                                    " response columns; name one with --response");
      }
      response = d.responses().front().name;
    }
    std::vector<std::size_t> mf;
    if (factors_arg.empty()) {
      mf = d.real_factors();
    } else {
      for (const auto& n : tools::split_list(factors_arg, ',')) {
        const auto idx = d.factor_index(n);
        if (!idx) throw std::invalid_argument("--factors: no factor '" + n + "' in " + design_file);
        mf.push_back(*idx);
      }
    }
    ModelSpec::Order order = ModelSpec::Order::quadratic;
    if (model == "auto") {
      if (d.kind() == "plackett_burman" || d.kind() == "full_factorial" ||
          d.kind() == "fractional_factorial") {
        order = ModelSpec::Order::linear;
      }
    } else {
      const auto o = model_order_from_string(model);
      if (!o) throw std::invalid_argument("--model must be linear, interaction, quadratic or auto");
      order = *o;
    }
    const LinearModelFit fit(d, response, ModelSpec::make(d.factor_count(), mf, order), confidence);
    std::string report = anova_text(fit);
    nlohmann::json j = fit_json(fit);

    std::optional<Selection> sel;
    if (target) {
      const Region region = design_region(fit);
      const TargetFamily fam = target_family(fit, *target, region);
      std::optional<LinearModelFit> second;
      Score score = centre_distance_score(fit);
      std::string crit_text = "distance to the design centre";
      if (criterion == "second") {
        if (second_response.empty() || !second_target) {
          throw std::invalid_argument(
              "--criterion second needs --second-response and --second-target");
        }
        second.emplace(d, second_response, ModelSpec::make(d.factor_count(), mf, order),
                       confidence);
        score = second_response_score(*second, *second_target);
        crit_text = second_response + " nearest " + std::to_string(*second_target);
      } else if (criterion != "centre") {
        throw std::invalid_argument("--criterion must be centre or second");
      }
      if (!fam.points.empty()) sel = select_on_family(fit, fam, region, score);
      report += "\n" + family_text(fit, fam, sel, crit_text);
      j["family"] = family_json(fit, fam, sel, crit_text);
      if (!family_csv.empty()) {
        std::ofstream f(family_csv);
        if (!f) throw std::runtime_error(family_csv + ": cannot open for writing");
        for (std::size_t i = 0; i < mf.size(); ++i) {
          f << (i ? "," : "") << d.factors()[mf[i]].name << " [" << d.factors()[mf[i]].unit << "]";
        }
        f << "," << response << "\n";
        f.precision(10);
        for (const FamilyPoint& p : fam.points) {
          for (std::size_t i = 0; i < mf.size(); ++i)
            f << (i ? "," : "") << p.actual(static_cast<Eigen::Index>(mf[i]));
          f << "," << p.predicted << "\n";
        }
      }
    }
    std::cout << report;
    if (!text_out.empty()) {
      std::ofstream f(text_out);
      if (!f) throw std::runtime_error(text_out + ": cannot open for writing");
      f << report;
    }
    if (!json_out.empty()) {
      std::ofstream f(json_out);
      if (!f) throw std::runtime_error(json_out + ": cannot open for writing");
      f << j.dump(2) << "\n";
    }
    if (!pareto_out.empty()) plot_pareto(fit, pareto_out);
    if (!contour_prefix.empty()) {
      for (std::size_t a = 0; a < mf.size(); ++a) {
        for (std::size_t b = a + 1; b < mf.size(); ++b) {
          ContourOptions o;
          o.x_factor = mf[a];
          o.y_factor = mf[b];
          o.target = target;
          // Slice through the chosen set, so the marked point lies on the drawn target line.
          if (sel) {
            o.hold = sel->point.coded;
            o.selected = sel->point.coded;
          }
          plot_contour(fit,
                       contour_prefix + "_" + d.factors()[mf[a]].name + "_" +
                           d.factors()[mf[b]].name + ".png",
                       o);
        }
      }
    }
  } catch (const std::exception& e) {
    std::cerr << "analyze: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
