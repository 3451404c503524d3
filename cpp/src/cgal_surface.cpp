// Surface checks on a triangle soup with CGAL's Polygon Mesh Processing: manifoldness,
// connected components, boundary cycles and the Euler characteristic.
#include <CGAL/Polygon_mesh_processing/border.h>
#include <CGAL/Polygon_mesh_processing/connected_components.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Simple_cartesian.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/version.h>

#include <algorithm>
#include <array>
#include <set>
#include <stdexcept>
#include <vector>

#include "taco/plain.h"

namespace PMP = CGAL::Polygon_mesh_processing;

namespace taco::plain {
namespace {

using Kernel = CGAL::Simple_cartesian<double>;
using Point = Kernel::Point_3;
using SurfaceMesh = CGAL::Surface_mesh<Point>;

// Counts what orient_polygon_soup reports. The visitor is copied by CGAL, so it points
// at counters owned by the caller.
// CGAL may report one simplex several times (once per incident polygon): keep them in sets.
struct CountingVisitor : PMP::Default_orientation_visitor {
  std::set<std::pair<std::size_t, std::size_t>>* nm_edges;
  std::set<std::size_t>* nm_vertices;
  void non_manifold_edge(std::size_t a, std::size_t b, std::size_t) { nm_edges->insert(std::minmax(a, b)); }
  void non_manifold_vertex(std::size_t v, std::size_t) { nm_vertices->insert(v); }
};

}  // namespace

SurfaceReport surface_report(const Points& points, const Triangles& tris) {
  std::vector<Point> pts;
  pts.reserve(points.n);
  for (std::size_t i = 0; i < points.n; ++i)
    pts.emplace_back(points.xyz[3 * i], points.xyz[3 * i + 1], points.xyz[3 * i + 2]);
  // Triangles that repeat a vertex are not faces: CGAL's soup functions require distinct
  // vertices per polygon (orient_polygon_soup does not terminate otherwise).
  std::vector<std::vector<std::size_t>> polys;
  polys.reserve(tris.n);
  std::vector<bool> used(points.n, false);
  std::size_t degenerate = 0;
  for (std::size_t t = 0; t < tris.n; ++t) {
    const std::uint32_t a = tris.idx[3 * t], b = tris.idx[3 * t + 1], c = tris.idx[3 * t + 2];
    if (a >= points.n || b >= points.n || c >= points.n) throw std::runtime_error("triangle index out of range");
    if (a == b || b == c || c == a) {
      ++degenerate;
      continue;
    }
    polys.push_back({a, b, c});
    used[a] = used[b] = used[c] = true;
  }

  SurfaceReport r{};
  r.degenerate_faces = degenerate;
  for (bool u : used) r.isolated_vertices += u ? 0 : 1;
  r.polygon_mesh = degenerate == 0 && PMP::is_polygon_soup_a_polygon_mesh(polys);
  std::set<std::pair<std::size_t, std::size_t>> nm_edges;
  std::set<std::size_t> nm_vertices;
  CountingVisitor visitor;
  visitor.nm_edges = &nm_edges;
  visitor.nm_vertices = &nm_vertices;
  // Orienting splits the soup at non-manifold simplices (duplicating vertices) so that a
  // surface mesh can be built; its components and boundaries are then those of the split.
  PMP::orient_polygon_soup(pts, polys, CGAL::parameters::visitor(visitor));
  r.non_manifold_edges = nm_edges.size();
  r.non_manifold_vertices = nm_vertices.size();

  SurfaceMesh mesh;
  PMP::polygon_soup_to_polygon_mesh(pts, polys, mesh);
  // Points referenced by no polygon become isolated vertices of the mesh: not surface.
  std::vector<SurfaceMesh::Vertex_index> isolated;
  for (auto v : mesh.vertices())
    if (mesh.is_isolated(v)) isolated.push_back(v);
  for (auto v : isolated) mesh.remove_vertex(v);
  mesh.collect_garbage();

  auto fcc = mesh.add_property_map<SurfaceMesh::Face_index, std::size_t>("f:cc").first;
  r.components = PMP::connected_components(mesh, fcc);
  std::vector<SurfaceMesh::Halfedge_index> cycles;
  PMP::extract_boundary_cycles(mesh, std::back_inserter(cycles));
  r.boundary_cycles = cycles.size();
  r.vertices = mesh.number_of_vertices();
  r.edges = mesh.number_of_edges();
  r.faces = mesh.number_of_faces();
  r.euler = static_cast<std::int64_t>(r.vertices) - static_cast<std::int64_t>(r.edges) +
            static_cast<std::int64_t>(r.faces);
  return r;
}

std::string cgal_version() { return CGAL_VERSION_STR; }

}  // namespace taco::plain
