// Quadric Edge Collapse Decimation as MeshLab ("Simplification: Quadric Edge Collapse
// Decimation") runs it, following docs/remeshing.md (QECD): area-weighted plane
// quadrics plus boundary quadrics, optimal placement by Eigen's full-pivot LU with the
// midpoint fallback, priorities = quadric error / min(face quality, threshold) stored as
// float32 in a libstdc++ binary heap with marks, stale-entry purges, and MeshLab's
// vertex-face adjacency order (which decides the heap's push order and so its ties).
//
// The collapses are performed on an OpenMesh TriMesh, which also decides the link
// condition (OpenMesh cannot perform a collapse that breaks it); the face corner order and
// the vertex-face lists are kept beside it exactly as MeshLab keeps them.
#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>

#include "om_common.h"

namespace taco::plain {
namespace {

using om::Face;
using om::TriMesh;
using om::Vec3;

// Symmetric quadric x·A·x + b·x + c with A = (a0 a1 a2; a1 a3 a4; a2 a4 a5).
struct Quadric {
  double a[6] = {0, 0, 0, 0, 0, 0};
  double b[3] = {0, 0, 0};
  double c = 0;

  // Squared distance to the plane n·x = d (n not necessarily unit).
  static Quadric plane(const Vec3& n, double d) {
    Quadric q;
    q.a[0] = n[0] * n[0];
    q.a[1] = n[1] * n[0];
    q.a[2] = n[2] * n[0];
    q.a[3] = n[1] * n[1];
    q.a[4] = n[2] * n[1];
    q.a[5] = n[2] * n[2];
    q.b[0] = -2.0 * d * n[0];
    q.b[1] = -2.0 * d * n[1];
    q.b[2] = -2.0 * d * n[2];
    q.c = d * d;
    return q;
  }
  void scale(double s) {
    for (double& x : a) x *= s;
    for (double& x : b) x *= s;
    c *= s;
  }
  Quadric& operator+=(const Quadric& q) {
    for (int i = 0; i < 6; ++i) a[i] += q.a[i];
    for (int i = 0; i < 3; ++i) b[i] += q.b[i];
    c += q.c;
    return *this;
  }
  double apply(const Vec3& p) const {
    return p[0] * p[0] * a[0] + 2 * p[0] * p[1] * a[1] + 2 * p[0] * p[2] * a[2] + p[0] * b[0] +
           p[1] * p[1] * a[3] + 2 * p[1] * p[2] * a[4] + p[1] * b[1] + p[2] * p[2] * a[5] +
           p[2] * b[2] + c;
  }
  // Minimiser by full-pivot LU; false when the residual is too large.
  bool minimum(Vec3& x) const {
    Eigen::Matrix3d A;
    A << a[0], a[1], a[2], a[1], a[3], a[4], a[2], a[4], a[5];
    Eigen::Vector3d rhs(-b[0] / 2, -b[1] / 2, -b[2] / 2);
    const Eigen::Vector3d sol = A.fullPivLu().solve(rhs);
    if ((A * sol - rhs).norm() > 1e-6 * rhs.norm()) return false;
    x = Vec3(sol[0], sol[1], sol[2]);
    return true;
  }
};

// 2·area / (longest edge)²: 0.866 for an equilateral triangle, 0 when degenerate.
double quality(const Vec3& p0, const Vec3& p1, const Vec3& p2) {
  const Vec3 d10 = p1 - p0, d20 = p2 - p0, d12 = p1 - p2;
  const double a = OpenMesh::cross(d10, d20).norm();
  if (a == 0) return 0;
  double b = d10.sqrnorm();
  if (b == 0) return 0;
  b = std::max({b, d20.sqrnorm(), d12.sqrnorm()});
  return a / b;
}

struct Corner {
  std::uint32_t face;
  int corner;  // position of the vertex in the face
};

struct HeapEntry {
  float priority;
  std::uint32_t v0, v1;  // collapse v0 into v1: v0 is removed, v1 moves
  std::uint32_t mark;
  // libstdc++'s heap puts the "largest" first: larger means lower priority here.
  bool operator<(const HeapEntry& o) const { return priority > o.priority; }
};

class Decimator {
 public:
  Decimator(std::vector<Vec3> pts, std::vector<Face> faces, const QecdParams& p)
      : p_(p), pts_(std::move(pts)), faces_(std::move(faces)) {
    const om::FaceAdjacency adj = om::face_adjacency(faces_, "Quadric edge collapse");
    om::build(mesh_, pts_, faces_, adj, "Quadric edge collapse");
    mesh_.request_vertex_status();
    mesh_.request_edge_status();
    mesh_.request_face_status();
    qthr_ = static_cast<double>(static_cast<float>(p_.quality_threshold));
    cos_thr_ = std::cos(M_PI / 4.0);
    const std::size_t nv = pts_.size();
    vdead_.assign(nv, false);
    fdead_.assign(faces_.size(), false);
    vmark_.assign(nv, 0);
    visited_.assign(nv, false);
    writable_.assign(nv, true);
    n_faces_ = faces_.size();
    n_vertices_ = nv;
    build_vf();
    init_quadrics(adj);
  }

  OwnedMesh run(QecdStats& stats) {
    init_heap();
    while (!goal_reached() && !heap_.empty()) {
      if (heap_.size() > 4 * n_faces_) purge();
      std::pop_heap(heap_.begin(), heap_.end());
      const HeapEntry e = heap_.back();
      heap_.pop_back();
      if (!up_to_date(e)) continue;
      const auto he = mesh_.find_halfedge(TriMesh::VertexHandle(e.v0), TriMesh::VertexHandle(e.v1));
      if (!he.is_valid() || !mesh_.is_collapse_ok(he)) {
        ++stats_.refused_link;
        continue;
      }
      execute(e.v0, e.v1, he);
      update_heap(e.v1);
    }
    stats = stats_;
    return finish();
  }

 private:
  bool goal_reached() const {
    return (p_.target_faces > 0 && n_faces_ <= p_.target_faces) ||
           (p_.target_vertices > 0 && n_vertices_ <= p_.target_vertices);
  }

  // Vertex-face lists as MeshLab builds them: faces in index order, each prepended, so a
  // vertex lists its faces from the highest index down.
  void build_vf() {
    vf_.assign(pts_.size(), {});
    for (std::uint32_t f = 0; f < faces_.size(); ++f)
      for (int j = 0; j < 3; ++j) vf_[faces_[f][j]].insert(vf_[faces_[f][j]].begin(), {f, j});
  }

  // Boundary edges (a single incident face) are those of the mesh handed in, never updated.
  void init_quadrics(const om::FaceAdjacency& adj) {
    quadric_.assign(pts_.size(), Quadric{});
    if (p_.preserve_boundary)
      for (std::uint32_t fi = 0; fi < faces_.size(); ++fi)
        for (int j = 0; j < 3; ++j)
          if (adj.is_border(fi, j)) writable_[faces_[fi][j]] = writable_[faces_[fi][(j + 1) % 3]] = false;

    const double border_scale = 0.5 * p_.boundary_weight;
    for (std::uint32_t fi = 0; fi < faces_.size(); ++fi) {
      const Face& f = faces_[fi];
      const Vec3 &p0 = pts_[f[0]], &p1 = pts_[f[1]], &p2 = pts_[f[2]];
      const Vec3 cross = OpenMesh::cross(p1 - p0, p2 - p0);
      // MeshLab 2025.7 normalises the plane and scales its quadric by |cross| = 2·area;
      // up to 2023.12 it kept the plane unnormalised, which weights by |cross|².
      Vec3 n = cross;
      const bool by_area = p_.quadric_weight == QuadricWeight::Area;
      const double len = cross.norm();
      if (by_area && len > 0) n /= len;
      Quadric q = Quadric::plane(n, OpenMesh::dot(n, p0));
      if (by_area) q.scale(len);
      for (int j = 0; j < 3; ++j) quadric_[f[j]] += q;
      for (int j = 0; j < 3; ++j) {
        const bool border = adj.is_border(fi, j);
        if (!border && !p_.planar_quadric) continue;
        const Vec3& a = pts_[f[j]];
        const Vec3& b = pts_[f[(j + 1) % 3]];
        Vec3 m = OpenMesh::cross(n, (b - a).normalized());
        m *= border ? border_scale : p_.planar_weight;
        const Quadric bq = Quadric::plane(m, OpenMesh::dot(m, a));
        quadric_[f[j]] += bq;
        quadric_[f[(j + 1) % 3]] += bq;
      }
    }
    Vec3 lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
    for (const Vec3& p : pts_) {
      lo.minimize(p);
      hi.maximize(p);
    }
    scale_factor_ = 1e8 * std::pow(1.0 / (hi - lo).norm(), 6);
  }

  Vec3 position(std::uint32_t v0, std::uint32_t v1) const {
    Vec3 x = (pts_[v0] + pts_[v1]) / 2.0;
    if (p_.optimal_placement) {
      Quadric q = quadric_[v0];
      q += quadric_[v1];
      Vec3 opt;
      if (q.apply(x) > 2e-15 && q.minimum(opt)) x = opt;
    }
    return x;
  }

  float priority(std::uint32_t v0, std::uint32_t v1) {
    const Vec3 old0 = pts_[v0], old1 = pts_[v1];
    const Vec3 x = position(v0, v1);
    pts_[v0] = pts_[v1] = x;
    double min_q = 1e100, min_cos = 1e100;
    auto scan = [&](std::uint32_t v, std::uint32_t other) {
      for (const Corner& c : vf_[v]) {
        const Face& f = faces_[c.face];
        if (f[0] == other || f[1] == other || f[2] == other) continue;
        const Vec3 &a = pts_[f[0]], &b = pts_[f[1]], &d = pts_[f[2]];
        min_q = std::min(min_q, quality(a, b, d));
        if (p_.preserve_normal) {
          // New unit normal against the normal before the move.
          const Vec3 nn = OpenMesh::cross(b - a, d - a).normalized();
          const Vec3 pa = f[0] == v0 || f[0] == v1 ? (f[0] == v0 ? old0 : old1) : a;
          const Vec3 pb = f[1] == v0 || f[1] == v1 ? (f[1] == v0 ? old0 : old1) : b;
          const Vec3 pd = f[2] == v0 || f[2] == v1 ? (f[2] == v0 ? old0 : old1) : d;
          const Vec3 on = OpenMesh::cross(pb - pa, pd - pa).normalized();
          min_cos = std::min(min_cos, OpenMesh::dot(nn, on));
        }
      }
    };
    scan(v0, v1);
    scan(v1, v0);
    Quadric q = quadric_[v0];
    q += quadric_[v1];
    double err = scale_factor_ * q.apply(x);
    pts_[v0] = old0;
    pts_[v1] = old1;

    if (min_q > qthr_) min_q = qthr_;
    if (p_.preserve_normal) {
      if (min_cos > cos_thr_) min_cos = cos_thr_;
      min_cos = (min_cos + 1) / 2.0;
    }
    constexpr double kEpsilon = 1e-15;
    if (err < kEpsilon) err = kEpsilon;
    if (err <= kEpsilon) err *= (old0 - old1).norm();
    double denom = min_q;
    if (p_.preserve_normal) denom *= min_cos;
    return static_cast<float>(err / denom);
  }

  void push(std::uint32_t v0, std::uint32_t v1) {
    const float pri = priority(v0, v1);
    if (std::isinf(pri)) return;
    heap_.push_back({pri, v0, v1, global_mark_});
    std::push_heap(heap_.begin(), heap_.end());
  }

  void init_heap() {
    for (std::uint32_t v = 0; v < pts_.size(); ++v) {
      if (vdead_[v] || !writable_[v]) continue;
      for (const Corner& c : vf_[v]) {
        visited_[faces_[c.face][(c.corner + 1) % 3]] = false;
        visited_[faces_[c.face][(c.corner + 2) % 3]] = false;
      }
      for (const Corner& c : vf_[v]) {
        for (int k = 1; k <= 2; ++k) {
          const std::uint32_t w = faces_[c.face][(c.corner + k) % 3];
          if (v < w && writable_[w] && !visited_[w]) {
            visited_[w] = true;
            heap_.push_back({priority(v, w), v, w, global_mark_});
          }
        }
      }
    }
    std::make_heap(heap_.begin(), heap_.end());
  }

  bool up_to_date(const HeapEntry& e) const {
    return !vdead_[e.v0] && !vdead_[e.v1] && e.mark >= vmark_[e.v0] && e.mark >= vmark_[e.v1];
  }

  // Drops stale entries the way MeshLab does (overwrite with the last entry, rescan the
  // slot), then heapifies again.
  void purge() {
    ++stats_.purges;
    std::size_t i = 0;
    while (i < heap_.size()) {
      if (!up_to_date(heap_[i])) {
        heap_[i] = heap_.back();
        heap_.pop_back();
        continue;
      }
      ++i;
    }
    std::make_heap(heap_.begin(), heap_.end());
  }

  void detach(std::uint32_t v, std::uint32_t face) {
    auto& list = vf_[v];
    list.erase(std::find_if(list.begin(), list.end(), [&](const Corner& c) { return c.face == face; }));
  }

  void execute(std::uint32_t v0, std::uint32_t v1, TriMesh::HalfedgeHandle he) {
    const Vec3 x = position(v0, v1);
    quadric_[v1] += quadric_[v0];
    std::vector<Corner> shared, moved;
    for (const Corner& c : vf_[v0]) {
      const Face& f = faces_[c.face];
      (f[0] == v1 || f[1] == v1 || f[2] == v1 ? shared : moved).push_back(c);
    }
    for (const Corner& c : shared) {
      detach(faces_[c.face][(c.corner + 1) % 3], c.face);
      detach(faces_[c.face][(c.corner + 2) % 3], c.face);
      fdead_[c.face] = true;
      --n_faces_;
    }
    for (const Corner& c : moved) {
      faces_[c.face][c.corner] = v1;
      vf_[v1].insert(vf_[v1].begin(), c);
    }
    vf_[v0].clear();
    vdead_[v0] = true;
    --n_vertices_;
    pts_[v1] = x;
    mesh_.collapse(he);
    mesh_.set_point(TriMesh::VertexHandle(v1), x);
    ++stats_.collapses;
  }

  void update_heap(std::uint32_t v1) {
    ++global_mark_;
    vmark_[v1] = global_mark_;
    for (const Corner& c : vf_[v1]) {
      for (int k = 1; k <= 2; ++k) {
        const std::uint32_t w = faces_[c.face][(c.corner + k) % 3];
        visited_[w] = false;
        vmark_[w] = global_mark_;
      }
    }
    for (const Corner& c : vf_[v1]) {
      const std::uint32_t a = faces_[c.face][(c.corner + 1) % 3];
      const std::uint32_t b = faces_[c.face][(c.corner + 2) % 3];
      if (!visited_[a] && writable_[a]) {
        visited_[a] = true;
        push(v1, a);
      }
      if (!visited_[b] && writable_[b]) {
        visited_[b] = true;
        push(b, v1);
      }
      if (writable_[a] && writable_[b]) push(a, b);
    }
  }

  // Compacts (keeping order) after MeshLab's autoclean: drop zero-area faces, merge
  // vertices with identical coordinates (onto the lowest index), drop faces that became
  // degenerate and vertices no face uses.
  OwnedMesh finish() {
    std::vector<std::uint32_t> remap(pts_.size());
    for (std::uint32_t v = 0; v < pts_.size(); ++v) remap[v] = v;
    if (p_.autoclean) {
      for (std::size_t f = 0; f < faces_.size(); ++f) {
        if (fdead_[f]) continue;
        const Face& t = faces_[f];
        if (OpenMesh::cross(pts_[t[1]] - pts_[t[0]], pts_[t[2]] - pts_[t[0]]).norm() <= 0) fdead_[f] = true;
      }
      std::vector<std::uint32_t> order;
      for (std::uint32_t v = 0; v < pts_.size(); ++v)
        if (!vdead_[v]) order.push_back(v);
      auto key = [&](std::uint32_t v) { return std::array<double, 3>{pts_[v][0], pts_[v][1], pts_[v][2]}; };
      std::stable_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return key(a) < key(b); });
      for (std::size_t i = 1; i < order.size(); ++i)
        if (key(order[i]) == key(order[i - 1])) remap[order[i]] = remap[order[i - 1]];
      for (std::size_t f = 0; f < faces_.size(); ++f) {
        if (fdead_[f]) continue;
        Face& t = faces_[f];
        for (auto& v : t) v = remap[v];
        if (t[0] == t[1] || t[1] == t[2] || t[2] == t[0]) fdead_[f] = true;
      }
    }
    std::vector<bool> used(pts_.size(), false);
    for (std::size_t f = 0; f < faces_.size(); ++f)
      if (!fdead_[f])
        for (auto v : faces_[f]) used[v] = true;
    std::vector<std::uint32_t> index(pts_.size(), 0);
    std::vector<Vec3> pts;
    for (std::uint32_t v = 0; v < pts_.size(); ++v) {
      if (vdead_[v] || (p_.autoclean && !used[v])) continue;
      index[v] = static_cast<std::uint32_t>(pts.size());
      pts.push_back(pts_[v]);
    }
    std::vector<Face> faces;
    for (std::size_t f = 0; f < faces_.size(); ++f)
      if (!fdead_[f]) faces.push_back({index[faces_[f][0]], index[faces_[f][1]], index[faces_[f][2]]});
    return om::to_owned(pts, faces);
  }

  QecdParams p_;
  std::vector<Vec3> pts_;
  std::vector<Face> faces_;
  TriMesh mesh_;
  std::vector<std::vector<Corner>> vf_;
  std::vector<Quadric> quadric_;
  std::vector<char> vdead_, fdead_, visited_, writable_;  // flags (char: faster than vector<bool>)
  std::vector<std::uint32_t> vmark_;
  std::vector<HeapEntry> heap_;
  std::uint32_t global_mark_ = 0;
  std::size_t n_faces_ = 0, n_vertices_ = 0;
  double scale_factor_ = 1, qthr_ = 0.3, cos_thr_ = 0;
  QecdStats stats_{};
};

}  // namespace

OwnedMesh qecd(const Points& points, const Triangles& tris, const QecdParams& params, QecdStats& stats) {
  if (!(params.quality_threshold >= 0)) throw std::runtime_error("QECD: quality threshold must be >= 0");
  std::vector<Vec3> pts = om::to_points(points);
  std::vector<Face> faces = om::to_faces(tris, pts.size());
  if (faces.empty()) throw std::runtime_error("QECD: the mesh has no faces");
  Decimator d(std::move(pts), std::move(faces), params);
  return d.run(stats);
}

}  // namespace taco::plain
