#pragma once
// A multi-sphere clump: the collision geometry Bullet sees (spheres in the body frame) and the
// rigid-body figures the engine integrates with (mass, principal moments), which come from the
// closed mesh itself, never from the spheres (overlaps would double-count). The fidelity
// figures say how well the spheres reproduce the mesh; see shapes/README.md for the file format.
#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

namespace seedsim::shapes {

struct ClumpSphere {
  Eigen::Vector3d center;  ///< m, in the clump's body frame
  double radius;           ///< m
};

/// How faithfully the union of the spheres reproduces the mesh (all in the body frame, SI).
struct Fidelity {
  int sphere_count = 0;
  double mesh_volume = 0;             ///< m^3, divergence theorem on the mesh
  double union_volume = 0;            ///< m^3, volume of the union of spheres (voxel count)
  double volume_error = 0;            ///< (union - mesh) / mesh, signed
  double max_surface_deviation = 0;   ///< m, max over mesh-surface samples of the distance
                                      ///< to the union's surface
  double mean_surface_deviation = 0;  ///< m, mean of the same
  double max_protrusion = 0;          ///< m, how far any sphere reaches outside the mesh
  Eigen::Vector3d mesh_bbox = Eigen::Vector3d::Zero();               ///< m, extents along body axes
  Eigen::Vector3d union_bbox = Eigen::Vector3d::Zero();              ///< m
  Eigen::Vector3d mesh_principal_moments = Eigen::Vector3d::Zero();  ///< kg m^2
  Eigen::Vector3d union_principal_moments = Eigen::Vector3d::Zero();  ///< kg m^2, same density
  int surface_samples = 0;  ///< mesh-surface points behind the deviation figures
  double voxel_size = 0;    ///< m, grid behind the union volume and moments

  double max_bbox_error() const { return (union_bbox - mesh_bbox).cwiseAbs().maxCoeff(); }
  double max_moment_error() const {  ///< relative, worst axis
    return ((union_principal_moments - mesh_principal_moments).array() /
            mesh_principal_moments.array())
        .abs()
        .maxCoeff();
  }
};

struct Clump {
  std::string name;
  std::vector<ClumpSphere> spheres;
  // Body frame: origin at the centre of mass of the MESH, axes along the mesh's principal axes
  // (so the inertia tensor is diagonal there). Sphere centres are given in this frame.
  double mass = 0;                                                      ///< kg
  double density = 0;                                                   ///< kg/m^3
  Eigen::Vector3d principal_moments = Eigen::Vector3d::Zero();          ///< kg m^2, about the COM
  Eigen::Matrix3d rotation_mesh_to_body = Eigen::Matrix3d::Identity();  ///< mesh -> body dirs
  Eigen::Vector3d com_in_mesh_frame = Eigen::Vector3d::Zero();          ///< m
  double volume = 0;                                                    ///< m^3, of the mesh
  std::string method;         ///< how the spheres were made
  std::string source_mesh;    ///< path as given to the clump tool
  std::string source_sha256;  ///< of the mesh file's bytes
  std::string source_unit;    ///< "mm" or "m", the unit the mesh was read in
  Fidelity fidelity;
};

/// Reads a clump file (TOML, format "seedsim-clump" version 1). Throws seedsim::InputError with
/// the file, the line and what is wrong (missing key, wrong type, negative radius, rotation not
/// orthonormal, ...).
Clump read_clump_file(const std::filesystem::path& path);
/// Writes every field with 17 significant digits, so read(write(c)) == c.
void write_clump_file(const std::filesystem::path& path, const Clump& clump);

}  // namespace seedsim::shapes
