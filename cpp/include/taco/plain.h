// Firewall header between the heavy library translation units (CGAL, OpenMesh, FLANN)
// and the cxx adapters. Only plain C++ types cross it, never the generated cxx header,
// so editing a bridge recompiles the small adapter TU only.
//
// Conventions (shared by every function here):
// - points are packed xyz doubles: point i is (xyz[3i], xyz[3i+1], xyz[3i+2]);
// - triangles are packed 0-based vertex indices: triangle t is (idx[3t], idx[3t+1], idx[3t+2]);
// - errors are reported by throwing std::runtime_error (cxx turns them into Rust Err).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace taco::plain {

struct Points {
  const double* xyz;
  std::size_t n;  // number of points (3n doubles)
};

struct Triangles {
  const std::uint32_t* idx;
  std::size_t n;  // number of triangles (3n indices)
};

// A triangle mesh owned by C++ (results of remeshing).
struct OwnedMesh {
  std::vector<double> xyz;
  std::vector<std::uint32_t> tri;
};

// ---------------------------------------------------------------- FLANN
struct NearestResult {
  std::vector<std::uint32_t> index;  // nearest data point per query
  std::vector<double> sq_dist;       // squared Euclidean distance to it
};

// Exact kd-tree (FLANN KDTreeSingleIndex, L2_Simple<double>) over a point set.
class KdTree {
 public:
  virtual ~KdTree() = default;
  // Nearest data point for each query. Ties (equal squared distance) resolve to the
  // lowest data index.
  virtual NearestResult nearest(const Points& queries) const = 0;
  // The k nearest data points of each query, packed k per query, nearest first; points
  // at equal distance in ascending index. 1 <= k <= the number of data points.
  virtual std::vector<std::uint32_t> k_nearest(const Points& queries, std::size_t k) const = 0;
};
std::unique_ptr<KdTree> make_kd_tree(const Points& data);
std::string flann_version();

// Nearest neighbours among n points of any dimension d (spectral embeddings), packed
// row-major: point i is (x[d i], ..., x[d i + d - 1]).
struct RowPoints {
  const double* x;
  std::size_t n;
  std::size_t dim;
};
enum class NdSearch {
  kdtree,  // KDTreeSingleIndex(leaf 10), unlimited checks: the true two nearest points
  approx,  // KDTreeIndex(4 randomized trees) + SearchParams(32 checks), trees seeded
};
// Per query: the nearest data point (0-based) and its squared distance; for `kdtree` also
// the second nearest (`second` = `first` when the index holds one point). `evaluations`
// counts the point-to-point distances the search computed (the cost of a tree search).
struct NdNearest {
  std::vector<std::uint32_t> first;
  std::vector<double> first_sq_dist;
  std::vector<std::uint32_t> second;
  std::vector<double> second_sq_dist;
  std::size_t evaluations;
};
class NdIndex {
 public:
  virtual ~NdIndex() = default;
  virtual NdNearest nearest(const RowPoints& queries) const = 0;
  virtual std::size_t dim() const = 0;
};
std::unique_ptr<NdIndex> make_nd_index(const RowPoints& data, NdSearch search, unsigned seed);

// ---------------------------------------------------------------- CGAL
struct SurfaceReport {
  bool polygon_mesh;                   // soup is already an oriented 2-manifold polygon mesh
  std::size_t non_manifold_edges;      // edges with more than two incident faces
  std::size_t non_manifold_vertices;   // vertices whose faces form several fans
  std::size_t components;              // edge-connected face components (after splitting)
  std::size_t boundary_cycles;         // boundary loops (after splitting)
  std::size_t vertices, edges, faces;  // of the split, oriented surface mesh
  std::int64_t euler;                  // V - E + F of the split surface mesh
  std::size_t isolated_vertices;       // input points referenced by no (non-degenerate) triangle
  std::size_t degenerate_faces;        // triangles repeating a vertex (left out of the checks)
};
SurfaceReport surface_report(const Points& points, const Triangles& tris);

struct ClosestResult {
  std::vector<double> sq_dist;         // squared distance to the closest point
  std::vector<double> closest;         // packed xyz of the closest point
  std::vector<std::uint32_t> triangle; // index of the triangle holding it
};

// AABB tree over triangles (CGAL AABB_tree, exact point-triangle distances in double).
class TriangleTree {
 public:
  virtual ~TriangleTree() = default;
  virtual ClosestResult closest(const Points& queries) const = 0;
};
std::unique_ptr<TriangleTree> make_triangle_tree(const Points& points, const Triangles& tris);
// Exact geodesic distances (CGAL Surface_mesh_shortest_path, Xin-Wang/Chen-Han) from each
// source vertex to every vertex of a consistently oriented manifold mesh: n x sources,
// column-major. Throws when the mesh is not a consistently oriented manifold.
std::vector<double> exact_geodesic_distances(const Points& points, const Triangles& tris,
                                             const std::vector<std::uint32_t>& sources);
std::string cgal_version();

// ---------------------------------------------------------------- OpenMesh
struct Ls3Params {
  int iterations;
  double threshold;  // absolute edge length; edges longer than it are split; 0 = all
};

enum class QuadricWeight { Area, AreaSquared };

// MeshLab's "Simplification: Quadric Edge Collapse Decimation" options. The topology is
// always preserved: OpenMesh cannot perform a collapse that breaks the link condition.
struct QecdParams {
  std::size_t target_faces;     // stop when the face count is at most this (0: unused)
  std::size_t target_vertices;  // stop when the vertex count is at most this (0: unused)
  double quality_threshold;     // as MeshLab: passes through float32
  bool optimal_placement;
  bool preserve_boundary;
  double boundary_weight;
  bool preserve_normal;
  bool planar_quadric;
  double planar_weight;
  bool autoclean;
  QuadricWeight quadric_weight;
};

struct QecdStats {
  std::size_t collapses;
  std::size_t refused_link;  // collapses refused by OpenMesh's link condition
  std::size_t purges;
};

OwnedMesh ls3_loop(const Points& points, const Triangles& tris, const Ls3Params& params);
OwnedMesh qecd(const Points& points, const Triangles& tris, const QecdParams& params,
               QecdStats& stats);
std::string openmesh_version();


// ---------------------------------------------------------------- Spectra
// A sparse matrix in compressed sparse column form, 0-based: the entries of column j are
// rows row[col_start[j] .. col_start[j+1]) with values val[...]. Symmetric matrices are
// given in full (both triangles).
struct Csc {
  std::size_t n;                    // rows = columns
  const std::uint32_t* col_start;   // n + 1 offsets
  const std::uint32_t* row;         // col_start[n] row indices
  const double* val;                // col_start[n] values
};

struct EigenParams {
  std::size_t k;          // eigenpairs wanted (the smallest)
  std::size_t ncv;        // Lanczos basis size (k < ncv <= n)
  double sigma;           // shift: W - sigma M must be positive definite
  double tol;             // relative tolerance on the Ritz values
  std::size_t max_restarts;
};

struct EigenResult {
  std::vector<double> values;   // k eigenvalues, ascending
  std::vector<double> vectors;  // n x k, column-major: eigenvector j = vectors[j n .. (j+1) n)
  std::size_t restarts;         // Lanczos restarts
  std::size_t operations;       // applications of (W - sigma M)^-1 M
};

// The k smallest eigenpairs of W phi = lambda M phi (W symmetric positive semi-definite,
// M symmetric positive definite) by shift-invert Lanczos (Spectra's SymGEigsShiftSolver)
// on one sparse LDL^T factorisation (Eigen's SimplicialLDLT, AMD ordering) of W - sigma M,
// from Spectra's deterministic
// pseudo-random initial residual (fixed seed). Eigenvectors are M-orthonormal. Throws when the factorisation fails or fewer
// than k pairs converge.
EigenResult smallest_eigenpairs(const Csc& stiffness, const Csc& mass,
                                const EigenParams& params);
// The number of eigenvalues of W phi = lambda M phi below tau (Sylvester's law of inertia:
// the negative pivots of an LDL^T factorisation of W - tau M). Throws when the
// factorisation meets a zero pivot (tau on an eigenvalue).
std::size_t count_eigenvalues_below(const Csc& stiffness, const Csc& mass, double tau);
std::string spectra_version();

// ---------------------------------------------------------------- CHOLMOD
// P A P^T = L D L^T of a symmetric positive definite matrix (CHOLMOD's simplicial
// factorisation with its fill-reducing ordering): row k of P A P^T is row perm[k] of A;
// column j of the factor is entries col_start[j] .. col_start[j+1] of row/val, the first
// being (j, D_jj), the others L's entries (i > j) below its unit diagonal.
struct LdltFactor {
  std::vector<std::uint32_t> perm;
  std::vector<std::uint32_t> col_start;
  std::vector<std::uint32_t> row;
  std::vector<double> val;
};
// With `order` empty CHOLMOD chooses the ordering, else it is `order` (perm's convention).
// Throws when the matrix is not positive definite.
LdltFactor ldlt_factor(const Csc& m, const std::vector<std::uint32_t>& order);
std::string cholmod_version();

}  // namespace taco::plain
