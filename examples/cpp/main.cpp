// remesh_stats MESH [OUT]: reads MESH, remeshes it with the paper's preset, computes the
// nearest-vertex maps both ways and the Hausdorff distance, and prints one line:
//   vertices V faces F remesh_vertices V2 remesh_faces F2 hausdorff H
// (H = hausdorff_rel_diag of taco's report). With OUT, also writes the remesh there.
#include <taco/taco.h>

#include <cstdio>
#include <exception>

int main(int argc, char** argv) {
  if (argc < 2 || argc > 3) {
    std::fprintf(stderr, "usage: remesh_stats MESH [OUT]\n");
    return 2;
  }
  try {
    const taco::Mesh mesh = taco::read_mesh(argv[1]);
    const taco::Remeshed remeshed = taco::remesh(mesh, taco::RemeshParams::paper());
    const taco::NearestMaps maps = taco::nearest_maps(mesh, remeshed.mesh);
    if (maps.to_orig.size() != remeshed.mesh.vertices() || maps.from_orig.size() != mesh.vertices()) {
      std::fprintf(stderr, "remesh_stats: maps of the wrong length\n");
      return 1;
    }
    const taco::Quality quality = taco::quality(mesh, remeshed.mesh);
    if (argc == 3) taco::write_mesh(remeshed.mesh, argv[2]);
    std::printf("vertices %zu faces %zu remesh_vertices %zu remesh_faces %zu hausdorff %.17g\n", mesh.vertices(),
                mesh.faces(), remeshed.mesh.vertices(), remeshed.mesh.faces(), quality.hausdorff_rel_diag);
    return 0;
  } catch (const std::exception& e) {  // rust::Error: taco's message (file, line, problem)
    std::fprintf(stderr, "remesh_stats: %s\n", e.what());
    return 1;
  }
}
