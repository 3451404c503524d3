//! taco: connectivity-altered shape-matching benchmarks (the TACO paper).
//!
//! Layers, each using only those before it (`tests/layers.rs` checks it; the layout is
//! described in `docs/architecture.md`):
//! 1. base: [`mesh`] (the shared mesh type), [`io`] (mesh files, atomic writes, digests),
//!    [`synth`] (synthetic meshes), [`ffi`] (the cxx bridges to C++ libraries),
//!    [`progress`] (progress reports to the caller);
//! 2. engines: [`remesh`] (LS3 Loop + Quadric Edge Collapse, MeshLab's filters on
//!    OpenMesh), [`maps`] and [`nn`] (nearest-neighbour maps, FLANN), [`pairs`] (ground
//!    truth by composition, shared-edge ratio), [`spectral`] (Laplace–Beltrami
//!    eigenpairs), [`ldlt`] (sparse LDLᵀ solved for blocks of rows), [`geodesics`] (heat
//!    method, farthest points), [`lowres`] (ReMatching's
//!    low-resolution remesher), [`distance`] and [`surface`] (CGAL), [`vts`]
//!    (correspondences to template points), [`dataset`] (folders of shapes and classes),
//!    [`render`] (still pictures of meshes, Fig. 4's pattern), [`track`] (the challenge
//!    tracks: what a build makes of each shape), [`pointcloud`] (the Laplacian of a point
//!    cloud);
//! 3. infrastructure: [`manifest`] (the build's record), [`store`] (keyed cache, eigenbasis
//!    cache, verified reads, the build folder and its datasets), [`shard`] (shards and
//!    their parts), [`versions`];
//! 4. stages, none using another: [`build`] (the dataset, resumable, sharded), [`eval`]
//!    (the paper's evaluation), [`matching`] (`taco match`: FMaps, ZoomOut, ReMatching,
//!    Scalable FMaps), [`bench`] (scores: Table 1, Fig. 8);
//! 5. [`report`]: the files of `OUT/report/`, from what the stages return;
//! 6. front ends: the `taco` binary and [`capi`] (the bridge that C++ programs call,
//!    `cpp/install.sh`).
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
pub mod ldlt;
pub mod lowres;
pub mod manifest;
pub mod maps;
pub mod matching;
pub mod mesh;
pub mod nn;
pub mod pairs;
pub mod pointcloud;
pub mod progress;
pub mod remesh;
pub mod render;
pub mod report;
pub mod runner;
pub mod shard;
pub mod spectral;
pub mod store;
pub mod surface;
pub mod synth;
pub mod track;
pub mod vts;

pub use mesh::Mesh;

/// Versions of taco and the C++ libraries it was built against.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Versions {
    pub taco: String,
    /// Fingerprint of the code: sha256 over taco's Rust and C++ sources, build script and
    /// lock file (computed by build.rs), the linked library versions and the eigensolver's
    /// instruction set (`cpp_target`). A build reuses earlier outputs only when it matches.
    pub source: String,
    pub openmesh: String,
    pub cgal: String,
    pub flann: String,
    #[serde(default)]
    pub cholmod: String,
    /// `portable`, or `native` and the ISA flags the eigensolver was compiled with.
    #[serde(default)]
    pub cpp_target: String,
}

pub fn versions() -> Versions {
    let (openmesh, cgal, flann, cholmod) = (
        remesh::openmesh_version(),
        surface::cgal_version(),
        nn::flann_version(),
        ldlt::cholmod_version(),
    );
    let cpp_target = env!("TACO_CPP_TARGET").to_string();
    let source = io::sha256_hex(
        format!(
            "{} openmesh {openmesh} cgal {cgal} flann {flann} cholmod {cholmod} cpp {cpp_target}",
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
        cholmod,
        cpp_target,
    }
}
