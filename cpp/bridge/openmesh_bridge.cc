#include "taco/cpp/bridge/openmesh_bridge.h"

#include "taco/cpp/bridge/common.h"
#include "taco/src/ffi/openmesh.rs.h"

namespace taco::ffi {
namespace {
MeshOut to_rust_mesh(const plain::OwnedMesh& m) {
  MeshOut out;
  out.positions = to_rust(m.xyz);
  out.triangles = to_rust(m.tri);
  return out;
}
}  // namespace

MeshOut ls3_loop(rust::Slice<const double> positions, rust::Slice<const std::uint32_t> triangles,
                 const Ls3In& params) {
  const plain::Ls3Params p{params.iterations, params.threshold};
  return to_rust_mesh(plain::ls3_loop(as_points(positions), as_triangles(triangles), p));
}

QecdOut qecd(rust::Slice<const double> positions, rust::Slice<const std::uint32_t> triangles,
             const QecdIn& params) {
  plain::QecdParams p{};
  p.target_faces = params.target_faces;
  p.target_vertices = params.target_vertices;
  p.quality_threshold = params.quality_threshold;
  p.optimal_placement = params.optimal_placement;
  p.preserve_boundary = params.preserve_boundary;
  p.boundary_weight = params.boundary_weight;
  p.preserve_normal = params.preserve_normal;
  p.planar_quadric = params.planar_quadric;
  p.planar_weight = params.planar_weight;
  p.autoclean = params.autoclean;
  p.quadric_weight = params.area_squared ? plain::QuadricWeight::AreaSquared : plain::QuadricWeight::Area;
  plain::QecdStats stats{};
  const plain::OwnedMesh m = plain::qecd(as_points(positions), as_triangles(triangles), p, stats);
  QecdOut out;
  out.mesh = to_rust_mesh(m);
  out.collapses = stats.collapses;
  out.refused_link = stats.refused_link;
  out.purges = stats.purges;
  return out;
}

rust::String openmesh_version() { return plain::openmesh_version(); }

}  // namespace taco::ffi
