// Shared by the OpenMesh translation units: building an OpenMesh TriMesh from plain arrays.
#pragma once
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

#include <algorithm>
#include <array>
#include <stdexcept>
#include <string>
#include <vector>

#include "taco/plain.h"

namespace taco::om {

using Vec3 = OpenMesh::Vec3d;

struct Traits : OpenMesh::DefaultTraits {
  using Point = OpenMesh::Vec3d;
  using Normal = OpenMesh::Vec3d;
};
using TriMesh = OpenMesh::TriMesh_ArrayKernelT<Traits>;
using Face = std::array<std::uint32_t, 3>;

inline std::vector<Vec3> to_points(const plain::Points& p) {
  std::vector<Vec3> out(p.n);
  for (std::size_t i = 0; i < p.n; ++i) out[i] = Vec3(p.xyz[3 * i], p.xyz[3 * i + 1], p.xyz[3 * i + 2]);
  return out;
}

inline std::vector<Face> to_faces(const plain::Triangles& t, std::size_t n_points) {
  std::vector<Face> out(t.n);
  for (std::size_t f = 0; f < t.n; ++f)
    for (int c = 0; c < 3; ++c) {
      const std::uint32_t v = t.idx[3 * f + c];
      if (v >= n_points)
        throw std::runtime_error("face " + std::to_string(f) + " refers to vertex " + std::to_string(v) +
                                 " of " + std::to_string(n_points));
      out[f][c] = v;
    }
  return out;
}

// Face-face adjacency in MeshLab's form: for face f and edge z = (V(z), V(z+1)), the face
// across it and that edge's index there; a border edge points back at (f, z). Also a
// dense id per undirected edge. Built by sorting the half-edges (no hashing). Throws on an
// edge with more than two faces.
struct FaceAdjacency {
  std::vector<std::array<std::uint32_t, 3>> face;
  std::vector<std::array<std::uint8_t, 3>> edge;
  std::vector<std::array<std::uint32_t, 3>> edge_id;
  std::size_t n_edges = 0;

  bool is_border(std::uint32_t f, int z) const { return face[f][z] == f; }
};

inline FaceAdjacency face_adjacency(const std::vector<Face>& faces, const char* what) {
  const std::size_t n = faces.size();
  for (std::size_t f = 0; f < n; ++f)
    if (faces[f][0] == faces[f][1] || faces[f][1] == faces[f][2] || faces[f][2] == faces[f][0])
      throw std::runtime_error(std::string(what) + ": face " + std::to_string(f) + " repeats a vertex");
  std::vector<std::pair<std::uint64_t, std::uint32_t>> half(3 * n);  // (edge key, 3f + z)
  for (std::uint32_t f = 0; f < n; ++f)
    for (int z = 0; z < 3; ++z) {
      const std::uint32_t a = faces[f][z], b = faces[f][(z + 1) % 3];
      const std::uint64_t key = a < b ? (std::uint64_t(a) << 32) | b : (std::uint64_t(b) << 32) | a;
      half[3 * f + z] = {key, 3 * f + static_cast<std::uint32_t>(z)};
    }
  std::sort(half.begin(), half.end());
  FaceAdjacency adj;
  adj.face.resize(n);
  adj.edge.resize(n);
  adj.edge_id.resize(n);
  for (std::size_t i = 0; i < half.size();) {
    std::size_t j = i + 1;
    while (j < half.size() && half[j].first == half[i].first) ++j;
    if (j - i > 2)
      throw std::runtime_error(std::string(what) + " needs a 2-manifold mesh: edge (" +
                               std::to_string(half[i].first >> 32) + ", " +
                               std::to_string(half[i].first & 0xffffffffu) + ") has more than two faces");
    const std::uint32_t f0 = half[i].second / 3, z0 = half[i].second % 3;
    const std::uint32_t f1 = half[j - 1].second / 3, z1 = half[j - 1].second % 3;
    adj.face[f0][z0] = f1;
    adj.edge[f0][z0] = static_cast<std::uint8_t>(z1);
    adj.face[f1][z1] = f0;
    adj.edge[f1][z1] = static_cast<std::uint8_t>(z0);
    adj.edge_id[f0][z0] = adj.edge_id[f1][z1] = static_cast<std::uint32_t>(adj.n_edges++);
    i = j;
  }
  return adj;
}

// Which faces to flip so that every edge is used in opposite directions by its two faces
// (input files may orient a few faces inconsistently, as TOSCA's michael and david do;
// MeshLab does not mind, OpenMesh's halfedges do). Throws on a non-orientable surface.
inline std::vector<bool> orientation_flips(const std::vector<Face>& faces, const FaceAdjacency& adj,
                                           const char* what) {
  std::vector<signed char> flip(faces.size(), -1);
  std::vector<std::uint32_t> stack;
  for (std::uint32_t seed = 0; seed < faces.size(); ++seed) {
    if (flip[seed] >= 0) continue;
    flip[seed] = 0;
    stack.push_back(seed);
    while (!stack.empty()) {
      const std::uint32_t f = stack.back();
      stack.pop_back();
      for (int z = 0; z < 3; ++z) {
        if (adj.is_border(f, z)) continue;
        const std::uint32_t g = adj.face[f][z];
        const int k = adj.edge[f][z];
        // Consistent when g runs the shared edge the other way, flips included.
        const bool same_direction = faces[g][k] == faces[f][z];
        const signed char want = static_cast<signed char>(same_direction ? !flip[f] : flip[f]);
        if (flip[g] < 0) {
          flip[g] = want;
          stack.push_back(g);
        } else if (flip[g] != want) {
          throw std::runtime_error(std::string(what) + " needs an orientable surface: faces " + std::to_string(f) +
                                   " and " + std::to_string(g) + " cannot be oriented consistently");
        }
      }
    }
  }
  return std::vector<bool>(flip.begin(), flip.end());
}

// Every vertex's faces must form one fan (a disc or a half-disc): walk around each vertex
// across its interior edges and compare with its face count. OpenMesh's add_face asserts
// (instead of failing) on some non-manifold vertices, so they are caught here first.
inline void check_vertex_fans(const std::vector<Face>& faces, const FaceAdjacency& adj, std::size_t n_vertices,
                              const char* what) {
  std::vector<std::uint32_t> count(n_vertices, 0), first_face(n_vertices, 0);
  for (std::uint32_t f = faces.size(); f-- > 0;)
    for (int c = 0; c < 3; ++c) {
      ++count[faces[f][c]];
      first_face[faces[f][c]] = f;
    }
  auto corner = [&](std::uint32_t f, std::uint32_t v) {
    return faces[f][0] == v ? 0 : faces[f][1] == v ? 1 : 2;
  };
  for (std::uint32_t v = 0; v < n_vertices; ++v) {
    if (count[v] == 0) continue;
    const std::uint32_t start = first_face[v];
    std::uint32_t seen = 1;
    // The two edges of a face at v: z_out = (v, next) and z_in = (prev, v). Walk across
    // one of them, then keep leaving each new face by its other edge at v.
    for (int side = 0; side < 2; ++side) {
      std::uint32_t f = start;
      int z = side == 0 ? corner(f, v) : (corner(f, v) + 2) % 3;
      while (!adj.is_border(f, z) && seen <= count[v]) {
        const std::uint32_t g = adj.face[f][z];
        if (g == start) break;
        const int k = adj.edge[f][z];
        // In g the edge k holds v; leave g by its other edge at v.
        z = faces[g][k] == v ? (k + 2) % 3 : (k + 1) % 3;
        f = g;
        ++seen;
      }
      if (!adj.is_border(f, z) && adj.face[f][z] == start) break;  // closed disc: done
    }
    if (seen != count[v])
      throw std::runtime_error(std::string(what) + " needs a 2-manifold mesh: the faces around vertex " +
                               std::to_string(v) + " form several fans (a non-manifold vertex)");
  }
}

// Builds the halfedge mesh, consistently oriented; vertex and face handles equal the array
// indices (adjacency never depends on the orientation, so callers keep their own corner
// order). A face OpenMesh refuses (non-manifold vertex) is an error.
inline void build(TriMesh& mesh, const std::vector<Vec3>& pts, const std::vector<Face>& faces,
                  const FaceAdjacency& adj, const char* what) {
  const std::vector<bool> flips = orientation_flips(faces, adj, what);
  check_vertex_fans(faces, adj, pts.size(), what);
  mesh.clear();
  mesh.reserve(pts.size(), 3 * faces.size() / 2 + 3, faces.size());
  for (const Vec3& p : pts) mesh.add_vertex(p);
  for (std::size_t f = 0; f < faces.size(); ++f) {
    const int b = flips[f] ? 2 : 1, c = flips[f] ? 1 : 2;
    const auto h = mesh.add_face(TriMesh::VertexHandle(faces[f][0]), TriMesh::VertexHandle(faces[f][b]),
                                 TriMesh::VertexHandle(faces[f][c]));
    if (!h.is_valid() || static_cast<std::size_t>(h.idx()) != f)
      throw std::runtime_error(std::string(what) + " needs a 2-manifold mesh: face " + std::to_string(f) + " (" +
                               std::to_string(faces[f][0]) + ", " + std::to_string(faces[f][1]) + ", " +
                               std::to_string(faces[f][2]) + ") makes a non-manifold vertex");
  }
}

inline plain::OwnedMesh to_owned(const std::vector<Vec3>& pts, const std::vector<Face>& faces) {
  plain::OwnedMesh m;
  m.xyz.reserve(3 * pts.size());
  for (const Vec3& p : pts) m.xyz.insert(m.xyz.end(), {p[0], p[1], p[2]});
  m.tri.reserve(3 * faces.size());
  for (const Face& f : faces) m.tri.insert(m.tri.end(), {f[0], f[1], f[2]});
  return m;
}

}  // namespace taco::om
