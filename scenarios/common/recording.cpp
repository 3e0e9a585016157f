#include "recording.h"

#include <sstream>

#include "common/toml_file.h"
#include "io/csv.h"
#include "run.h"

namespace seedsim::scenario {

void RecordingSet::write(const std::filesystem::path& dir) const {
  std::filesystem::create_directories(dir);
  std::ostringstream t;
  t << "# Written by seedsim " << SEEDSIM_VERSION
    << " (a simulated experiment); format: ../shared/recordings/FORMAT.md\n";
  t << "[experiment]\nname = " << toml_quoted(name) << "\nseed = " << toml_quoted(seed) << "\n";
  if (seed_mass_g > 0) t << "seed_mass_g = " << io::format_double(seed_mass_g) << "\n";
  if (soil_moisture_percent >= 0)
    t << "soil_moisture_percent = " << io::format_double(soil_moisture_percent) << "\n";
  for (const Recording& r : recordings) {
    t << "\n[[recording]]\nkind = " << toml_quoted(r.kind) << "\nfile = " << toml_quoted(r.file)
      << "\n";
    for (const auto& [k, v] : r.keys) {
      t << k << " = ";
      if (const auto* i = std::get_if<std::int64_t>(&v))
        t << *i;
      else
        t << io::format_double(std::get<double>(v));
      t << "\n";
    }
    io::CsvWriter csv(dir / r.file, r.columns, r.comments);
    for (const auto& row : r.rows) {
      std::vector<io::CsvWriter::Cell> cells(row.begin(), row.end());
      csv.row(cells);
    }
    csv.close();
  }
  write_text_atomic(dir / "experiment.toml", t.str());
}

}  // namespace seedsim::scenario
