//! CHOLMOD bridge: one sparse LDLᵀ factorisation (simplicial, CHOLMOD's fill-reducing
//! ordering), handed over as arrays; [`crate::geodesics`] solves it itself.

#[cxx::bridge(namespace = "taco::ffi")]
mod bridge {
    /// A symmetric positive definite n×n matrix, compressed sparse columns, both triangles.
    struct CsView<'a> {
        n: usize,
        col_start: &'a [u32],
        row: &'a [u32],
        val: &'a [f64],
    }

    /// P A Pᵀ = L D Lᵀ: row k of P A Pᵀ is row `perm[k]` of A (0-based); column j of the
    /// factor is entries `col_start[j]..col_start[j + 1]` of `row`/`val`, the first being
    /// (j, D_jj > 0), the others L's entries (rows i > j) below its unit diagonal.
    struct LdltParts {
        perm: Vec<u32>,
        col_start: Vec<u32>,
        row: Vec<u32>,
        val: Vec<f64>,
    }

    unsafe extern "C++" {
        include!("taco/cpp/bridge/cholmod_bridge.h");

        /// Factorises the matrix (error when it is not positive definite) in the ordering
        /// `order` (`perm`'s convention), or in one CHOLMOD chooses when it is empty.
        fn ldlt_factor(matrix: CsView, order: &[u32]) -> Result<LdltParts>;
        /// CHOLMOD's version (its header's, which Debian's library matches).
        fn cholmod_version() -> String;
    }
}

pub use bridge::*;
