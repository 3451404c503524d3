#include "taco/cpp/bridge/cgal_bridge.h"

#include "taco/cpp/bridge/common.h"
#include "taco/src/ffi/cgal.rs.h"

namespace taco::ffi {

SurfaceOut surface_report(rust::Slice<const double> points,
                          rust::Slice<const std::uint32_t> triangles) {
  const plain::SurfaceReport r = plain::surface_report(as_points(points), as_triangles(triangles));
  SurfaceOut out;
  out.polygon_mesh = r.polygon_mesh;
  out.non_manifold_edges = r.non_manifold_edges;
  out.non_manifold_vertices = r.non_manifold_vertices;
  out.components = r.components;
  out.boundary_cycles = r.boundary_cycles;
  out.vertices = r.vertices;
  out.edges = r.edges;
  out.faces = r.faces;
  out.euler = r.euler;
  out.isolated_vertices = r.isolated_vertices;
  out.degenerate_faces = r.degenerate_faces;
  return out;
}

std::unique_ptr<TriangleTree> triangle_tree_new(rust::Slice<const double> points,
                                                rust::Slice<const std::uint32_t> triangles) {
  return plain::make_triangle_tree(as_points(points), as_triangles(triangles));
}

ClosestOut triangle_tree_closest(const TriangleTree& tree, rust::Slice<const double> queries) {
  plain::ClosestResult r = tree.closest(as_points(queries));
  ClosestOut out;
  out.sq_dist = to_rust(r.sq_dist);
  out.closest = to_rust(r.closest);
  out.triangle = to_rust(r.triangle);
  return out;
}

rust::Vec<double> exact_geodesic_distances(rust::Slice<const double> points,
                                           rust::Slice<const std::uint32_t> triangles,
                                           rust::Slice<const std::uint32_t> sources) {
  return to_rust(plain::exact_geodesic_distances(as_points(points), as_triangles(triangles),
                                                 std::vector<std::uint32_t>(sources.begin(), sources.end())));
}

rust::String cgal_version() { return plain::cgal_version(); }

}  // namespace taco::ffi
