//! Spectra bridge: the smallest eigenpairs of a sparse generalized symmetric problem by
//! shift-invert Lanczos on one sparse LDLᵀ factorisation (Eigen's SimplicialLDLT).

#[cxx::bridge(namespace = "taco::ffi")]
mod bridge {
    /// A sparse n×n matrix, compressed sparse columns, 0-based, symmetric ones in full.
    struct CscView<'a> {
        n: usize,
        col_start: &'a [u32],
        row: &'a [u32],
        val: &'a [f64],
    }

    struct EigenParams {
        k: usize,
        ncv: usize,
        sigma: f64,
        tol: f64,
        max_restarts: usize,
    }

    /// `values` ascending; `vectors` n×k column-major (eigenvector j = `vectors[j*n..(j+1)*n]`).
    struct EigenOut {
        values: Vec<f64>,
        vectors: Vec<f64>,
        restarts: usize,
        operations: usize,
    }

    unsafe extern "C++" {
        include!("taco/cpp/bridge/spectra_bridge.h");

        /// The k smallest eigenpairs of W φ = λ M φ (Spectra's fixed-seed start residual).
        fn smallest_eigenpairs(
            stiffness: CscView,
            mass: CscView,
            params: &EigenParams,
        ) -> Result<EigenOut>;
        /// How many eigenvalues of W φ = λ M φ lie below `tau` (Sylvester's inertia).
        fn count_eigenvalues_below(stiffness: CscView, mass: CscView, tau: f64) -> Result<usize>;
        fn spectra_version() -> String;
    }
}

pub use bridge::*;
