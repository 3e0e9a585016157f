#include "recording.h"

#include <stdexcept>

#include "diagnosis/recording_set.h"

namespace seedsim::scenario {

namespace {

diag::Kind kind_of(const std::string& k) {
  for (diag::Kind x :
       {diag::Kind::compression, diag::Kind::drop, diag::Kind::slide, diag::Kind::repose})
    if (k == diag::to_string(x)) return x;
  throw std::invalid_argument("recording kind '" + k + "' is not in FORMAT.md");
}

/// SI factor of a column's unit (the part after the last underscore; FORMAT.md's units).
double si_factor(const std::string& column) {
  const std::string unit = column.substr(column.rfind('_') + 1);
  if (unit == "s" || unit == "m" || unit == "N" || unit == "deg") return 1.0;
  if (unit == "ms" || unit == "mm") return 1e-3;
  if (unit == "gf") return 9.80665e-3;
  throw std::invalid_argument("column '" + column + "': unit not in FORMAT.md");
}

}  // namespace

// The scenarios fill rows in the units of their column names; the one data model of a
// recording set (src/diagnosis/recording_set.h, library seedsim_recording) holds SI vectors and
// writes every set the project writes. This converts and hands over; a key or column the
// format does not know for the kind is a programming error here, not a silent drop.
void RecordingSet::write(const std::filesystem::path& dir) const {
  diag::RecordingSet d;
  d.name = name;
  d.seed = seed;
  d.seed_mass_g = seed_mass_g;
  d.soil_moisture_percent = soil_moisture_percent;
  for (const Recording& r : recordings) {
    diag::Recording x;
    x.kind = kind_of(r.kind);
    x.file = r.file;
    x.comments = r.comments;
    for (const auto& [k, v] : r.keys) {
      const double val = std::holds_alternative<std::int64_t>(v)
                             ? static_cast<double>(std::get<std::int64_t>(v))
                             : std::get<double>(v);
      if (k == "trial")
        x.trial = static_cast<int>(val);
      else if (double* field = diag::numeric_key(x, k))
        *field = val;
      else
        throw std::invalid_argument("recording key '" + k + "' is not in FORMAT.md");
    }
    for (std::size_t j = 0; j < r.columns.size(); ++j) {
      const std::string& c = r.columns[j];
      const std::string q = c == "trial" ? c : c.substr(0, c.rfind('_'));
      std::vector<double>* dst = nullptr;
      if (q == "time") dst = &x.time;
      if (q == "displacement") dst = &x.displacement;
      if (q == "force") dst = &x.force;
      if (q == "x") dst = &x.x;
      if (q == "z") dst = &x.z;
      if (q == "slip_angle" || q == "angle") dst = &x.angle_deg;
      if (q == "trial") {
        for (const auto& row : r.rows) x.trials.push_back(static_cast<int>(row.at(j)));
        continue;
      }
      if (!dst) throw std::invalid_argument("column '" + c + "' is not in FORMAT.md");
      const double f = si_factor(c);
      for (const auto& row : r.rows) dst->push_back(row.at(j) * f);
    }
    d.recordings.push_back(std::move(x));
  }
  diag::write_recording_set(dir, d,
                            "Written by seedsim " SEEDSIM_VERSION
                            " (a simulated experiment); format: ../shared/recordings/FORMAT.md");
}

}  // namespace seedsim::scenario
