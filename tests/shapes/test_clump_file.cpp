// The clump file: round trip, the shipped clumps, and errors with a line number.
#include <gtest/gtest.h>

#include <fstream>
#include <vector>

#include "common/error.h"
#include "shapes/clump.h"
#include "shapes/sha256.h"

using namespace seedsim::shapes;

namespace {

std::filesystem::path tmp(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / "seedsim_shapes_tests";
  std::filesystem::create_directories(dir);
  return dir / name;
}

Clump sample_clump() {
  Clump c;
  c.name = "test \"seed\"";
  c.method = "optimized";
  c.spheres = {{{1e-3, -2e-3, 0.5e-3}, 1.25e-3}, {{-1.0 / 3.0 * 1e-3, 0, 0}, 0.7e-3}};
  c.mass = 0.31e-3;
  c.density = 1221.234567890123;
  c.volume = c.mass / c.density;
  c.principal_moments = {2.9e-9, 1.5e-9, 3.7e-9};
  c.rotation_mesh_to_body << 0, 1, 0, -1, 0, 0, 0, 0, 1;
  c.com_in_mesh_frame = {1e-4, 2e-4, -3e-4};
  c.source_mesh = "meshes/horse_tooth.stl";
  c.source_sha256 = std::string(64, 'a');
  c.source_unit = "mm";
  c.fidelity.sphere_count = 2;
  c.fidelity.volume_error = -0.0227;
  c.fidelity.mesh_bbox = {8.22e-3, 12.21e-3, 4.83e-3};
  return c;
}

std::string error_of(const std::filesystem::path& p) {
  try {
    read_clump_file(p);
  } catch (const seedsim::InputError& e) {
    return e.what();
  }
  return "";
}

// Writes the sample clump, replaces the first line starting with `from` by `to`.
std::filesystem::path edited(const std::string& name, const std::string& from,
                             const std::string& to) {
  const auto p = tmp(name);
  write_clump_file(p, sample_clump());
  std::ifstream in(p);
  std::string text, line;
  bool done = false;
  while (std::getline(in, line)) {
    if (!done && line.rfind(from, 0) == 0) {
      line = to;
      done = true;
    }
    text += line + "\n";
  }
  in.close();
  std::ofstream(p) << text;
  return p;
}

}  // namespace

TEST(ShapesClumpFile, RoundTripIsExact) {
  const auto p = tmp("roundtrip.clump.toml");
  const Clump a = sample_clump();
  write_clump_file(p, a);
  const Clump b = read_clump_file(p);
  EXPECT_EQ(b.name, a.name);
  ASSERT_EQ(b.spheres.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(b.spheres[i].center, a.spheres[i].center);
    EXPECT_EQ(b.spheres[i].radius, a.spheres[i].radius);
  }
  EXPECT_EQ(b.mass, a.mass);
  EXPECT_EQ(b.density, a.density);
  EXPECT_EQ(b.principal_moments, a.principal_moments);
  EXPECT_EQ(b.rotation_mesh_to_body, a.rotation_mesh_to_body);
  EXPECT_EQ(b.com_in_mesh_frame, a.com_in_mesh_frame);
  EXPECT_EQ(b.source_sha256, a.source_sha256);
  EXPECT_EQ(b.fidelity.volume_error, a.fidelity.volume_error);
  EXPECT_EQ(b.fidelity.mesh_bbox, a.fidelity.mesh_bbox);
}

TEST(ShapesClumpFile, ErrorsNameTheLine) {
  // The radius of the second sphere is the last line of the file.
  const auto neg = tmp("neg.clump.toml");
  write_clump_file(neg, sample_clump());
  {
    std::ifstream in(neg);
    std::string text, line;
    std::vector<std::string> all;
    while (std::getline(in, line)) all.push_back(line);
    ASSERT_EQ(all.back().rfind("radius = ", 0), 0u);
    all.back() = "radius = -0.0007";
    for (const auto& l : all) text += l + "\n";
    in.close();
    std::ofstream(neg) << text;
  }
  const std::string e = error_of(neg);
  EXPECT_NE(e.find("spheres[1].radius' must be positive"), std::string::npos) << e;
  std::ifstream in(neg);
  std::size_t lines = 0;
  for (std::string l; std::getline(in, l);) ++lines;
  EXPECT_NE(e.find(neg.string() + ":" + std::to_string(lines) + ":"), std::string::npos) << e;

  const std::string bad_toml = error_of(edited("bad.clump.toml", "mass =", "mass = = 3"));
  EXPECT_NE(bad_toml.find("not valid TOML"), std::string::npos) << bad_toml;
  EXPECT_NE(bad_toml.find(".toml:"), std::string::npos) << bad_toml;

  const std::string no_mass = error_of(edited("nomass.clump.toml", "mass =", "masse = 1.0"));
  EXPECT_NE(no_mass.find("missing key 'body.mass'"), std::string::npos) << no_mass;

  const std::string rot =
      error_of(edited("rot.clump.toml", "  [0.0, 1.0, 0.0],", "  [0.0, 2.0, 0.0],"));
  EXPECT_NE(rot.find("not a proper rotation"), std::string::npos) << rot;

  const std::string fmt = error_of(edited("fmt.clump.toml", "format =", "format = \"other\""));
  EXPECT_NE(fmt.find("not a clump file"), std::string::npos) << fmt;

  const auto empty = tmp("empty.clump.toml");
  { std::ofstream(empty).flush(); }
  EXPECT_NE(error_of(empty).find("not a clump file"), std::string::npos) << error_of(empty);
  EXPECT_NE(error_of(tmp("nope.clump.toml")).find("cannot open"), std::string::npos);
}

TEST(ShapesClumpFile, Sha256KnownAnswers) {
  // FIPS 180-4 examples.
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
}

TEST(ShapesClumpFile, ShippedClumpsLoadAndMatchTheirMeshes) {
  const std::filesystem::path dir = std::filesystem::path(SEEDSIM_SOURCE_DIR) / "meshes";
  int found = 0;
  for (const char* name : {"horse_tooth", "truncated_pyramid", "ellipsoid_cone", "spheroid",
                           "soil_sphere", "soil_cylinder", "soil_tetrahedron"}) {
    SCOPED_TRACE(name);
    const auto file = dir / (std::string(name) + ".clump.toml");
    ASSERT_TRUE(std::filesystem::exists(file));
    const Clump c = read_clump_file(file);
    ++found;
    EXPECT_EQ(c.source_sha256, sha256_file(dir / (std::string(name) + ".stl")));
    EXPECT_GT(c.mass, 0);
    EXPECT_EQ(static_cast<int>(c.spheres.size()), c.fidelity.sphere_count);
    if (std::string(name).rfind("soil", 0) != 0) {
      EXPECT_NEAR(c.mass, 0.31e-3, 1e-12);
      EXPECT_EQ(c.spheres.size(), 20u);
    }
  }
  EXPECT_EQ(found, 7);
}
