#include "slide_output.h"

#include <cmath>
#include <cstdio>

#include "io/plot.h"

namespace seedsim::slide {

namespace {
const char* layer_name(Layer l) {
  return l == Layer::plane ? "plane" : "bed";
}
nlohmann::ordered_json number_or_null(double v) {
  return std::isnan(v) ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(v);
}
}  // namespace

nlohmann::ordered_json summary_json(const SlideSpec& spec, const SlideRun& run,
                                    const SummaryInfo& info) {
  nlohmann::ordered_json j;
  const auto [mean, sd] = slip_statistics(run.trials());
  j["scenario"] = "slide";
  j["preset"] = info.preset;
  j["params"] = info.params;
  j["contacts"] = info.contacts;
  j["seed_shape"] = info.seed_shape;
  j["layer"] = layer_name(spec.layer);
  j["slip_angle_deg"] = number_or_null(mean);
  j["slip_angle_sd_deg"] = sd;
  nlohmann::ordered_json trials = nlohmann::ordered_json::array();
  int slipped = 0;
  for (const TrialResult& t : run.trials()) {
    trials.push_back(number_or_null(t.slip_angle_deg));
    slipped += t.slipped ? 1 : 0;
  }
  j["slip_angle_trials_deg"] = trials;
  j["trials"] = run.trials().size();
  j["trials_slipped"] = slipped;
  j["atan_mu_s_deg"] = std::atan(info.mu_s) * 180.0 / M_PI;
  j["tilt_rate_deg_s"] = spec.tilt_rate_deg_s;
  j["max_tilt_deg"] = spec.max_tilt_deg;
  j["onset_speed_mm_s"] = 1e3 * spec.onset_speed;
  j["onset_distance_mm"] = 1e3 * spec.onset_distance;
  j["onset_definition"] =
      "tilt at t_on, where the seed's down-slope velocity relative to the tray has stayed above "
      "onset_speed_mm_s since t_on without interruption and its down-slope travel relative to "
      "the tray since the tilt began has reached onset_distance_mm";
  j["layer_particles"] = run.layer_particles();
  j["dt_s"] = info.dt;
  j["steps"] = info.steps;
  j["wall_time_s"] = info.wall_seconds;
  return j;
}

void write_travel_png(const std::filesystem::path& path, const SlideSpec& spec, const SlideRun& run,
                      const SummaryInfo& info) {
  io::PlotSpec p;
  p.title = "inclined slide (" + info.contacts + ", " + info.params + ", " +
            layer_name(spec.layer) + " layer)";
  p.x_label = "tilt (deg)";
  p.y_label = "seed travel down the slope, relative to the tray (mm)";
  double top = 2.0 * 1e3 * spec.onset_distance;
  int k = 1;
  for (const TrialResult& t : run.trials()) {
    io::Series s;
    char label[96];
    if (t.slipped)
      std::snprintf(label, sizeof label, "trial %d: slips at %.2f deg", k, t.slip_angle_deg);
    else
      std::snprintf(label, sizeof label, "trial %d: no slip", k);
    s.label = label;
    s.x = t.tilt_deg;
    s.y = t.travel_mm;
    p.series.push_back(s);
    ++k;
  }
  const double atan_mu = std::atan(info.mu_s) * 180.0 / M_PI;
  char ref[64];
  std::snprintf(ref, sizeof ref, "atan(mu_s) = %.2f deg", atan_mu);
  p.series.push_back({ref, {atan_mu, atan_mu}, {0.0, top}, io::Series::Style::Line});
  p.y_range = std::pair{-0.1 * top, top};
  io::write_plot_png(path, p);
}

scenario::RecordingSet recording_set(const SlideSpec& spec, const SlideRun& run,
                                     scenario::RecordingSet set) {
  scenario::Recording r;
  r.kind = "slide";
  r.file = "slide.csv";
  r.keys = {{"tilt_rate_deg_s", spec.tilt_rate_deg_s}};
  r.columns = {"trial", "slip_angle_deg"};
  r.comments.push_back("simulated by seedsim (scenarios/slide); onset: see scenarios/README.md");
  int k = 1;
  for (const TrialResult& t : run.trials()) {
    if (t.slipped)
      r.rows.push_back({static_cast<double>(k), t.slip_angle_deg});
    else
      r.comments.push_back("trial " + std::to_string(k) + ": no slip up to " +
                           std::to_string(spec.max_tilt_deg) + " deg");
    ++k;
  }
  set.recordings.push_back(r);
  return set;
}

}  // namespace seedsim::slide
