//! CGAL bridge: surface checks (Polygon Mesh Processing), AABB-tree distances and exact
//! geodesic distances (`Surface_mesh_shortest_path`).

#[cxx::bridge(namespace = "taco::ffi")]
mod bridge {
    /// See `taco::surface::SurfaceReport` for the meaning of every field.
    struct SurfaceOut {
        polygon_mesh: bool,
        non_manifold_edges: usize,
        non_manifold_vertices: usize,
        components: usize,
        boundary_cycles: usize,
        vertices: usize,
        edges: usize,
        faces: usize,
        euler: i64,
        isolated_vertices: usize,
        degenerate_faces: usize,
    }

    /// Closest point on the triangles per query.
    struct ClosestOut {
        sq_dist: Vec<f64>,
        closest: Vec<f64>,
        triangle: Vec<u32>,
    }

    unsafe extern "C++" {
        include!("taco/cpp/bridge/cgal_bridge.h");

        type TriangleTree;

        fn surface_report(points: &[f64], triangles: &[u32]) -> Result<SurfaceOut>;
        fn triangle_tree_new(points: &[f64], triangles: &[u32]) -> Result<UniquePtr<TriangleTree>>;
        fn triangle_tree_closest(tree: &TriangleTree, queries: &[f64]) -> Result<ClosestOut>;
        /// Exact geodesic distances on a consistently oriented mesh from each source vertex
        /// to every vertex: n×B column-major.
        fn exact_geodesic_distances(
            points: &[f64],
            triangles: &[u32],
            sources: &[u32],
        ) -> Result<Vec<f64>>;
        fn cgal_version() -> String;
    }
}

pub use bridge::*;

// SAFETY: the tree is fully built (including its distance-query kd-tree) in the
// constructor; queries are const and allocate only locally.
unsafe impl Send for bridge::TriangleTree {}
unsafe impl Sync for bridge::TriangleTree {}
