// LS3 Loop subdivision as MeshLab ("Subdivision Surfaces: LS3 Loop") runs it: Loop stencils
// whose points are projected on a least-squares sphere fitted to the stencil's positions
// and normals (Boyé, Guennebaud, Schlick 2010), with adaptive refinement of the edges longer
// than a threshold. The behaviour, order of new vertices and faces included, follows
// docs/remeshing.md (LS3 Loop). OpenMesh's TriMesh validates the input; the stencils walk
// MeshLab's face-face adjacency (face::Pos), because that walk fixes the order of their
// floating-point sums and so MeshLab's exact bits. Positions, normals and faces are plain
// arrays in MeshLab's order.
#include <OpenMesh/Core/System/config.h>

#include <cmath>
#include <limits>

#include "om_common.h"

namespace taco::plain {
namespace {

using om::Face;
using om::TriMesh;
using om::Vec3;

// Weighted sums of one stencil, and the algebraic-sphere fit over them.
struct SphereFit {
  double w = 0, pn = 0, pp = 0;
  Vec3 p{0, 0, 0}, n{0, 0, 0};

  void add(const Vec3& pos, const Vec3& nrm, double weight) {
    p += pos * weight;
    n += nrm * weight;
    pn += weight * OpenMesh::dot(nrm, pos);
    pp += weight * pos.sqrnorm();
    w += weight;
  }

  // Projects the Loop point P/W on the fitted sphere (or plane); returns the new position
  // and the unit gradient of the fit there as the new normal.
  void project(Vec3& pos, Vec3& nrm) const {
    const double inv_w = 1.0 / w;
    double u4 = 0.5 * (pn - inv_w * OpenMesh::dot(p, n)) / (pp - inv_w * p.sqrnorm());
    Vec3 u = (n - p * (2.0 * u4)) * inv_w;
    double u0 = -inv_w * (OpenMesh::dot(u, p) + pp * u4);
    const Vec3 orig = p * inv_w;
    if (std::fabs(u4) > 1e-7) {
      const double b = 1.0 / u4;
      const Vec3 centre = u * (-0.5 * b);
      const double radius = std::sqrt(centre.sqrnorm() - b * u0);
      Vec3 dir = orig - centre;
      dir.normalize();
      pos = centre + dir * radius;
      nrm = u + pos * (2.0 * u4);
      nrm.normalize();
    } else if (u4 == 0.0) {
      const double s = 1.0 / u.norm();
      u *= s;
      u0 *= s;
      nrm = u;
      pos = orig - u * (OpenMesh::dot(orig, u) + u0);
    } else {
      const double f = 1.0 / std::sqrt(u.sqrnorm() - 4.0 * u0 * u4);
      u0 *= f;
      u *= f;
      u4 *= f;
      Vec3 dir = u + orig * (2.0 * u4);
      double ilg = 1.0 / dir.norm();
      dir *= ilg;
      double ad = u0 + OpenMesh::dot(u, orig) + u4 * orig.sqrnorm();
      Vec3 x = orig + dir * (-ad * std::min(ilg, 1.0));
      for (int i = 0; i < 2; ++i) {
        const Vec3 grad = u + x * (2.0 * u4);
        ilg = 1.0 / grad.norm();
        const double delta = -(u0 + OpenMesh::dot(u, x) + u4 * x.sqrnorm()) * std::min(ilg, 1.0);
        x += dir * delta;
      }
      pos = x;
      nrm = u + pos * (2.0 * u4);
      nrm.normalize();
    }
  }
};

double loop_beta(std::size_t k) {
  if (k == 3) return 3.0 / 16.0;
  const double c = 3.0 / 8.0 + std::cos(2.0 * M_PI / static_cast<double>(k)) / 4.0;
  return (5.0 / 8.0 - c * c) / static_cast<double>(k);
}

double angle_between(Vec3 a, Vec3 b) {
  const double d = OpenMesh::dot(a, b);
  return std::acos(std::max(-1.0, std::min(1.0, d)));
}

// Per-vertex sums of unit face normals weighted by the corner angle, not normalised.
std::vector<Vec3> angle_weighted_normals(const std::vector<Vec3>& pts, const std::vector<Face>& faces) {
  std::vector<Vec3> nrm(pts.size(), Vec3(0, 0, 0));
  for (const Face& f : faces) {
    const Vec3 &p0 = pts[f[0]], &p1 = pts[f[1]], &p2 = pts[f[2]];
    Vec3 n = OpenMesh::cross(p1 - p0, p2 - p0);
    n.normalize();
    const Vec3 e0 = (p1 - p0).normalized(), e1 = (p2 - p1).normalized(), e2 = (p0 - p2).normalized();
    nrm[f[0]] += n * angle_between(e0, -e2);
    nrm[f[1]] += n * angle_between(-e0, e1);
    nrm[f[2]] += n * angle_between(-e1, e2);
  }
  return nrm;
}

// Sub-triangles of a face by its set of split edges (bit 1: edge 01, 2: edge 12, 4: edge 20),
// over local vertices 0,1,2 (corners) and 3,4,5 (midpoints of 01, 12, 20). The first
// sub-triangle replaces the parent face. For two split edges, `alt` is the other diagonal
// of the quad and `diag` the default one.
struct SplitCase {
  int count;
  int tri[4][3];
  int alt[2];
  int diag[2];
};
constexpr SplitCase kSplit[8] = {
    {1, {{0, 1, 2}}, {0, 0}, {0, 0}},
    {2, {{0, 3, 2}, {3, 1, 2}}, {0, 0}, {0, 0}},
    {2, {{0, 1, 4}, {0, 4, 2}}, {0, 0}, {0, 0}},
    {3, {{3, 1, 4}, {0, 3, 2}, {4, 2, 3}}, {0, 4}, {3, 2}},
    {2, {{0, 1, 5}, {5, 1, 2}}, {0, 0}, {0, 0}},
    {3, {{0, 3, 5}, {3, 1, 5}, {2, 5, 1}}, {3, 2}, {5, 1}},
    {3, {{2, 5, 4}, {0, 1, 5}, {4, 5, 1}}, {0, 4}, {5, 1}},
    {4, {{3, 4, 5}, {0, 3, 5}, {3, 1, 4}, {5, 4, 2}}, {0, 0}, {0, 0}},
};

// MeshLab's face::Pos: a face, one of its edges and one vertex of that edge. The stencils
// visit neighbours in the order this walk gives, which fixes the floating-point sums.
struct Pos {
  const std::vector<Face>* faces;
  const om::FaceAdjacency* adj;
  std::uint32_t f;
  int z;
  std::uint32_t v;

  const Face& face() const { return (*faces)[f]; }
  bool operator==(const Pos& o) const { return f == o.f && z == o.z && v == o.v; }
  bool operator!=(const Pos& o) const { return !(*this == o); }
  bool is_border() const { return adj->face[f][z] == f; }
  // The other edge of the face through v.
  void flip_e() { z = face()[(z + 1) % 3] == v ? (z + 1) % 3 : (z + 2) % 3; }
  // The face across the current edge.
  void flip_f() {
    const std::uint32_t nf = adj->face[f][z];
    z = adj->edge[f][z];
    f = nf;
  }
  std::uint32_t other_vertex() const { return face()[(z + 1) % 3] == v ? face()[z] : face()[(z + 1) % 3]; }
  void flip_v() { v = other_vertex(); }
  void next_e() {
    flip_e();
    flip_f();
  }
  void next_b() {
    do next_e();
    while (!is_border());
    flip_v();
  }
};

void iterate(std::vector<Vec3>& pts, std::vector<Vec3>& nrm, std::vector<Face>& faces, double threshold) {
  const om::FaceAdjacency adj = om::face_adjacency(faces, "LS3 Loop");
  const std::size_t n_old = pts.size();

  // 1. Even vertices (positions and normals from before the iteration), each walked from
  // its first face in index order.
  std::vector<Vec3> even_p(pts), even_n(nrm);
  std::vector<bool> done(n_old, false);
  for (std::uint32_t f = 0; f < faces.size(); ++f) {
    for (int i = 0; i < 3; ++i) {
      const std::uint32_t curr = faces[f][i];
      if (done[curr]) continue;
      done[curr] = true;
      Pos he{&faces, &adj, f, i, curr};
      const Pos start = he;
      std::size_t k = 0;
      do {
        he.next_e();
        ++k;
      } while (!he.is_border() && he != start);
      SphereFit fit;
      if (he.is_border()) {
        Pos b = he;
        b.flip_v();
        const std::uint32_t r = b.v;
        b.flip_v();
        b.next_b();
        const std::uint32_t l = b.v;
        fit.add(pts[curr], nrm[curr], 3.0 / 4.0);
        fit.add(pts[r], nrm[r], 1.0 / 8.0);
        fit.add(pts[l], nrm[l], 1.0 / 8.0);
      } else {
        const double beta = loop_beta(k);
        fit.add(pts[curr], nrm[curr], 1.0 - static_cast<double>(k) * beta);
        do {
          const std::uint32_t w = he.other_vertex();
          fit.add(pts[w], nrm[w], beta);
          he.next_e();
        } while (he != start);
      }
      fit.project(even_p[curr], even_n[curr]);
    }
  }

  // 2-3. Odd vertices on the edges longer than the threshold, in order of first
  // encounter (faces by index, edges 01, 12, 20).
  const double thr2 = threshold * threshold;
  std::vector<int> edge_vertex(adj.n_edges, -1);
  std::vector<std::array<int, 3>> face_mid(faces.size(), {-1, -1, -1});
  for (std::uint32_t f = 0; f < faces.size(); ++f) {
    for (int j = 0; j < 3; ++j) {
      const std::uint32_t a = faces[f][j], b = faces[f][(j + 1) % 3];
      const std::uint32_t e = adj.edge_id[f][j];
      if (edge_vertex[e] < 0) {
        if ((pts[a] - pts[b]).sqrnorm() <= thr2) continue;
        SphereFit fit;
        fit.add(pts[a], nrm[a], adj.face[f][j] == f ? 0.5 : 3.0 / 8.0);
        fit.add(pts[b], nrm[b], adj.face[f][j] == f ? 0.5 : 3.0 / 8.0);
        if (adj.face[f][j] != f) {
          const std::uint32_t up = faces[f][(j + 2) % 3];
          const std::uint32_t g = adj.face[f][j];
          const std::uint32_t down = faces[g][(adj.edge[f][j] + 2) % 3];
          fit.add(pts[up], nrm[up], 1.0 / 8.0);
          fit.add(pts[down], nrm[down], 1.0 / 8.0);
        }
        Vec3 p, n;
        fit.project(p, n);
        edge_vertex[e] = static_cast<int>(pts.size());
        pts.push_back(p);
        nrm.push_back(n);
      }
      face_mid[f][j] = edge_vertex[e];
    }
  }

  // 4. Triangulate every face by its split edges; sub-triangles after the first are
  // appended in face order. The diagonal test uses old corners and new midpoints.
  const std::size_t n_faces = faces.size();
  for (std::size_t f = 0; f < n_faces; ++f) {
    const int mask = (face_mid[f][0] >= 0 ? 1 : 0) | (face_mid[f][1] >= 0 ? 2 : 0) | (face_mid[f][2] >= 0 ? 4 : 0);
    if (mask == 0) continue;
    const std::uint32_t local[6] = {faces[f][0], faces[f][1], faces[f][2], static_cast<std::uint32_t>(face_mid[f][0]),
                                    static_cast<std::uint32_t>(face_mid[f][1]), static_cast<std::uint32_t>(face_mid[f][2])};
    const SplitCase& sc = kSplit[mask];
    Face sub[4];
    for (int t = 0; t < sc.count; ++t)
      for (int c = 0; c < 3; ++c) sub[t][c] = local[sc.tri[t][c]];
    if (sc.count == 3) {
      const double alt = (pts[local[sc.alt[0]]] - pts[local[sc.alt[1]]]).sqrnorm();
      const double cur = (pts[local[sc.diag[0]]] - pts[local[sc.diag[1]]]).sqrnorm();
      if (alt < cur) {
        // Flip the quad's diagonal: exchange the far corners of its two triangles.
        sub[2][1] = sub[1][0];
        sub[1][1] = sub[2][0];
      }
    }
    faces[f] = sub[0];
    for (int t = 1; t < sc.count; ++t) faces.push_back(sub[t]);
  }

  for (std::size_t i = 0; i < n_old; ++i) {
    pts[i] = even_p[i];
    nrm[i] = even_n[i];
  }
}

}  // namespace

OwnedMesh ls3_loop(const Points& points, const Triangles& tris, const Ls3Params& params) {
  if (params.iterations < 0) throw std::runtime_error("LS3 Loop: negative iteration count");
  if (!(params.threshold >= 0) || !std::isfinite(params.threshold))
    throw std::runtime_error("LS3 Loop: the edge threshold must be a finite length >= 0");
  std::vector<Vec3> pts = om::to_points(points);
  std::vector<Face> faces = om::to_faces(tris, pts.size());
  std::vector<Vec3> nrm = angle_weighted_normals(pts, faces);
  // OpenMesh validates the input (2-manifold, orientable); subdivision keeps it so.
  TriMesh mesh;
  om::build(mesh, pts, faces, om::face_adjacency(faces, "LS3 Loop"), "LS3 Loop");
  for (int it = 0; it < params.iterations; ++it) iterate(pts, nrm, faces, params.threshold);
  return om::to_owned(pts, faces);
}

std::string openmesh_version() {
  return std::to_string(OM_GET_VER) + "." + std::to_string(OM_GET_MAJ) + "." + std::to_string(OM_GET_MIN);
}

}  // namespace taco::plain
