// Exact geodesic distances with CGAL's Surface_mesh_shortest_path (for checks of the heat
// method and `taco geodesics --exact`).
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Surface_mesh_shortest_path.h>

#include <stdexcept>
#include <string>

#include "taco/plain.h"

namespace taco::plain {

std::vector<double> exact_geodesic_distances(const Points& points, const Triangles& tris,
                                             const std::vector<std::uint32_t>& sources) {
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  using Mesh = CGAL::Surface_mesh<K::Point_3>;
  using Traits = CGAL::Surface_mesh_shortest_path_traits<K, Mesh>;
  using ShortestPath = CGAL::Surface_mesh_shortest_path<Traits>;
  Mesh mesh;
  std::vector<Mesh::Vertex_index> v;
  v.reserve(points.n);
  for (std::size_t i = 0; i < points.n; ++i)
    v.push_back(mesh.add_vertex(K::Point_3(points.xyz[3 * i], points.xyz[3 * i + 1], points.xyz[3 * i + 2])));
  for (std::size_t t = 0; t < tris.n; ++t) {
    const std::uint32_t* f = tris.idx + 3 * t;
    if (f[0] >= points.n || f[1] >= points.n || f[2] >= points.n)
      throw std::runtime_error("triangle " + std::to_string(t) + ": vertex index out of range");
    if (mesh.add_face(v[f[0]], v[f[1]], v[f[2]]) == Mesh::null_face())
      throw std::runtime_error("triangle " + std::to_string(t) +
                               " cannot be added: the mesh is not a consistently oriented manifold");
  }
  std::vector<double> out;
  out.reserve(points.n * sources.size());
  for (std::uint32_t s : sources) {
    if (s >= points.n) throw std::runtime_error("source vertex " + std::to_string(s) + " out of range");
    ShortestPath sp(mesh);
    sp.add_source_point(v[s]);
    sp.build_sequence_tree();
    for (std::size_t i = 0; i < points.n; ++i) out.push_back(sp.shortest_distance_to_source_points(v[i]).first);
  }
  return out;
}

}  // namespace taco::plain
