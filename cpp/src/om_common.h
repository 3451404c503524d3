// Shared by the OpenMesh translation units: building an OpenMesh TriMesh from plain arrays.
#pragma once
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

#include <array>
#include <stdexcept>
#include <string>
#include <unordered_map>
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

// Which faces to flip so that every edge is used in opposite directions by its two faces
// (input files may orient a few faces inconsistently, as TOSCA's michael and david do;
// MeshLab does not mind, OpenMesh's halfedges do). Throws on a non-manifold edge or a
// non-orientable surface.
inline std::vector<bool> orientation_flips(const std::vector<Face>& faces, const char* what) {
  std::unordered_map<std::uint64_t, std::array<std::int64_t, 2>> edge_faces;
  edge_faces.reserve(faces.size() * 2);
  auto key = [](std::uint32_t a, std::uint32_t b) {
    return a < b ? (std::uint64_t(a) << 32) | b : (std::uint64_t(b) << 32) | a;
  };
  for (std::size_t f = 0; f < faces.size(); ++f)
    for (int j = 0; j < 3; ++j) {
      auto& slot = edge_faces.try_emplace(key(faces[f][j], faces[f][(j + 1) % 3]), std::array<std::int64_t, 2>{-1, -1})
                       .first->second;
      if (slot[0] < 0) slot[0] = static_cast<std::int64_t>(f);
      else if (slot[1] < 0) slot[1] = static_cast<std::int64_t>(f);
      else
        throw std::runtime_error(std::string(what) + " needs a 2-manifold mesh: edge (" +
                                 std::to_string(faces[f][j]) + ", " + std::to_string(faces[f][(j + 1) % 3]) +
                                 ") has more than two faces");
    }
  auto has_directed = [&](std::size_t f, std::uint32_t a, std::uint32_t b) {
    for (int j = 0; j < 3; ++j)
      if (faces[f][j] == a && faces[f][(j + 1) % 3] == b) return true;
    return false;
  };
  std::vector<signed char> flip(faces.size(), -1);
  std::vector<std::size_t> stack;
  for (std::size_t seed = 0; seed < faces.size(); ++seed) {
    if (flip[seed] >= 0) continue;
    flip[seed] = 0;
    stack.push_back(seed);
    while (!stack.empty()) {
      const std::size_t f = stack.back();
      stack.pop_back();
      for (int j = 0; j < 3; ++j) {
        const std::uint32_t a = faces[f][j], b = faces[f][(j + 1) % 3];
        const auto& slot = edge_faces[key(a, b)];
        const std::int64_t g = slot[0] == static_cast<std::int64_t>(f) ? slot[1] : slot[0];
        if (g < 0) continue;
        // Consistent when g uses the edge as (b, a), taking both flips into account.
        const signed char want = static_cast<signed char>(has_directed(g, a, b) ? !flip[f] : flip[f]);
        if (flip[g] < 0) {
          flip[g] = want;
          stack.push_back(static_cast<std::size_t>(g));
        } else if (flip[g] != want) {
          throw std::runtime_error(std::string(what) + " needs an orientable surface: faces " + std::to_string(f) +
                                   " and " + std::to_string(g) + " cannot be oriented consistently");
        }
      }
    }
  }
  return std::vector<bool>(flip.begin(), flip.end());
}

// Builds the halfedge mesh, consistently oriented; vertex and face handles equal the array
// indices (adjacency never depends on the orientation, so callers keep their own corner
// order). A face OpenMesh refuses (non-manifold vertex) is an error.
inline void build(TriMesh& mesh, const std::vector<Vec3>& pts, const std::vector<Face>& faces,
                  const char* what) {
  const std::vector<bool> flips = orientation_flips(faces, what);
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
