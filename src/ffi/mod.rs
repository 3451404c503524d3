//! Thin cxx bridges, one per C++ library. Plain slices go in (packed xyz `f64` positions,
//! packed 0-based `u32` triangle indices), plain vectors come out; C++ exceptions become
//! `cxx::Exception` errors. The safe, typed API lives in the stage modules
//! ([`crate::nn`], [`crate::surface`], [`crate::distance`], [`crate::remesh`], [`crate::spectral`]).

pub mod cgal;
pub mod cholmod;
pub mod flann;
pub mod openmesh;
pub mod spectra;
