//! CHOLMOD bridge: one sparse Cholesky factorisation (supernodal LLᵀ), solved for blocks of
//! right-hand sides (the heat method of [`crate::geodesics`]).

#[cxx::bridge(namespace = "taco::ffi")]
mod bridge {
    /// A symmetric positive definite n×n matrix, compressed sparse columns, both triangles.
    struct CsView<'a> {
        n: usize,
        col_start: &'a [u32],
        row: &'a [u32],
        val: &'a [f64],
    }

    unsafe extern "C++" {
        include!("taco/cpp/bridge/cholmod_bridge.h");

        type SparseCholesky;

        /// Factorises the matrix (error when it is not positive definite).
        fn cholesky_new(matrix: CsView) -> Result<UniquePtr<SparseCholesky>>;
        /// Solves for `cols` right-hand sides (n×cols, column-major) into `out` (same
        /// layout and length; CHOLMOD's workspaces are kept for the next solve on any
        /// factorisation). Solves may run on several threads at once.
        fn cholesky_solve(
            factor: &SparseCholesky,
            rhs: &[f64],
            cols: usize,
            out: &mut [f64],
        ) -> Result<()>;
        /// The BLAS under CHOLMOD and how it is called (one thread per call for OpenBLAS's
        /// threaded builds, one lock for its serial build).
        fn blas_description() -> String;
    }
}

pub use bridge::*;

// SAFETY: a factorisation is only read after it is made; each solve takes workspaces that
// no other thread holds (cpp/src/cholmod_solver.cpp), and a serial BLAS is called under a
// lock.
unsafe impl Send for bridge::SparseCholesky {}
unsafe impl Sync for bridge::SparseCholesky {}
