// taco — connectivity-altered shape-matching benchmarks (the TACO paper), C++ API.
//
// Link with the installed package: `find_package(taco REQUIRED)` + `taco::taco`, or
// `$(pkg-config --cflags --libs taco)`. C++17.
//
// Conventions (as in the Rust library and the command line):
//   - positions are #V by 3 doubles, row-major (x0 y0 z0 x1 y1 z1 ...), in the units of
//     the input;
//   - triangles are #F by 3 uint32, row-major, 0-based indices into the positions;
//   - a vertex map is one 0-based vertex index per vertex of its source;
//   - every function that can fail throws rust::Error (derived from std::exception),
//     whose what() is taco's message: the file, the line where it applies, the problem.
//     Invalid input (an index out of range, a NaN coordinate or parameter) is an error,
//     never a crash.
//   - functions are thread-safe: they share no state; long ones use all cores.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "rust/cxx.h"
#include "taco/progress.h"
#include "taco/bridge.h"

namespace taco {

/// A triangle mesh.
struct Mesh {
  /// #V by 3 vertex positions, row-major.
  std::vector<double> positions;
  /// #F by 3 vertex indices per triangle, row-major, 0-based.
  std::vector<std::uint32_t> triangles;

  /// #V.
  std::size_t vertices() const { return positions.size() / 3; }
  /// #F.
  std::size_t faces() const { return triangles.size() / 3; }
};

/// When Quadric Edge Collapse Decimation stops.
enum class Target : std::uint8_t {
  original_faces = 0,  ///< the face count of the input (the paper's setting)
  faces = 1,           ///< `target_value` faces
  vertices = 2,        ///< `target_value` vertices
  fraction = 3,        ///< `target_value` times the input's face count
};

/// Remeshing parameters: LS3 Loop subdivision, then Quadric Edge Collapse Decimation, as
/// MeshLab's filters (the options of `taco remesh`). A default-constructed value is the
/// paper's preset.
struct RemeshParams {
  /// LS3 Loop iterations, 0 to 6 (each can multiply the face count by 4).
  std::uint32_t ls3_iterations;
  /// LS3 edge threshold: edges longer than this are split; 0 splits every edge.
  double ls3_threshold;
  /// true: `ls3_threshold` is a fraction of the bounding-box diagonal (0.01 = MeshLab's
  /// "1%"); false: a length in the mesh's units.
  bool ls3_threshold_relative;
  /// false: stop after LS3 Loop.
  bool decimate;
  /// When decimation stops, with `target_value`.
  Target target;
  double target_value;
  /// Quality threshold in [0, 1]: collapses creating triangles of lower quality are
  /// penalised.
  double quality_threshold;
  /// Place merged vertices at the quadric minimum (false: at the edge midpoint).
  bool optimal_placement;
  /// Never collapse an edge that touches the boundary.
  bool preserve_boundary;
  /// Weight of the boundary quadrics (>= 0).
  double boundary_weight;
  /// Penalise collapses that turn face normals by more than 45 degrees.
  bool preserve_normal;
  /// Add planar quadrics on every edge.
  bool planar_quadric;
  /// Weight of the planar quadrics (>= 0).
  double planar_weight;
  /// Remove zero-area faces, duplicate and unreferenced vertices after decimation.
  bool autoclean;
  /// Face quadrics weighted by (2 area)^2 (MeshLab <= 2023.12) instead of 2 area (2025.7).
  bool area_squared_weight;

  /// The paper's preset: MeshLab's defaults, LS3 Loop 3 iterations at 1% of the diagonal,
  /// QECD to the original face count at quality 0.3.
  RemeshParams();
  /// = RemeshParams().
  static RemeshParams paper();
  /// LS3 Loop 2 iterations at 0.15% of the diagonal, then the same QECD: changes the
  /// connectivity of dense shapes too.
  static RemeshParams strong();
};

/// Statistics of one remeshing.
struct RemeshStats {
  std::size_t ls3_vertices, ls3_faces;  ///< after LS3 Loop
  double ls3_seconds, qecd_seconds;     ///< wall time of each filter
  std::size_t collapses;                ///< edge collapses performed by QECD
  std::size_t refused_link;             ///< candidate collapses refused by the link condition
  std::size_t heap_purges;              ///< stale-entry purges of the QECD heap
};

/// A remesh and how it was made.
struct Remeshed {
  Mesh mesh;
  RemeshStats stats;
};

/// Nearest-vertex maps between a shape and its remesh (exact, FLANN kd-tree; ties to the
/// lowest index).
struct NearestMaps {
  /// #V_remesh: for each remesh vertex, the nearest original vertex (π_M̂M).
  std::vector<std::uint32_t> to_orig;
  /// #V_original: for each original vertex, the nearest remesh vertex (π_MM̂).
  std::vector<std::uint32_t> from_orig;
};

/// CGAL's surface checks of a triangle soup.
struct SurfaceReport {
  bool manifold;                      ///< no non-manifold edge or vertex, no degenerate face
  bool polygon_mesh;                  ///< already an oriented 2-manifold polygon mesh
  std::size_t non_manifold_edges;     ///< edges with more than two incident faces
  std::size_t non_manifold_vertices;  ///< vertices whose faces form several fans
  std::size_t isolated_vertices;      ///< vertices no face uses
  std::size_t degenerate_faces;       ///< faces with a repeated vertex or zero area
  std::size_t components;             ///< edge-connected components
  std::size_t boundary_loops;         ///< boundary cycles
  std::int64_t euler;                 ///< V - E + F
  std::optional<std::int64_t> genus;  ///< when manifold and connected
};

/// The report's distance columns between an original and its remesh (exact point-triangle
/// distances from every vertex, both directions).
struct Quality {
  /// Symmetric Hausdorff distance after the paper's normalisation (original centred at its
  /// area-weighted centroid and scaled into [-1, 1]^3, the same transform on the remesh).
  double hausdorff;
  /// Chamfer distance (mean squared distance both ways, summed), normalised likewise.
  double chamfer;
  /// Raw Hausdorff distance over the original's bounding-box diagonal (MeshLab's
  /// convention; report column hausdorff_rel_diag).
  double hausdorff_rel_diag;
  /// Raw max distance remesh -> original, and original -> remesh, over the diagonal.
  double remesh_to_orig_rel_diag, orig_to_remesh_rel_diag;
};

/// Laplace-Beltrami eigenpairs (cotangent stiffness W, lumped mass M), on the mesh scaled
/// to unit area: W phi = lambda M phi.
struct Eigenpairs {
  /// k eigenvalues, ascending, lambda_0 = 0, at unit area.
  std::vector<double> values;
  /// #V by k eigenvectors, row-major, M-orthonormal at unit area.
  std::vector<double> vectors;
  /// #V lumped masses at unit area (sum 1).
  std::vector<double> mass;
};

/// A shape-matching method of `taco match` (paper §4.3), with its default settings.
enum class Method : std::uint8_t {
  fmaps = 0,    ///< Nogneng-Ovsjanikov 2017 functional maps: k = 50, 120 WKS + landmark-WKS
                ///< descriptors, L-BFGS, no ICP, then the nearest-neighbour conversion
  zoomout = 1,  ///< ZoomOut (k 20 -> 100 step 5) from the FMaps map
  scalable = 2, ///< Scalable FMaps: FMaps + ZoomOut on 3000 sampled hat functions, the
                ///< dense map through the reduced basis, 2 dense ZoomOut steps at k = 100
};

/// Options of taco::match_shapes.
struct MatchParams {
  Method method = Method::zoomout;
  /// Landmark pairs for the descriptors: landmarks_a[i] on A corresponds to
  /// landmarks_b[i] on B (0-based; empty: WKS alone). taco match uses 5 geodesic
  /// farthest-point samples.
  std::vector<std::uint32_t> landmarks_a, landmarks_b;
  /// false: exact nearest neighbours; true: the authors' FLANN setting (4 randomized
  /// kd-trees, 32 checks), reproducible for a given seed.
  bool approximate_nn = false;
  std::uint32_t seed = 0;
};

/// Options of taco::build_dataset (those of `taco build`).
struct BuildOptions {
  RemeshParams params;
  /// Shapes remeshed at once; 0 = every core.
  std::size_t jobs = 0;
  /// Regular expression: only the shapes whose name matches ("" = all).
  std::string only;
  /// Regular expression whose first capture group names a shape's class ("" = taco's
  /// default: the name without its trailing digits).
  std::string class_regex;
  /// Write the pair ground truth of identity classes (pairs/A/B.txt).
  bool pairs = true;
  /// Folder of NAME.vts correspondence files, for explicit ground truth ("" = none).
  std::string vts;
  /// Challenge track, as `taco build --track` takes it ("" = "paper"; e.g. "strong",
  /// "resolution:min=0.5,max=2", "noise:sigma=0.3"); "strong" replaces params' LS3 Loop
  /// with the strong preset's.
  std::string track;
};

/// What a build did.
struct BuildSummary {
  std::size_t shapes;  ///< shapes in the manifest
  std::size_t built;   ///< remeshed in this call
  std::size_t reused;  ///< already done by an earlier call (a build resumes)
  std::size_t pairs;   ///< ordered pairs with ground truth
  /// "NAME: problem" for every shape, class or pair that failed (the others were built).
  std::vector<std::string> failures;
};

/// taco's version ("0.1.0").
std::string version();

/// Reads a mesh (OFF, OBJ, PLY, TOSCA's .vert/.tri pair; optionally .gz), keeping the
/// file's vertex order.
///   path  mesh file
/// Throws rust::Error naming the file, the line and the problem.
Mesh read_mesh(const std::string& path);

/// Writes a mesh atomically (temporary file, then rename); the format follows the
/// extension (.off, .obj, .ply), as `taco remesh -o`.
void write_mesh(const Mesh& mesh, const std::string& path);

/// Remeshes with LS3 Loop then QECD (`taco remesh`): bit-identical to the command line
/// with the same parameters.
///   mesh    #V by 3 positions, #F by 3 triangles
///   params  RemeshParams() = the paper's preset
Remeshed remesh(const Mesh& mesh, const RemeshParams& params = RemeshParams());

/// Nearest-vertex maps both ways between an original and its remesh (only the positions
/// are used).
NearestMaps nearest_maps(const Mesh& original, const Mesh& remesh);

/// Pair ground truth by composition for two remeshed poses A-hat and B-hat whose originals
/// share one vertex order: (A-hat -> A -> B -> B-hat)[x] = from_orig_b[to_orig_a[x]].
///   to_orig_a          #V(A-hat) map of A's remesh to its original
///   from_orig_b        #V(B) map of B's original to its remesh
///   original_vertices  #V(B) (= #V(A))
/// Returns the #V(A-hat) map A-hat -> B-hat.
std::vector<std::uint32_t> compose(const std::vector<std::uint32_t>& to_orig_a,
                                   const std::vector<std::uint32_t>& from_orig_b,
                                   std::size_t original_vertices);

/// Share of A's edges (i, j) whose images (map[i], map[j]) are edges of B: 1 for the
/// identity between meshes of one connectivity.
///   map  #V(A) vertex map A -> B
double shared_edge_ratio(const Mesh& a, const std::vector<std::uint32_t>& map, const Mesh& b);

/// CGAL's surface checks (`taco info`).
SurfaceReport surface_report(const Mesh& mesh);

/// Hausdorff and Chamfer distances of `taco eval`'s report/quality.csv.
Quality quality(const Mesh& original, const Mesh& remesh);

/// The k smallest Laplace-Beltrami eigenpairs (shift-invert Lanczos, as `taco spectrum`).
///   k  1 <= k < #V
Eigenpairs eigenpairs(const Mesh& mesh, std::size_t k);

/// Geodesic distances from each source to every vertex, in the mesh's units: the heat
/// method on the intrinsic Delaunay triangulation (t = h_rms^2), or exact (CGAL's
/// Surface_mesh_shortest_path, slow: for checks and small meshes).
///   sources  #S 0-based vertex indices
/// Returns #S by #V, row-major: row s holds the distances from sources[s].
std::vector<double> geodesic_distances(const Mesh& mesh, const std::vector<std::uint32_t>& sources,
                                       bool exact = false);

/// A vertex map A -> B by a shape-matching method, as `taco match` computes it for one
/// pair (each shape's 101 Laplace-Beltrami eigenpairs at unit area first).
///   a, b  meshes of more than 101 vertices
/// Returns #V(A) vertices of B (0-based).
std::vector<std::uint32_t> match_shapes(const Mesh& a, const Mesh& b, const MatchParams& params = MatchParams());

/// Builds a dataset as `taco build INPUT -o OUTPUT` does: every shape remeshed, the maps
/// both ways, the pair ground truth, manifest.json; resumes an interrupted build.
///   input_dir   folder of meshes (one shape per file; classes from the names)
///   output_dir  build folder (created)
///   progress    called after each shape (done, total, name)
/// Throws when the build cannot run at all; a shape that fails is listed in
/// BuildSummary::failures and the others are built.
BuildSummary build_dataset(const std::string& input_dir, const std::string& output_dir,
                           const BuildOptions& options = BuildOptions(),
                           ProgressCallback progress = ProgressCallback());

// ------------------------------------------------------------------ implementation

namespace detail {
template <typename T>
rust::Slice<const T> slice(const std::vector<T>& v) {
  return rust::Slice<const T>(v.data(), v.size());
}
template <typename T>
std::vector<T> vec(const rust::Vec<T>& v) {
  return std::vector<T>(v.begin(), v.end());
}
inline Mesh mesh(const bridge::Mesh& m) { return Mesh{vec(m.positions), vec(m.triangles)}; }
inline void assign(RemeshParams& p, const bridge::RemeshParams& b);
inline bridge::RemeshParams params(const RemeshParams& p) {
  return bridge::RemeshParams{p.ls3_iterations,      p.ls3_threshold,     p.ls3_threshold_relative,
                              p.decimate,            static_cast<std::uint8_t>(p.target),
                              p.target_value,        p.quality_threshold, p.optimal_placement,
                              p.preserve_boundary,   p.boundary_weight,   p.preserve_normal,
                              p.planar_quadric,      p.planar_weight,     p.autoclean,
                              p.area_squared_weight};
}
}  // namespace detail

inline RemeshParams::RemeshParams() { detail::assign(*this, bridge::paper_params()); }
inline RemeshParams RemeshParams::paper() { return RemeshParams(); }
inline RemeshParams RemeshParams::strong() {
  RemeshParams p;
  detail::assign(p, bridge::strong_params());
  return p;
}

namespace detail {
inline void assign(RemeshParams& p, const bridge::RemeshParams& b) {
  p.ls3_iterations = b.ls3_iterations;
  p.ls3_threshold = b.ls3_threshold;
  p.ls3_threshold_relative = b.ls3_threshold_relative;
  p.decimate = b.decimate;
  p.target = static_cast<Target>(b.target_kind);
  p.target_value = b.target_value;
  p.quality_threshold = b.quality_threshold;
  p.optimal_placement = b.optimal_placement;
  p.preserve_boundary = b.preserve_boundary;
  p.boundary_weight = b.boundary_weight;
  p.preserve_normal = b.preserve_normal;
  p.planar_quadric = b.planar_quadric;
  p.planar_weight = b.planar_weight;
  p.autoclean = b.autoclean;
  p.area_squared_weight = b.area_squared_weight;
}
}  // namespace detail

inline std::string version() { return std::string(bridge::version()); }

inline Mesh read_mesh(const std::string& path) { return detail::mesh(bridge::read_mesh(path)); }

inline void write_mesh(const Mesh& mesh, const std::string& path) {
  bridge::write_mesh(detail::slice(mesh.positions), detail::slice(mesh.triangles), path);
}

inline Remeshed remesh(const Mesh& mesh, const RemeshParams& params) {
  bridge::Remeshed r = bridge::remesh(detail::slice(mesh.positions), detail::slice(mesh.triangles),
                                      detail::params(params));
  const bridge::RemeshStats& s = r.stats;
  return Remeshed{detail::mesh(r.mesh),
                  RemeshStats{s.ls3_vertices, s.ls3_faces, s.ls3_seconds, s.qecd_seconds, s.collapses,
                              s.refused_link, s.heap_purges}};
}

inline NearestMaps nearest_maps(const Mesh& original, const Mesh& remesh) {
  bridge::NearestMaps m = bridge::nearest_maps(detail::slice(original.positions), detail::slice(remesh.positions));
  return NearestMaps{detail::vec(m.to_orig), detail::vec(m.from_orig)};
}

inline std::vector<std::uint32_t> compose(const std::vector<std::uint32_t>& to_orig_a,
                                          const std::vector<std::uint32_t>& from_orig_b,
                                          std::size_t original_vertices) {
  return detail::vec(bridge::compose(detail::slice(to_orig_a), detail::slice(from_orig_b), original_vertices));
}

inline double shared_edge_ratio(const Mesh& a, const std::vector<std::uint32_t>& map, const Mesh& b) {
  return bridge::shared_edge_ratio(detail::slice(a.triangles), a.vertices(), detail::slice(map),
                                   detail::slice(b.triangles), b.vertices());
}

inline SurfaceReport surface_report(const Mesh& mesh) {
  bridge::SurfaceReport r = bridge::surface_report(detail::slice(mesh.positions), detail::slice(mesh.triangles));
  return SurfaceReport{r.manifold,
                       r.polygon_mesh,
                       r.non_manifold_edges,
                       r.non_manifold_vertices,
                       r.isolated_vertices,
                       r.degenerate_faces,
                       r.components,
                       r.boundary_loops,
                       r.euler,
                       r.has_genus ? std::optional<std::int64_t>(r.genus) : std::nullopt};
}

inline Quality quality(const Mesh& original, const Mesh& remesh) {
  bridge::Quality q = bridge::quality(detail::slice(original.positions), detail::slice(original.triangles),
                                      detail::slice(remesh.positions), detail::slice(remesh.triangles));
  return Quality{q.hausdorff, q.chamfer, q.hausdorff_rel_diag, q.remesh_to_orig_rel_diag,
                 q.orig_to_remesh_rel_diag};
}

inline Eigenpairs eigenpairs(const Mesh& mesh, std::size_t k) {
  bridge::Eigenpairs e = bridge::eigenpairs(detail::slice(mesh.positions), detail::slice(mesh.triangles), k);
  return Eigenpairs{detail::vec(e.values), detail::vec(e.vectors), detail::vec(e.mass)};
}

inline std::vector<double> geodesic_distances(const Mesh& mesh, const std::vector<std::uint32_t>& sources,
                                              bool exact) {
  return detail::vec(bridge::geodesic_distances(detail::slice(mesh.positions), detail::slice(mesh.triangles),
                                                detail::slice(sources), exact));
}

inline std::vector<std::uint32_t> match_shapes(const Mesh& a, const Mesh& b, const MatchParams& params) {
  bridge::MatchParams p{static_cast<std::uint8_t>(params.method), {}, {}, params.approximate_nn ? std::uint8_t(1) : std::uint8_t(0),
                        params.seed};
  for (std::uint32_t v : params.landmarks_a) p.landmarks_a.push_back(v);
  for (std::uint32_t v : params.landmarks_b) p.landmarks_b.push_back(v);
  return detail::vec(bridge::match_shapes(detail::slice(a.positions), detail::slice(a.triangles),
                                          detail::slice(b.positions), detail::slice(b.triangles), p));
}

inline BuildSummary build_dataset(const std::string& input_dir, const std::string& output_dir,
                                  const BuildOptions& options, ProgressCallback progress) {
  bridge::BuildOptions b{detail::params(options.params), options.jobs, options.only,
                         options.class_regex,           options.pairs, options.vts,
                         options.track};
  bridge::ProgressSink sink(std::move(progress));
  bridge::BuildSummary s = bridge::build_dataset(input_dir, output_dir, b, sink);
  BuildSummary out{s.shapes, s.built, s.reused, s.pairs, {}};
  for (const rust::String& f : s.failures) out.failures.emplace_back(std::string(f));
  return out;
}

}  // namespace taco
