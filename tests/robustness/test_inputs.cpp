// Every reader of user input against the inputs instruments, spreadsheets and other locales
// produce (issue 8): a decimal comma, a byte-order mark, CRLF line ends, units the tool does not
// know, NaN and infinite values, duplicate keys, physically impossible parameters. Each case
// either reads correctly (a BOM, CRLF: harmless encodings, read as if absent) or fails with one
// seedsim::InputError naming the file, the line (and column where it applies) and what was
// expected. One test per reader and case.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "calibration/design_csv.h"
#include "common/error.h"
#include "config.h"
#include "diagnosis/recording_set.h"
#include "params.h"
#include "shapes/clump.h"
#include "shapes/mesh_io.h"

namespace seedsim::test {
namespace {

namespace fs = std::filesystem;

const std::string kBom = "\xEF\xBB\xBF";

fs::path temp_file(const std::string& name, const std::string& text) {
  const fs::path dir = fs::temp_directory_path() / "seedsim-robustness-inputs";
  fs::create_directories(dir);
  const fs::path p = dir / name;
  std::ofstream(p, std::ios::binary) << text;
  return p;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string crlf(const std::string& text) {
  std::string out;
  for (const char c : text) {
    if (c == '\n') out += '\r';
    out += c;
  }
  return out;
}

/// Replaces the first occurrence of `from` (which must exist).
std::string replace(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << "'" << from << "' not in the text";
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

/// What an error must say: the file, the line (0: any), the column (0: not checked, -1: none),
/// and words of the sentence.
struct Expect {
  fs::path file;
  std::size_t line = 0;
  long column = 0;
  std::vector<std::string> words;
};

void expect_error(const std::function<void()>& read, const Expect& x) {
  try {
    read();
    ADD_FAILURE() << "no error; expected one naming " << x.file;
  } catch (const InputError& e) {
    const std::string m = e.what();
    if (std::getenv("SEEDSIM_SHOW_ERRORS")) std::printf("  %s\n", m.c_str());  // to read them
    EXPECT_EQ(e.file(), x.file) << m;
    if (x.line > 0) {
      EXPECT_EQ(e.line(), x.line) << m;
    }
    EXPECT_GT(e.line(), 0u) << m;
    if (x.column > 0) {
      EXPECT_EQ(e.column(), static_cast<std::size_t>(x.column)) << m;
    } else if (x.column < 0) {
      EXPECT_EQ(e.column(), 0u) << m;
    }
    EXPECT_EQ(m.rfind(x.file.string() + ":" + std::to_string(e.line()), 0), 0u) << m;
    for (const std::string& w : x.words) EXPECT_NE(m.find(w), std::string::npos) << w << " | " << m;
  }
}

// ================================================================================================
// Scenario configuration and parameter sets (scenarios/common/config.cpp, params.cpp): a user's
// --config file on top of the shipped drop_ci preset and the soil_25 parameter set.
// ================================================================================================

fs::path drop_preset() {
  return scenario::presets_dir() / "drop_ci.toml";
}

/// Loads the layers with `user` as the --config file, then reads the parameters as a scenario
/// does (materials and the five interactions).
scenario::SeedSoilParams load_params(const fs::path& user) {
  scenario::Config c = scenario::Config::load(drop_preset(), user);
  return scenario::SeedSoilParams::read(c, 1200.0);
}

TEST(ConfigInput, DecimalCommaIsRefusedAtItsColumn) {
  const fs::path f = temp_file("comma.toml", "[seed_soil]\nrestitution = 0,5\n");
  expect_error([&] { load_params(f); }, {f, 2, 0, {}});
  try {
    load_params(f);
  } catch (const InputError& e) {
    EXPECT_GE(e.column(), 15u) << e.what();  // at or after "0"
    EXPECT_NE(std::string(e.what()).find("decimal comma"), std::string::npos) << e.what();
  }
}

TEST(ConfigInput, ByteOrderMarkIsReadAsAbsent) {
  const fs::path f = temp_file("bom.toml", kBom + "[seed_soil]\nrestitution = 0.4\n");
  EXPECT_DOUBLE_EQ(load_params(f).seed_soil.restitution, 0.4);
  const fs::path g = temp_file("bom_bad.toml", kBom + "[seed_soil]\nrestitution = 1.4\n");
  expect_error([&] { load_params(g); }, {g, 2, -1, {"seed_soil.restitution", "(0, 1]"}});
}

TEST(ConfigInput, CrlfLineEndsAreReadWithTheirLineNumbers) {
  const fs::path f = temp_file("crlf.toml", crlf("[seed_soil]\nrestitution = 0.4\n"));
  EXPECT_DOUBLE_EQ(load_params(f).seed_soil.restitution, 0.4);
  const fs::path g =
      temp_file("crlf_bad.toml", crlf("# comment\n[seed_soil]\nrestitution = -0.4\n"));
  expect_error([&] { load_params(g); }, {g, 3, -1, {"seed_soil.restitution", "(0, 1]"}});
}

TEST(ConfigInput, KeyWithAnUnknownUnitIsRefused) {
  // Units are part of key names (height_mm); a key in inches is no key the tool knows.
  const fs::path f = temp_file("unit.toml", "[drop]\nheight_in = 0.8\n");
  expect_error([&] { load_params(f); }, {f, 2, -1, {"unknown key 'drop.height_in'"}});
}

TEST(ConfigInput, NanAndInfinityAreRefused) {
  const fs::path f = temp_file("nan.toml", "[materials.soil]\nshear_modulus = nan\n");
  expect_error([&] { load_params(f); }, {f, 2, -1, {"materials.soil.shear_modulus", "nan"}});
  const fs::path g = temp_file("inf.toml", "[materials.soil]\ndensity = inf\n");
  expect_error([&] { load_params(g); }, {g, 2, -1, {"materials.soil.density", "inf"}});
  // A key read without a range (a signed force) must still be finite.
  const fs::path h = temp_file("nan_f0.toml", "[seed_soil]\npull_off_force = -nan\n");
  expect_error([&] { load_params(h); }, {h, 2, -1, {"seed_soil.pull_off_force", "finite"}});
}

TEST(ConfigInput, DuplicateKeysAreRefused) {
  const fs::path f = temp_file("dup.toml", "[seed_soil]\nrestitution = 0.4\nrestitution = 0.5\n");
  expect_error([&] { load_params(f); }, {f, 3, 0, {"restitution"}});
  const fs::path g = temp_file(
      "dup_table.toml", "[seed_soil]\nrestitution = 0.4\n[seed_soil]\nstatic_friction = 1\n");
  expect_error([&] { load_params(g); }, {g, 3, 0, {"seed_soil"}});
}

TEST(ConfigInput, NegativeModulusIsRefused) {
  const fs::path f = temp_file("modulus.toml", "[materials.soil]\nshear_modulus = -1e7\n");
  expect_error([&] { load_params(f); },
               {f, 2, -1, {"materials.soil.shear_modulus' = -1e+07", "must be > 0"}});
}

TEST(ConfigInput, PoissonRatioOutsideItsRangeIsRefused) {
  for (const char* v : {"0.5", "-1.0", "0.7"}) {
    const fs::path f =
        temp_file("poisson.toml", std::string("[materials.seed]\npoisson_ratio = ") + v + "\n");
    expect_error([&] { load_params(f); },
                 {f, 2, -1, {"materials.seed.poisson_ratio", "must be in (-1, 0.5)"}});
  }
}

TEST(ConfigInput, RestitutionOutsideItsRangeIsRefused) {
  for (const char* v : {"0.0", "1.01", "-0.5"}) {
    const fs::path f =
        temp_file("restitution.toml", std::string("[soil_soil]\nrestitution = ") + v + "\n");
    expect_error([&] { load_params(f); },
                 {f, 2, -1, {"soil_soil.restitution", "must be in (0, 1]"}});
  }
  const fs::path ok = temp_file("restitution_1.toml", "[soil_soil]\nrestitution = 1.0\n");
  EXPECT_DOUBLE_EQ(load_params(ok).soil_soil.restitution, 1.0);
}

TEST(ConfigInput, PlasticityRatioOutsideItsRangeIsRefused) {
  for (const char* v : {"1.0", "-0.1", "2"}) {
    const fs::path f =
        temp_file("plasticity.toml", std::string("[seed_soil]\nplasticity_ratio = ") + v + "\n");
    expect_error([&] { load_params(f); },
                 {f, 2, -1, {"seed_soil.plasticity_ratio", "must be in [0, 1)"}});
  }
}

TEST(ConfigInput, OverrideWithDecimalCommaOrNanIsRefused) {
  for (const char* v : {"seed_soil.restitution=0,5", "seed_soil.restitution=nan"}) {
    try {
      scenario::Config c = scenario::Config::load(drop_preset(), {}, {}, {v});
      (void)scenario::SeedSoilParams::read(c, 1200.0);
      ADD_FAILURE() << v << " accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), "--set") << e.what();
      EXPECT_NE(std::string(e.what()).find("seed_soil.restitution"), std::string::npos) << e.what();
    }
  }
}

TEST(ConfigInput, ParameterSetFileWithErrorsNamesThatFile) {
  // The parameter set itself (layer 1) from a user's path: an impossible value is reported at
  // its line there.
  std::string set = slurp(scenario::presets_dir() / "soil_25.toml");
  std::istringstream lines(set);
  std::string line;
  std::size_t n = 0, at = 0;
  bool in_soil = false;
  while (std::getline(lines, line)) {
    ++n;
    if (line.rfind("[materials.soil]", 0) == 0) in_soil = true;
    if (in_soil && line.rfind("poisson_ratio", 0) == 0) {
      at = n;
      break;
    }
  }
  ASSERT_GT(at, 0u);
  std::istringstream again(set);
  std::string out;
  n = 0;
  while (std::getline(again, line)) {
    ++n;
    out += (n == at ? std::string("poisson_ratio = 0.55") : line) + "\n";
  }
  const fs::path f = temp_file("my_set.toml", out);
  const fs::path user = temp_file("uses_set.toml", "params = \"" + f.string() + "\"\n");
  expect_error([&] { load_params(user); },
               {f, at, -1, {"materials.soil.poisson_ratio", "(-1, 0.5)"}});
}

// ================================================================================================
// Clump files (shapes/clump_file.cpp), mutations of the shipped soil_sphere clump.
// ================================================================================================

std::string clump_text() {
  return slurp(scenario::meshes_dir() / "soil_sphere.clump.toml");
}

std::size_t line_of(const std::string& text, const std::string& what) {
  const auto at = text.find(what);
  return at == std::string::npos
             ? 0
             : 1 + static_cast<std::size_t>(
                       std::count(text.begin(), text.begin() + static_cast<long>(at), '\n'));
}

std::string radius_line(const std::string& text) {
  const auto at = text.find("radius = ");
  return text.substr(at, text.find('\n', at) - at);
}

TEST(ClumpInput, DecimalCommaIsRefusedAtItsColumn) {
  const std::string t = clump_text();
  const std::string bad = replace(t, radius_line(t), "radius = 0,001");
  const fs::path f = temp_file("comma.clump.toml", bad);
  expect_error([&] { shapes::read_clump_file(f); },
               {f, line_of(bad, "radius = 0,001"), 0, {"decimal comma"}});
}

TEST(ClumpInput, ByteOrderMarkAndCrlfAreReadAsAbsent) {
  const shapes::Clump ref =
      shapes::read_clump_file(scenario::meshes_dir() / "soil_sphere.clump.toml");
  for (const std::string& text :
       {kBom + clump_text(), crlf(clump_text()), kBom + crlf(clump_text())}) {
    const fs::path f = temp_file("enc.clump.toml", text);
    const shapes::Clump c = shapes::read_clump_file(f);
    ASSERT_EQ(c.spheres.size(), ref.spheres.size());
    EXPECT_EQ(c.spheres[0].radius, ref.spheres[0].radius);
    EXPECT_EQ(c.mass, ref.mass);
  }
  const std::string bad = crlf(replace(clump_text(), "mass = ", "mass = -"));
  const fs::path g = temp_file("crlf_bad.clump.toml", kBom + bad);
  expect_error([&] { shapes::read_clump_file(g); },
               {g, line_of(bad, "mass = -"), -1, {"body.mass", "positive"}});
}

TEST(ClumpInput, UnknownUnitIsRefused) {
  const std::string bad = replace(clump_text(), "unit = \"mm\"", "unit = \"inch\"");
  const fs::path f = temp_file("unit.clump.toml", bad);
  expect_error([&] { shapes::read_clump_file(f); },
               {f, line_of(bad, "unit = \"inch\""), -1, {"source.unit", "mm", "inch"}});
}

TEST(ClumpInput, NanAndInfinityAreRefused) {
  const std::string t = clump_text();
  for (const char* v : {"nan", "inf", "-inf"}) {
    const std::string bad = replace(t, radius_line(t), std::string("radius = ") + v);
    const fs::path f = temp_file("nan.clump.toml", bad);
    expect_error([&] { shapes::read_clump_file(f); },
                 {f, line_of(bad, std::string("radius = ") + v), -1, {"radius", "finite"}});
  }
  const std::string huge = replace(t, "sphere_count = 1", "sphere_count = 1e300");
  const fs::path g = temp_file("huge.clump.toml", huge);
  expect_error([&] { shapes::read_clump_file(g); },
               {g, line_of(huge, "sphere_count = 1e300"), -1, {"fidelity.sphere_count"}});
}

TEST(ClumpInput, DuplicateKeysAreRefused) {
  const std::string t = clump_text();
  const std::string bad = replace(t, "density = ", "density = 1000.0\ndensity = ");
  const fs::path f = temp_file("dup.clump.toml", bad);
  expect_error([&] { shapes::read_clump_file(f); },
               {f, line_of(bad, "density = 1000.0") + 1, 0, {"density"}});
}

TEST(ClumpInput, ImpossibleValuesAreRefused) {
  const std::string t = clump_text();
  const std::string neg = replace(t, radius_line(t), "radius = -0.001");
  const fs::path f = temp_file("neg.clump.toml", neg);
  expect_error([&] { shapes::read_clump_file(f); },
               {f, line_of(neg, "radius = -0.001"), -1, {"spheres[0].radius", "positive"}});
  const std::string dens = replace(t, "density = 2650.0", "density = 0.0");
  const fs::path g = temp_file("dens.clump.toml", dens);
  expect_error([&] { shapes::read_clump_file(g); },
               {g, line_of(dens, "density = 0.0"), -1, {"body.density", "positive"}});
}

// ================================================================================================
// Meshes (shapes/mesh_io.cpp through assimp): a unit cube as OBJ and ASCII STL.
// ================================================================================================

std::string cube_obj() {
  return "# unit cube\n"
         "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
         "f 1 4 3\nf 1 3 2\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\n"
         "f 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n";
}

shapes::ReadResult read_mm(const fs::path& p) {
  return shapes::read_mesh(p, {shapes::LengthUnit::millimetre, false});
}

TEST(MeshInput, ValidCubeReads) {
  const shapes::ReadResult r = read_mm(temp_file("cube.obj", cube_obj()));
  EXPECT_EQ(r.mesh.triangles.size(), 12u);
}

TEST(MeshInput, DecimalCommaIsRefusedAtItsLineAndColumn) {
  const std::string bad = replace(cube_obj(), "v 1 1 1", "v 1,0 1 1");
  const fs::path f = temp_file("comma.obj", bad);
  expect_error([&] { read_mm(f); }, {f, line_of(bad, "v 1,0"), 4, {"decimal comma"}});
  const std::string stl =
      "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n"
      "vertex 1,5 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid s\n";
  const fs::path g = temp_file("comma.stl", stl);
  expect_error([&] { read_mm(g); }, {g, 5, 9, {"decimal comma"}});
}

TEST(MeshInput, ByteOrderMarkAndCrlfAreReadAsAbsent) {
  for (const std::string& text : {kBom + cube_obj(), crlf(cube_obj()), kBom + crlf(cube_obj())}) {
    const shapes::ReadResult r = read_mm(temp_file("enc.obj", text));
    EXPECT_EQ(r.mesh.triangles.size(), 12u);
    EXPECT_EQ(r.mesh.vertices.size(), 8u);
  }
}

TEST(MeshInput, UnknownLengthUnitIsRefused) {
  try {
    (void)shapes::parse_length_unit("inch");
    ADD_FAILURE() << "inch accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("expected mm or m"), std::string::npos) << e.what();
  }
}

TEST(MeshInput, NanAndInfinityAreRefused) {
  for (const char* v : {"nan", "inf"}) {
    const std::string bad = replace(cube_obj(), "v 1 1 1", std::string("v 1 ") + v + " 1");
    const fs::path f = temp_file("nan.obj", bad);
    expect_error([&] { read_mm(f); }, {f, line_of(bad, std::string("v 1 ") + v), 0, {"finite"}});
  }
}

TEST(MeshInput, DuplicateFaceIsRefused) {
  const fs::path f = temp_file("dup.obj", cube_obj() + "f 1 4 3\n");
  try {
    read_mm(f);
    ADD_FAILURE() << "duplicate face accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), f) << e.what();
  }
}

TEST(MeshInput, FlatMeshIsRefused) {
  const std::string flat = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 3 2\n";
  const fs::path f = temp_file("flat.obj", flat);
  try {
    read_mm(f);
    ADD_FAILURE() << "flat mesh accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), f) << e.what();
  }
}

// Regression (tests/fuzz/corpus/mesh/regress_ply_no_end_header.bin): assimp's PLY reader did
// not return on a header whose end_header line was damaged; now refused before assimp.
TEST(MeshInput, PlyHeaderWithoutEndHeaderIsRefused) {
  const std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
      "property float z\nelement face 4\nproperty list uchar int vertex_indices\n"
      "e\x9d\x9dnd_header\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 1 2 3\n3 0 3 2\n";
  const fs::path f = temp_file("no_end_header.ply", ply);
  expect_error([&] { read_mm(f); }, {f, 1, -1, {"no 'end_header' line (the file has 17 lines)"}});
  const fs::path g = temp_file("not_ply.ply", "solid x\nendsolid x\n");
  expect_error([&] { read_mm(g); }, {g, 1, -1, {"not a PLY file"}});
}

// ================================================================================================
// Design files (src/calibration/design_csv.cpp).
// ================================================================================================

const std::string kDesign =
    "# seedsim design v1\n"
    "# kind: user\n"
    "# coded_limit: 1\n"
    "# factor: static_friction low=0.05 high=0.2\n"
    "run,std_order,point,static_friction [-],angle [deg]\n"
    "1,1,factorial,0.05,31.5\n"
    "2,2,factorial,0.2,\n";

calibration::Design parse(const std::string& text, const fs::path& name = "design.csv") {
  std::istringstream in(text);
  return calibration::parse_design_csv(in, name);
}

TEST(DesignInput, DecimalCommaIsRefusedWithAHint) {
  expect_error([&] { parse(replace(kDesign, "0.05,31.5", "0,05,31,5")); },
               {"design.csv", 6, -1, {"expected 5 columns, found 7", "decimal comma"}});
  expect_error([&] { parse(replace(kDesign, "low=0.05", "low=0,05")); },
               {"design.csv", 4, -1, {"low=0,05", "decimal comma"}});
  // A semicolon-separated export (the usual companion of a decimal comma).
  std::string semi = kDesign;
  for (auto& c : semi)
    if (c == ',') c = ';';
  expect_error([&] { parse(semi); }, {"design.csv", 5, -1, {"run,std_order,point", "';'"}});
}

TEST(DesignInput, ByteOrderMarkAndCrlfAreReadAsAbsent) {
  for (const std::string& text : {kBom + kDesign, crlf(kDesign), kBom + crlf(kDesign)}) {
    const calibration::Design d = parse(text);
    EXPECT_EQ(d.run_count(), 2u);
    EXPECT_EQ(d.factors().size(), 1u);
  }
  expect_error([&] { parse(kBom + crlf(replace(kDesign, "0.2,\n", "0.2,x\n"))); },
               {"design.csv", 7, 5, {"response 'angle [deg]'"}});
}

TEST(DesignInput, UnknownUnitIsRefusedAtItsColumn) {
  expect_error([&] { parse(replace(kDesign, "angle [deg]", "angle [grad]")); },
               {"design.csv", 5, 5, {"unknown unit 'grad'", "deg"}});
}

TEST(DesignInput, NanAndInfinityAreRefused) {
  expect_error([&] { parse(replace(kDesign, "0.05,31.5", "nan,31.5")); },
               {"design.csv", 6, 4, {"needs a number", "nan"}});
  expect_error([&] { parse(replace(kDesign, "0.05,31.5", "0.05,inf")); },
               {"design.csv", 6, 5, {"needs a number", "inf"}});
  expect_error([&] { parse(replace(kDesign, "high=0.2", "high=inf")); },
               {"design.csv", 4, -1, {"high=inf"}});
}

TEST(DesignInput, DuplicateKeysAreRefused) {
  expect_error([&] { parse(replace(kDesign, "# kind: user\n", "# kind: user\n# kind: ccd\n")); },
               {"design.csv", 3, -1, {"'kind'", "twice"}});
  expect_error(
      [&] {
        parse(replace(kDesign, "# coded_limit: 1\n", "# coded_limit: 1\n# coded_limit: 2\n"));
      },
      {"design.csv", 4, -1, {"'coded_limit'", "twice"}});
  expect_error(
      [&] {
        parse(replace(kDesign, "high=0.2\n", "high=0.2\n# factor: static_friction low=0 high=1\n"));
      },
      {"design.csv", 5, -1, {"declared twice"}});
  expect_error([&] { parse(replace(kDesign, "angle [deg]\n", "angle [deg],angle [deg]\n")); },
               {"design.csv", 5, 6, {"appears twice"}});
}

TEST(DesignInput, ImpossibleRangesAreRefused) {
  expect_error([&] { parse(replace(kDesign, "coded_limit: 1", "coded_limit: -1")); },
               {"design.csv", 3, -1, {"coded_limit must be a positive number"}});
  expect_error([&] { parse(replace(kDesign, "low=0.05 high=0.2", "low=0.2 high=0.05")); },
               {"design.csv", 4, -1, {"low < high"}});
}

TEST(DesignInput, ReadFromAFileNamesTheFile) {
  const fs::path f =
      temp_file("bad_design.csv", replace(kDesign, "factorial,0.2", "factorial,0.2x"));
  expect_error([&] { calibration::read_design_csv(f); }, {f, 7, 4, {"needs a number"}});
}

// ================================================================================================
// Recording sets (src/diagnosis/recording_set.cpp): experiment.toml and the CSVs of FORMAT.md.
// ================================================================================================

const std::string kManifest =
    "[experiment]\n"
    "name = \"lab day\"\n"
    "seed = \"horse_tooth\"\n"
    "\n"
    "[[recording]]\n"
    "kind = \"compression\"\n"
    "file = \"compression_1.csv\"\n"
    "trial = 1\n"
    "probe_speed_mm_s = 1.0\n"
    "max_depth_mm = 1.45\n";
const std::string kCompression =
    "# texture analyser export\n"
    "time_s,displacement_mm,force_gf\n"
    "0.000,0.000,0.02\n"
    "0.010,0.010,0.61\n";

/// A recording set folder with this manifest and compression_1.csv.
fs::path recording_set(const std::string& name, const std::string& manifest,
                       const std::string& csv) {
  const fs::path dir = fs::temp_directory_path() / "seedsim-robustness-inputs" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "experiment.toml", std::ios::binary) << manifest;
  std::ofstream(dir / "compression_1.csv", std::ios::binary) << csv;
  return dir;
}

diag::RecordingSet read_set(const fs::path& dir) {
  return diag::read_recording_set(dir);
}

TEST(RecordingInput, ValidSetReads) {
  const diag::RecordingSet s = read_set(recording_set("ok", kManifest, kCompression));
  ASSERT_EQ(s.recordings.size(), 1u);
  ASSERT_EQ(s.recordings[0].force.size(), 2u);
  EXPECT_DOUBLE_EQ(s.recordings[0].force[1], 0.61 * 9.80665e-3);
}

TEST(RecordingInput, DecimalCommaIsRefused) {
  // In a CSV a decimal comma splits a number into two cells: more cells than the header.
  const fs::path d = recording_set("comma", kManifest,
                                   replace(kCompression, "0.010,0.010,0.61", "0,010,0,010,0,61"));
  expect_error(
      [&] { read_set(d); },
      {d / "compression_1.csv", 4, -1, {"row has 6 cells, the header 3", "decimal comma"}});
  const fs::path e = recording_set("comma_toml", replace(kManifest, "1.45", "1,45"), kCompression);
  expect_error([&] { read_set(e); }, {e / "experiment.toml", 10, 0, {"decimal comma"}});
}

TEST(RecordingInput, ByteOrderMarkAndCrlfAreReadAsAbsent) {
  for (const std::string& csv :
       {kBom + kCompression, crlf(kCompression), kBom + crlf(kCompression)}) {
    const diag::RecordingSet s = read_set(recording_set("enc", kBom + crlf(kManifest), csv));
    ASSERT_EQ(s.recordings.size(), 1u);
    EXPECT_EQ(s.recordings[0].time.size(), 2u);
  }
  // The BOM in front of the header: the first column is still time_s.
  const fs::path d = recording_set("bom_bad", kManifest, kBom + replace(kCompression, "0.61", "x"));
  expect_error([&] { read_set(d); }, {d / "compression_1.csv", 4, 3, {"'x' is not a number"}});
}

TEST(RecordingInput, UnknownUnitIsRefusedAtItsColumn) {
  const fs::path d =
      recording_set("unit", kManifest, replace(kCompression, "force_gf", "force_lbf"));
  expect_error([&] { read_set(d); },
               {d / "compression_1.csv", 2, 3, {"unit 'lbf' is not one of N or gf"}});
}

TEST(RecordingInput, NanAndInfinityAreRefused) {
  const fs::path d = recording_set("nan", kManifest, replace(kCompression, "0.61", "nan"));
  expect_error([&] { read_set(d); }, {d / "compression_1.csv", 4, 3, {"'nan' is not a number"}});
  const fs::path e = recording_set("inf", replace(kManifest, "= 1.0", "= inf"), kCompression);
  expect_error([&] { read_set(e); },
               {e / "experiment.toml", 9, -1, {"probe_speed_mm_s", "finite"}});
}

TEST(RecordingInput, DuplicateKeysAndColumnsAreRefused) {
  const fs::path d = recording_set(
      "dup", replace(kManifest, "trial = 1\n", "trial = 1\ntrial = 2\n"), kCompression);
  expect_error([&] { read_set(d); }, {d / "experiment.toml", 9, 0, {"trial"}});
  const fs::path e = recording_set("dup_col", kManifest,
                                   replace(kCompression, "force_gf", "force_gf,force_N") + "");
  expect_error([&] { read_set(e); }, {e / "compression_1.csv", 2, 4, {"two columns for 'force'"}});
}

TEST(RecordingInput, ImpossibleValuesAreRefused) {
  const fs::path d = recording_set("neg", replace(kManifest, "= 1.0", "= -1.0"), kCompression);
  expect_error([&] { read_set(d); }, {d / "experiment.toml", 9, -1, {"must be positive"}});
  const fs::path e = recording_set("back", kManifest, kCompression + "0.005,0.02,0.7\n");
  expect_error([&] { read_set(e); }, {e / "compression_1.csv", 5, -1, {"time goes backwards"}});
}

}  // namespace
}  // namespace seedsim::test
