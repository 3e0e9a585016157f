#pragma once
// Mesh to clump: the sphere-placement methods, the fidelity figures, and the assembly of a
// Clump (body frame, mass properties from the mesh, spheres, fidelity).
//
// Methods (see shapes/README.md for the comparison at equal N):
//  - edt_greedy: in the spirit of the Euclidean-distance-transform method of CLUMP
//    (Angelidakis, Nadimi, Otsubo & Utili 2021, Comput. Geotech. 135): voxelise, take the voxel
//    deepest inside the remaining region as the centre of an inscribed sphere, remove a core of
//    that sphere from the region, repeat.
//  - favier: spheres centred on the long principal axis, each as large as fits (Favier,
//    Abbaspour-Fard, Kremmer & Raji 1999, Eng. Comput. 16(4)), end spheres touching the ends.
//  - ferellec_mcdowell: spheres tangent to the surface at a surface point, grown along the
//    inward normal until they touch the surface elsewhere (Ferellec & McDowell 2010, Granular
//    Matter 12(5)); the next point is the one farthest outside the current union.
//  - optimized (default, ours): the ferellec_mcdowell set as a start, then all 4N centre and
//    radius values adjusted together by Levenberg-Marquardt to minimise the mean squared
//    distance from mesh-surface points to the union's surface, subject to spheres staying
//    inside the mesh (within a small tolerance) and the union reaching the mesh's bounding box;
//    useless spheres are moved to the worst-covered place and the fit is repeated.
#include <cstdint>
#include <string>
#include <vector>

#include "shapes/clump.h"
#include "shapes/mass_properties.h"
#include "shapes/mesh.h"
#include "shapes/mesh_query.h"

namespace seedsim::shapes {

enum class ClumpMethod { optimized, edt_greedy, favier, ferellec_mcdowell };
std::string to_string(ClumpMethod method);
/// Throws std::invalid_argument naming the accepted values.
ClumpMethod parse_clump_method(const std::string& text);

struct FitOptions {
  int spheres = 20;  ///< N
  ClumpMethod method = ClumpMethod::optimized;
  int fit_samples = 3000;  ///< mesh-surface points the optimiser fits to
  /// How far a sphere may reach outside the mesh, as a fraction of the mesh's smallest
  /// bounding-box extent (optimized method only; the baselines are inscribed by construction).
  /// Why not 0: spheres strictly inside a surface leave a gap between neighbours on every face,
  /// so the union falls short of the mesh volume (-17 % for the horse-tooth seed at N = 20);
  /// a bulge of 4 % of the thickness (0.19 mm on a 4.83 mm seed) lets the bumps above the
  /// surface balance the gaps below it (-2 %). Set 0 for inscribed clumps (README table).
  double protrusion_fraction = 0.04;
  int edt_voxels = 64;       ///< voxels along the longest axis (edt_greedy)
  double edt_overlap = 0.5;  ///< fraction of each radius left out of the core
  int max_iterations = 400;  ///< Levenberg-Marquardt iterations per round
  int reseed_rounds = 6;     ///< move-the-least-useful-sphere rounds
  std::uint64_t seed = 1;    ///< sampling seed (results are deterministic)
};

struct FidelityOptions {
  int surface_samples = 20000;     ///< independent of the fitting samples
  int voxels_along_longest = 200;  ///< union volume and moments grid
  std::uint64_t seed = 987654321;
};

struct SurfaceSample {
  Eigen::Vector3d point;
  Eigen::Vector3d normal;  ///< outward unit normal of the face it lies on
};
/// Area-weighted uniform points on the surface (deterministic for a given seed).
std::vector<SurfaceSample> sample_surface(const TriMesh& mesh, int count, std::uint64_t seed);

/// Signed distance from p to the union of the spheres' surfaces, min_i(|p - c_i| - r_i):
/// exact outside the union, a lower bound on the depth inside it.
double union_distance(const std::vector<ClumpSphere>& spheres, const Eigen::Vector3d& p);

/// Places the spheres for a mesh given in the body frame (any frame works; the Favier method
/// uses the x, y, z axis with the largest extent as the long axis).
std::vector<ClumpSphere> fit_spheres(const MeshQuery& query, const FitOptions& options);

/// Fidelity of `spheres` against the mesh of `query` (same frame). `density` (kg/m^3) turns
/// volume moments into kg m^2; `mesh_moments` are the mesh's principal moments at that density
/// in the frame's axis order.
Fidelity evaluate_fidelity(const MeshQuery& query, const std::vector<ClumpSphere>& spheres,
                           double density, const Eigen::Vector3d& mesh_moments,
                           const FidelityOptions& options);

struct ClumpRequest {
  std::string name;
  double mass = 0;     ///< kg; give this or density
  double density = 0;  ///< kg/m^3
  FitOptions fit;
  FidelityOptions fidelity;
};

/// Builds the clump of a validated mesh (metres, mesh frame): mass properties from the mesh,
/// body frame, spheres, fidelity. Throws std::invalid_argument if neither mass nor density is
/// positive.
Clump make_clump(const TriMesh& mesh, const ClumpRequest& request);

struct FidelityTarget {
  double max_volume_error = 0.05;       ///< |union - mesh| / mesh
  double max_mean_deviation = 0.15e-3;  ///< m
  double max_bbox_error = 0.3e-3;       ///< m, worst axis
  bool met(const Fidelity& f) const {
    return std::abs(f.volume_error) <= max_volume_error &&
           f.mean_surface_deviation <= max_mean_deviation && f.max_bbox_error() <= max_bbox_error;
  }
};

/// The smallest N in [1, max_spheres] whose clump meets `target`; if none does, the clump with
/// max_spheres (its fidelity says by how much it misses). `tried` receives each N's fidelity.
Clump make_clump_to_target(const TriMesh& mesh, ClumpRequest request, const FidelityTarget& target,
                           int max_spheres, std::vector<Fidelity>* tried = nullptr);

}  // namespace seedsim::shapes
