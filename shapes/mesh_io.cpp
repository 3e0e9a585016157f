#include "shapes/mesh_io.h"

#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <algorithm>
#include <assimp/Importer.hpp>
#include <cctype>
#include <cmath>
#include <fstream>
#include <functional>
#include <sstream>
#include <stdexcept>

#include "common/error.h"
#include "common/input_text.h"

namespace seedsim::shapes {

LengthUnit parse_length_unit(const std::string& text) {
  std::string t = text;
  std::transform(t.begin(), t.end(), t.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (t == "mm" || t == "millimetre" || t == "millimeter" || t == "millimetres" ||
      t == "millimeters")
    return LengthUnit::millimetre;
  if (t == "m" || t == "metre" || t == "meter" || t == "metres" || t == "meters")
    return LengthUnit::metre;
  throw std::invalid_argument("unknown length unit '" + text + "' (expected mm or m)");
}

double metres_per_unit(LengthUnit unit) {
  return unit == LengthUnit::metre ? 1.0 : 1e-3;
}

namespace {

/// Checks the coordinates of a text mesh (OBJ, ASCII STL, ASCII PLY) before assimp sees them:
/// assimp reads "1,5" as 1 and "nan" as a number, so a decimal comma or a non-finite value is
/// reported here at its line and column.
void check_text_coordinates(const std::filesystem::path& path, const std::string& ext,
                            std::string_view text) {
  if (text.substr(0, std::min<std::size_t>(text.size(), 4096)).find('\0') != std::string::npos)
    return;  // binary STL or PLY
  bool ply_ascii = false, ply_body = false;
  std::size_t line_no = 0, start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(start, end - start);
    start = end + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    const std::size_t first = line.find_first_not_of(" \t");
    if (first == std::string_view::npos) continue;
    const std::string_view body = line.substr(first);
    bool coordinates = false;
    if (ext == ".obj") {
      coordinates = body.starts_with("v ") || body.starts_with("v\t") || body.starts_with("vn ") ||
                    body.starts_with("vt ");
      if (const auto hash = line.find('#'); hash != std::string_view::npos)
        line = line.substr(0, hash);
    } else if (ext == ".stl") {
      coordinates = body.starts_with("vertex") || body.starts_with("facet normal");
    } else if (ext == ".ply") {
      if (!ply_body && body.starts_with("format ascii")) ply_ascii = true;
      if (!ply_body && body.starts_with("end_header")) {
        ply_body = ply_ascii;
        continue;
      }
      coordinates = ply_body;
    }
    if (!coordinates) continue;
    if (const std::size_t col = find_decimal_comma(line); col > 0) {
      throw InputError(path, line_no, col,
                       "decimal comma in a coordinate; numbers are written with a '.', e.g. 0.5");
    }
    for (std::size_t i = 0; i < line.size();) {
      const std::size_t b = line.find_first_not_of(" \t", i);
      if (b == std::string_view::npos) break;
      std::size_t e = line.find_first_of(" \t", b);
      if (e == std::string_view::npos) e = line.size();
      std::string token(line.substr(b, e - b));
      std::transform(token.begin(), token.end(), token.begin(),
                     [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
      if (!token.empty() && (token[0] == '-' || token[0] == '+')) token.erase(0, 1);
      if (token.starts_with("nan") || token.starts_with("inf")) {
        throw InputError(
            path, line_no, b + 1,
            "coordinate '" + std::string(line.substr(b, e - b)) + "': a finite number expected");
      }
      i = e;
    }
  }
}

/// A PLY file starts with "ply" and a header that ends in an "end_header" line. Checked here
/// because assimp 5.2's PLY reader does not return on a header without one (found by
/// tests/fuzz: a damaged header hangs the reader).
void check_ply_header(const std::filesystem::path& path, std::string_view text) {
  if (!(text.starts_with("ply\n") || text.starts_with("ply\r\n")))
    throw InputError(path, 1, "not a PLY file: the first line must be 'ply'");
  std::size_t line_no = 1, start = text.find('\n') + 1;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(start, end - start);
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line == "end_header") return;
    start = end + 1;
  }
  throw InputError(path, 1,
                   "the PLY header has no 'end_header' line (the file has " +
                       std::to_string(line_no) + " lines)");
}

}  // namespace

ReadResult read_mesh(const std::filesystem::path& path, const ReadOptions& options) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw InputError(path, "no such mesh file");
  }
  if (std::filesystem::file_size(path, ec) == 0) {
    throw InputError(path, "the file is empty (expected an OBJ, STL or PLY mesh)");
  }
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext != ".obj" && ext != ".stl" && ext != ".ply") {
    throw InputError(path, "unsupported mesh format '" + ext + "' (expected .obj, .stl or .ply)");
  }
  std::string bytes;
  {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    bytes = s.str();
  }
  const std::string_view text = strip_bom(bytes);
  if (ext == ".ply") check_ply_header(path, text);
  check_text_coordinates(path, ext, text);
  Assimp::Importer importer;
  // Triangulate quads of OBJ/PLY; no vertex joining here (assimp's joins also on normals), we
  // weld on position ourselves below. No validation step: ours names edges and faces. Read from
  // memory so that a byte-order mark (spreadsheet and Windows editors write one) is skipped.
  const aiScene* scene =
      importer.ReadFileFromMemory(text.data(), text.size(), aiProcess_Triangulate, ext.c_str() + 1);
  if (scene == nullptr) {
    throw InputError(path, std::string("not a readable mesh: ") + importer.GetErrorString());
  }
  ReadResult result;
  TriMesh& mesh = result.mesh;
  const double factor = metres_per_unit(options.unit);
  // Collect every mesh of the scene with its node transform (OBJ groups, PLY is one mesh).
  std::function<void(const aiNode*, const aiMatrix4x4&)> visit = [&](const aiNode* node,
                                                                     const aiMatrix4x4& parent) {
    const aiMatrix4x4 xf = parent * node->mTransformation;
    for (unsigned k = 0; k < node->mNumMeshes; ++k) {
      const aiMesh* am = scene->mMeshes[node->mMeshes[k]];
      const int base = static_cast<int>(mesh.vertices.size());
      for (unsigned i = 0; i < am->mNumVertices; ++i) {
        const aiVector3D v = xf * am->mVertices[i];
        mesh.vertices.emplace_back(static_cast<double>(v.x) * factor,
                                   static_cast<double>(v.y) * factor,
                                   static_cast<double>(v.z) * factor);
      }
      for (unsigned f = 0; f < am->mNumFaces; ++f) {
        const aiFace& face = am->mFaces[f];
        if (face.mNumIndices != 3) continue;  // points and lines carry no surface
        mesh.triangles.push_back({base + static_cast<int>(face.mIndices[0]),
                                  base + static_cast<int>(face.mIndices[1]),
                                  base + static_cast<int>(face.mIndices[2])});
      }
    }
    for (unsigned c = 0; c < node->mNumChildren; ++c) visit(node->mChildren[c], xf);
  };
  if (scene->mRootNode != nullptr) visit(scene->mRootNode, aiMatrix4x4());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    if (!mesh.vertices[i].allFinite())
      throw InputError(path, "vertex " + std::to_string(i + 1) +
                                 " has a coordinate that is not a finite number");
  }
  if (mesh.triangles.empty()) {
    throw InputError(path, "holds no triangles: not a surface mesh");
  }
  result.welded_identical = weld_identical_vertices(mesh);
  if (options.repair) result.repair = repair_mesh(mesh);
  validate_mesh(mesh, path);
  return result;
}

}  // namespace seedsim::shapes
