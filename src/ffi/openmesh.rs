//! OpenMesh bridge: LS3 Loop subdivision and Quadric Edge Collapse Decimation as MeshLab
//! runs them, implemented on OpenMesh's `TriMesh` in `cpp/src/om_*.cpp`.

#[cxx::bridge(namespace = "taco::ffi")]
mod bridge {
    struct Ls3In {
        iterations: i32,
        /// Absolute edge length; longer edges are split. 0 splits every edge.
        threshold: f64,
    }

    struct QecdIn {
        /// Stop at this many faces or fewer (0: unused).
        target_faces: usize,
        /// Stop at this many vertices or fewer (0: unused).
        target_vertices: usize,
        quality_threshold: f64,
        optimal_placement: bool,
        preserve_boundary: bool,
        boundary_weight: f64,
        preserve_normal: bool,
        planar_quadric: bool,
        planar_weight: f64,
        autoclean: bool,
        /// false: faces weighted by 2·area (MeshLab 2025.7); true: by (2·area)² (≤ 2023.12).
        area_squared: bool,
    }

    struct MeshOut {
        positions: Vec<f64>,
        triangles: Vec<u32>,
    }

    struct QecdOut {
        mesh: MeshOut,
        collapses: usize,
        refused_link: usize,
        purges: usize,
    }

    unsafe extern "C++" {
        include!("taco/cpp/bridge/openmesh_bridge.h");

        fn ls3_loop(positions: &[f64], triangles: &[u32], params: &Ls3In) -> Result<MeshOut>;
        fn qecd(positions: &[f64], triangles: &[u32], params: &QecdIn) -> Result<QecdOut>;
        fn openmesh_version() -> String;
    }
}

pub use bridge::*;
