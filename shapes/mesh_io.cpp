#include "shapes/mesh_io.h"

#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <algorithm>
#include <assimp/Importer.hpp>
#include <cctype>
#include <functional>
#include <stdexcept>

#include "common/error.h"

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
  Assimp::Importer importer;
  // Triangulate quads of OBJ/PLY; no vertex joining here (assimp's joins also on normals), we
  // weld on position ourselves below. No validation step: ours names edges and faces.
  const aiScene* scene = importer.ReadFile(path.string(), aiProcess_Triangulate);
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
  if (mesh.triangles.empty()) {
    throw InputError(path, "holds no triangles: not a surface mesh");
  }
  result.welded_identical = weld_identical_vertices(mesh);
  if (options.repair) result.repair = repair_mesh(mesh);
  validate_mesh(mesh, path);
  return result;
}

}  // namespace seedsim::shapes
