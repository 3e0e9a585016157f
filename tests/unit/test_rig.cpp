// The single-contact rig (scenarios/rig, library seedsim_rig): its CSV numbers against the
// closed forms of eepa.md 4.3-4.5, and its refusal of impossible parameters.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "common/error.h"
#include "rig.h"

namespace seedsim::rig {
namespace {

RigInputs eepa_inputs() {
  RigInputs in;
  in.law = "eepa";
  in.contact = "sphere-wall";
  in.youngs_modulus = 10e6;
  in.poisson_ratio = 0.3;
  in.radius_mm = 1.0;
  in.plasticity_ratio = 0.6;
  in.surface_energy = 20.0;
  in.pull_off_force = -2e-3;
  in.path_mm = {0.0, 0.02, 0.003, 0.03, 0.0};  // load, unload into adhesion, reload past, off
  in.step_mm = 1e-5;
  return in;
}

struct CsvRow {
  double overlap, force;
  std::string branch;
  double delta_p, k_adh, stored, dissipated;
};

std::vector<CsvRow> read_csv(const std::filesystem::path& file) {
  std::ifstream is(file);
  std::string line;
  std::vector<CsvRow> rows;
  bool header = false;
  while (std::getline(is, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (!header) {
      EXPECT_EQ(line, "overlap_m,force_N,branch,delta_p_m,k_adh,stored_J,dissipated_J");
      header = true;
      continue;
    }
    std::stringstream ss(line);
    std::string cell[7];
    for (auto& c : cell) std::getline(ss, c, ',');
    rows.push_back({std::stod(cell[0]), std::stod(cell[1]), cell[2], std::stod(cell[3]),
                    std::stod(cell[4]), std::stod(cell[5]), std::stod(cell[6])});
  }
  return rows;
}

TEST(Rig, CsvOfALoadUnloadReloadPathMatchesTheClosedForms) {
  const RigInputs in = eepa_inputs();
  const RigResult r = run(in);
  const auto file = std::filesystem::temp_directory_path() /
                    ("seedsim_rig_test_" +
                     std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + ".csv");
  write_csv(file, r);
  const std::vector<CsvRow> rows = read_csv(file);
  std::filesystem::remove(file);
  ASSERT_EQ(rows.size(), r.rows.size());

  const double e_star = 10e6 / (1 - 0.09), r_star = 1e-3, n = 1.5, lam = 0.6, f0 = -2e-3;
  const double k1 = 4.0 / 3.0 * e_star * std::sqrt(r_star), k2 = k1 / (1 - lam);
  const double dmax = 20e-6, dp = std::pow(lam, 1 / n) * dmax;
  const double f_a = 1.5 * std::numbers::pi * 20.0 * std::sqrt(2 * r_star * dp);
  ASSERT_LT(f_a, 0.5 * k2 * std::pow(dp, n)) << "uncapped regime";
  const double dmin = std::pow(std::pow(dp, n) - f_a / k2, 1 / n);

  // 1. the first leg is the virgin loading curve f0 + k1 delta^n
  std::size_t k = 1;
  for (; k < rows.size() && rows[k].overlap < dmax * (1 - 1e-12); ++k) {
    ASSERT_EQ(rows[k].branch, "loading");
    ASSERT_NEAR(rows[k].force, f0 + k1 * std::pow(rows[k].overlap, n), 1e-12);
  }
  // 2. delta_p = lambda_p^(1/n) delta_max, and the unloading follows the k2 line
  ASSERT_LT(k, rows.size()) << "the path never reached delta_max";
  EXPECT_NEAR(rows[k].delta_p, dp, 1e-15);
  double f_lowest = 0.0;
  for (++k; k < rows.size() && rows[k].overlap > 3e-6 * (1 + 1e-12); ++k) {
    if (rows[k].branch == "unloading") {
      ASSERT_NEAR(rows[k].force, f0 + k2 * (std::pow(rows[k].overlap, n) - std::pow(dp, n)), 1e-12);
    } else {
      ASSERT_EQ(rows[k].branch, "adhesive");
      ASSERT_LT(rows[k].overlap, dmin * (1 + 1e-9));
    }
    f_lowest = std::min(f_lowest, rows[k].force);
  }
  ASSERT_LT(k, rows.size()) << "the path never came back to 3 um";
  // 3. the adhesive minimum f0 - F_a (sampled at 10 nm, so within slope * step)
  EXPECT_NEAR(f_lowest, f0 - f_a, 1.5 * k2 * std::sqrt(dmin) * 1e-8);
  EXPECT_GE(f_lowest, f0 - f_a - 1e-12) << "the sampled minimum cannot lie below the true one";
  // 4. reloading rejoins the k1 line and goes on to 30 um; then the contact ends
  bool rejoined = false;
  for (++k; k < rows.size() && rows[k].overlap < 30e-6 * (1 - 1e-12); ++k) {
    if (rows[k].branch == "loading") {
      rejoined = true;
      ASSERT_NEAR(rows[k].force, f0 + k1 * std::pow(rows[k].overlap, n), 1e-12);
    }
  }
  EXPECT_TRUE(rejoined);
  EXPECT_EQ(rows.back().branch, "none");
  EXPECT_EQ(rows.back().force, 0.0);
  EXPECT_GT(rows.back().dissipated, 0.0);
  EXPECT_EQ(rows.back().stored, 0.0);
  // stored energy at the first peak: k2 line integral from dp to dmax plus f0 dmax
  std::size_t peak = 0;
  while (peak < rows.size() && rows[peak].overlap < dmax * (1 - 1e-12)) ++peak;
  ASSERT_LT(peak, rows.size());
  const double stored = k2 * ((std::pow(dmax, n + 1) - std::pow(dp, n + 1)) / (n + 1) -
                              std::pow(dp, n) * (dmax - dp)) +
                        f0 * dmax;
  EXPECT_NEAR(rows[peak].stored, stored, 1e-9 * std::abs(stored));
}

TEST(Rig, DirectParametersGiveTheLinearThakurLoop) {
  RigInputs in;
  in.law = "eepa";
  in.k1 = 1e3;  // Thakur 2014: k1 = 1 kN/m, n = chi = 1
  in.k_adh = 500.0;
  in.plasticity_ratio = 0.5;
  in.pull_off_force = -1e-4;
  in.slope_exponent = 1.0;
  in.tensile_exponent = 1.0;
  in.path_mm = {0.0, 0.4, 0.0};
  in.step_mm = 1e-4;
  const RigResult r = run(in);
  // unloading from 0.4 mm: dp = 0.2 mm; k2 = 2 kN/m; delta_min: 2000 (d - 2e-4) = -500 d
  const double dmin = 2000.0 * 2e-4 / 2500.0;
  double f_lowest = 0.0;
  for (const RigRow& row : r.rows) f_lowest = std::min(f_lowest, row.force);
  EXPECT_NEAR(f_lowest, -1e-4 - 500.0 * dmin, 1e-12);
  EXPECT_NEAR(r.constants.k2, 2e3, 1e-12);
  // closed cycle: dissipated = loop area = (1/2) k1 dmax^2 - (1/2) k2 (dmax - dp)^2 + (1/2) 500
  // dmin^2 ...
  const double area = 0.5 * 1e3 * 0.16e-6 -
                      (0.5 * 2e3 * (0.4e-3 - 0.2e-3) * (0.4e-3 - 0.2e-3) -
                       0.5 * 2e3 * (0.2e-3 - dmin) * (0.2e-3 - dmin)) +
                      0.5 * 500.0 * dmin * dmin;
  EXPECT_NEAR(r.rows.back().dissipated, area, 1e-3 * area);
}

TEST(Rig, ImpossibleParametersAreRefusedNamingThem) {
  RigInputs in = eepa_inputs();
  in.plasticity_ratio = 1.0;
  try {
    run(in);
    FAIL() << "lambda_p = 1 was accepted";
  } catch (const ParameterError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("plasticity_ratio (--plasticity-ratio) = 1"), std::string::npos) << m;
  }
  in = eepa_inputs();
  in.youngs_modulus = -5e6;
  in.poisson_ratio = 0.7;
  const auto p = validate(in);
  ASSERT_EQ(p.size(), 2u);
  EXPECT_NE(p[0].find("youngs_modulus (--youngs-modulus) = -5e+06"), std::string::npos) << p[0];
  EXPECT_NE(p[1].find("poisson_ratio (--poisson-ratio) = 0.7"), std::string::npos) << p[1];
  in = eepa_inputs();
  in.law = "hertz-mindlin";
  const auto q = validate(in);  // EEPA-only keys with Hertz-Mindlin, one message each
  EXPECT_EQ(q.size(), 3u);
  EXPECT_NE(q[0].find("pull_off_force"), std::string::npos) << q[0];
  in = eepa_inputs();
  in.poisson_ratio_j = 0.6;
  in.youngs_modulus_j = 1e9;  // an elastic wall with an impossible nu
  const auto w = validate(in);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("poisson_ratio_j (--poisson-ratio-j)"), std::string::npos) << w[0];
  in = eepa_inputs();
  in.path_mm = {0.1};
  EXPECT_NE(validate(in).at(0).find("path_mm"), std::string::npos);
  EXPECT_THROW(parse_list("0,0.1,x", "path"), ParameterError);
  EXPECT_EQ(parse_list("0, 0.1,0.02", "path"), (std::vector<double>{0.0, 0.1, 0.02}));
}

TEST(Rig, TomlFileSuppliesTheParametersAndRefusesUnknownKeys) {
  const auto file = std::filesystem::temp_directory_path() / "seedsim_rig_test.toml";
  {
    std::ofstream os(file);
    os << "law = \"eepa\"\nplasticity_ratio = 0.6\nsurface_energy = 20\n"
          "pull_off_force = -2e-3\nyoungs_modulus = 10e6\npath_mm = [0, 0.02, 0]\n";
  }
  const RigInputs in = load_toml(file);
  EXPECT_EQ(in.plasticity_ratio, 0.6);
  EXPECT_EQ(in.surface_energy, 20.0);
  EXPECT_EQ(in.path_mm, (std::vector<double>{0.0, 0.02, 0.0}));
  {
    std::ofstream os(file);
    os << "law = \"eepa\"\nplasticity = 0.6\n";
  }
  try {
    load_toml(file);
    FAIL() << "unknown key accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown key 'plasticity'"), std::string::npos);
    EXPECT_EQ(e.line(), 2u);
  }
  std::filesystem::remove(file);
}

}  // namespace
}  // namespace seedsim::rig
