//! taco: connectivity-altered shape-matching benchmarks (the TACO paper).
//!
//! Pipeline stages, one module each:
//! 1. [`remesh`]: LS3 Loop + Quadric Edge Collapse (MeshLab's filters on OpenMesh);
//! 2. [`maps`]: exact nearest-neighbour maps between a shape and its remesh (FLANN, [`nn`]);
//! 3. [`pairs`]: pair ground truth by composition, shared-edge ratio;
//! 4. [`build`]: the whole dataset, written with a [`manifest`], resumable;
//! 5. [`eval`]: the paper's evaluation: mesh quality, spectra ([`spectral`]), functional maps.
//!
//! Matching support: [`lowres`] (ReMatching's low-resolution Voronoi remesher and weight
//! map).
//!
//! Supporting modules: [`mesh`] (the shared mesh type), [`io`] (mesh files), [`dataset`]
//! (folders of shapes, classes, pairs), [`vts`] (correspondences to template points),
//! [`progress`] (progress reports to the caller), [`surface`] (CGAL surface checks), [`distance`]
//! (CGAL AABB-tree distances), [`synth`] (synthetic meshes), [`ffi`] (the cxx bridges to
//! C++ libraries), [`capi`] (the bridge that C++ programs call, `cpp/install.sh`).
//!
//! Conventions everywhere: 0-based vertex indices, f64 positions in the input's units,
//! triangles as `[u32; 3]`.

pub mod bench;
pub mod build;
pub mod capi;
pub mod dataset;
pub mod distance;
pub mod eval;
pub mod ffi;
pub mod geodesics;
pub mod io;
pub mod lowres;
pub mod manifest;
pub mod maps;
pub mod matching;
pub mod mesh;
pub mod nn;
pub mod pairs;
pub mod progress;
pub mod remesh;
pub mod shard;
pub mod spectral;
pub mod surface;
pub mod synth;
pub mod vts;

pub use mesh::Mesh;

/// Versions of taco and the C++ libraries it was built against.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Versions {
    pub taco: String,
    /// Fingerprint of the code: sha256 over taco's Rust and C++ sources, build script and
    /// lock file (computed by build.rs) and the linked library versions. A build reuses
    /// earlier outputs only when it matches.
    pub source: String,
    pub openmesh: String,
    pub cgal: String,
    pub flann: String,
}

pub fn versions() -> Versions {
    let (openmesh, cgal, flann) = (
        remesh::openmesh_version(),
        surface::cgal_version(),
        nn::flann_version(),
    );
    let source = manifest::sha256_hex(
        format!(
            "{} openmesh {openmesh} cgal {cgal} flann {flann}",
            env!("TACO_SOURCE_DIGEST")
        )
        .as_bytes(),
    );
    Versions {
        taco: env!("CARGO_PKG_VERSION").to_string(),
        source,
        openmesh,
        cgal,
        flann,
    }
}
