//! taco: connectivity-altered shape-matching benchmarks (the TACO paper).
//!
//! Pipeline stages, one module each:
//! 1. [`remesh`]: LS3 Loop + Quadric Edge Collapse (MeshLab's filters on OpenMesh);
//! 2. [`maps`]: exact nearest-neighbour maps between a shape and its remesh (FLANN, [`nn`]);
//! 3. [`pairs`]: pair ground truth by composition, shared-edge ratio;
//! 4. [`build`]: the whole dataset, written with a manifest, resumable;
//! 5. [`eval`]: the paper's mesh-quality report.
//!
//! Supporting modules: [`mesh`] (the shared mesh type), [`io`] (mesh files), [`dataset`]
//! (folders of shapes, classes, pairs), [`surface`] (CGAL surface checks), [`distance`]
//! (CGAL AABB-tree distances), [`synth`] (synthetic meshes), [`ffi`] (the cxx bridges).
//!
//! Conventions everywhere: 0-based vertex indices, f64 positions in the input's units,
//! triangles as `[u32; 3]`.

pub mod build;
pub mod dataset;
pub mod distance;
pub mod eval;
pub mod ffi;
pub mod io;
pub mod maps;
pub mod mesh;
pub mod nn;
pub mod pairs;
pub mod progress;
pub mod remesh;
pub mod surface;
pub mod synth;

pub use mesh::Mesh;

/// Versions of taco and the C++ libraries it was built against.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Versions {
    pub taco: String,
    pub openmesh: String,
    pub cgal: String,
    pub flann: String,
}

pub fn versions() -> Versions {
    Versions {
        taco: env!("CARGO_PKG_VERSION").to_string(),
        openmesh: remesh::openmesh_version(),
        cgal: surface::cgal_version(),
        flann: nn::flann_version(),
    }
}
