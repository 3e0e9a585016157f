// Reading meshes through assimp (OBJ, STL ASCII and binary, PLY), units, validation messages and
// repair.
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "common/error.h"
#include "shapes/mass_properties.h"
#include "shapes/mesh_io.h"
#include "shapes/parametric.h"

using namespace seedsim::shapes;

namespace {

std::filesystem::path tmp(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / "seedsim_shapes_tests";
  std::filesystem::create_directories(dir);
  return dir / name;
}

// The error text of reading `path`, or "" if it reads.
std::string read_error(const std::filesystem::path& path, bool repair = false) {
  try {
    read_mesh(path, {LengthUnit::millimetre, repair});
  } catch (const seedsim::InputError& e) {
    return e.what();
  }
  return "";
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

}  // namespace

TEST(ShapesMeshIo, EveryFormatReadsToTheSameVolumeInMillimetresAndMetres) {
  const TriMesh mm = make_ellipsoid(4.11, 6.105, 2.415, 24, 48);  // lengths in mm
  const double v_m3 = compute_mass_properties(mm).volume * 1e-9;
  const auto obj = tmp("e.obj"), stl_a = tmp("e_ascii.stl"), stl_b = tmp("e_bin.stl"),
             ply = tmp("e.ply");
  write_obj(obj, mm);
  write_stl_ascii(stl_a, mm);
  write_stl_binary(stl_b, mm);
  write_ply_ascii(ply, mm);
  for (const auto& p : {obj, stl_a, stl_b, ply}) {
    SCOPED_TRACE(p.string());
    const ReadResult r = read_mesh(p, {LengthUnit::millimetre, false});
    EXPECT_EQ(r.mesh.triangles.size(), mm.triangles.size());
    EXPECT_EQ(r.mesh.vertices.size(), mm.vertices.size());  // STL corners welded back
    EXPECT_NEAR(compute_mass_properties(r.mesh).volume, v_m3, 1e-6 * v_m3);  // float32 in STL
    const ReadResult in_m = read_mesh(p, {LengthUnit::metre, false});
    EXPECT_NEAR(compute_mass_properties(in_m.mesh).volume, v_m3 * 1e9, 1e-6 * v_m3 * 1e9);
  }
  EXPECT_EQ(parse_length_unit("mm"), LengthUnit::millimetre);
  EXPECT_EQ(parse_length_unit("metre"), LengthUnit::metre);
  EXPECT_THROW(parse_length_unit("inch"), std::invalid_argument);
}

TEST(ShapesMeshIo, MeshWithAHoleIsRefusedNamingTheOpenEdge) {
  TriMesh m = make_box({1, 2, 3});
  m.triangles.pop_back();
  const auto p = tmp("hole.obj");
  write_obj(p, m);
  const std::string e = read_error(p);
  EXPECT_TRUE(contains(e, p.string())) << e;
  EXPECT_TRUE(contains(e, "is open")) << e;
  EXPECT_TRUE(contains(e, "hole")) << e;
  EXPECT_TRUE(contains(e, "edge (")) << e;
  // Repair cannot invent the missing face.
  EXPECT_TRUE(contains(read_error(p, true), "is open"));
}

TEST(ShapesMeshIo, FlippedFaceIsRefusedAndRepairable) {
  TriMesh m = make_box({1, 2, 3});
  std::swap(m.triangles[3][1], m.triangles[3][2]);
  const auto p = tmp("flipped.obj");
  write_obj(p, m);
  const std::string e = read_error(p);
  EXPECT_TRUE(contains(e, "orientation is inconsistent")) << e;
  EXPECT_TRUE(contains(e, "face")) << e;
  const ReadResult r = read_mesh(p, {LengthUnit::millimetre, true});
  ASSERT_TRUE(r.repair.has_value());
  EXPECT_EQ(r.repair->flipped_faces, 1u);
  EXPECT_NEAR(compute_mass_properties(r.mesh).volume, 6e-9, 1e-18);
}

TEST(ShapesMeshIo, InwardMeshIsRefusedAndRepairable) {
  TriMesh m = make_box({1, 2, 3});
  for (auto& t : m.triangles) std::swap(t[1], t[2]);
  const auto p = tmp("inward.stl");
  write_stl_ascii(p, m);
  EXPECT_TRUE(contains(read_error(p), "inward")) << read_error(p);
  const ReadResult r = read_mesh(p, {LengthUnit::millimetre, true});
  EXPECT_EQ(r.repair->flipped_faces, 12u);
  EXPECT_GT(compute_mass_properties(r.mesh).volume, 0);
}

TEST(ShapesMeshIo, ZeroVolumeMeshIsRefused) {
  // A square sheet, both sides: closed, manifold, consistent, and flat.
  TriMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}, {0, 2, 1}, {0, 3, 2}};
  const auto p = tmp("flat.obj");
  write_obj(p, m);
  const std::string e = read_error(p);
  EXPECT_TRUE(contains(e, "zero volume") || contains(e, "not manifold")) << e;
  EXPECT_FALSE(e.empty());
}

TEST(ShapesMeshIo, DegenerateTriangleIsNamed) {
  TriMesh m = make_box({1, 1, 1});
  // Split face 0 with a point on its edge: a sliver of zero area appears, the rest stays closed.
  m.vertices.push_back(0.5 * (m.vertices[static_cast<std::size_t>(m.triangles[0][0])] +
                              m.vertices[static_cast<std::size_t>(m.triangles[0][1])]));
  const auto problems = find_mesh_problems(m);
  EXPECT_TRUE(problems.empty());  // an unused vertex is harmless
  m.triangles.push_back({m.triangles[0][0], m.triangles[0][1], 8});
  const auto p2 = find_mesh_problems(m);
  ASSERT_FALSE(p2.empty());
  EXPECT_TRUE(contains(p2[0].what, "face 12")) << p2[0].what;
  EXPECT_TRUE(contains(p2[0].what, "degenerate")) << p2[0].what;
}

TEST(ShapesMeshIo, NearDuplicateVerticesAreMergedByRepair) {
  TriMesh m = make_box({1, 1, 1});
  // Give face 0 its own copy of a corner, 5e-8 mm away: an open seam until welded.
  m.vertices.push_back(m.vertices[static_cast<std::size_t>(m.triangles[0][0])] +
                       Eigen::Vector3d(5e-8, 0, 0));
  m.triangles[0][0] = 8;
  const auto p = tmp("seam.obj");
  write_obj(p, m);
  EXPECT_TRUE(contains(read_error(p), "is open"));
  const ReadResult r = read_mesh(p, {LengthUnit::millimetre, true});
  EXPECT_EQ(r.repair->merged_vertices, 1u);
  EXPECT_EQ(r.mesh.vertices.size(), 8u);
}

TEST(ShapesMeshIo, NonManifoldEdgeIsNamed) {
  TriMesh a = make_box({1, 1, 1});
  TriMesh b = make_box({1, 1, 1});
  // Two boxes sharing one edge (the edge x = y = 0.5 of a is x = y = -0.5 of b).
  TriMesh m = a;
  for (auto v : b.vertices) m.vertices.push_back(v + Eigen::Vector3d(1, 1, 0));
  for (auto t : b.triangles) m.triangles.push_back({t[0] + 8, t[1] + 8, t[2] + 8});
  weld_identical_vertices(m);
  const auto problems = find_mesh_problems(m);
  ASSERT_FALSE(problems.empty());
  EXPECT_TRUE(contains(problems[0].what, "shared by 4 faces")) << problems[0].what;
}

TEST(ShapesMeshIo, EmptyAndNonMeshFilesAreRefused) {
  const auto empty = tmp("empty.stl");
  { std::ofstream(empty).flush(); }
  EXPECT_TRUE(contains(read_error(empty), "empty")) << read_error(empty);
  const auto text = tmp("not_a_mesh.stl");
  { std::ofstream(text) << "this is a shopping list, not a mesh\neggs\nflour\n"; }
  const std::string e = read_error(text);
  EXPECT_FALSE(e.empty());
  EXPECT_TRUE(contains(e, text.string())) << e;
  const auto obj = tmp("not_a_mesh.obj");
  { std::ofstream(obj) << "hello world\n"; }
  EXPECT_FALSE(read_error(obj).empty());
  EXPECT_TRUE(contains(read_error(tmp("missing.ply")), "no such"));
  const auto csv = tmp("data.csv");
  { std::ofstream(csv) << "1,2,3\n"; }
  EXPECT_TRUE(contains(read_error(csv), "unsupported"));
}
