//! Shape-matching methods (paper §4.3, `docs/matching.md`): functional maps of
//! Nogneng & Ovsjanikov 2017 ([`fmaps`]), ZoomOut ([`zoomout`]) and ReMatching
//! ([`rematching`]: both on low-resolution remeshes), on a shared [`SpectralShape`] per
//! mesh, with WKS and landmark-WKS [`descriptors`].
//!
//! Conventions (the doc's §0): a pair is (A, B), source A, target B; a method returns a
//! vertex map `T: V(A) → V(B)` (`t[x]` = 0-based vertex of B for vertex x of A), the layout
//! of `pairs/A/B.txt`. The functional map C (k_A × k_B) that goes with T is the pull-back
//! `C = Φ_Aᵀ M_A Φ_B[T, :]` ([`fmap_from_p2p`]); the map back from C is, for every row of
//! Φ_A, the nearest row of Φ_B Cᵀ ([`p2p_from_fmap`], FLANN). Every shape is scaled to
//! unit area before any spectral step.

pub mod descriptors;
pub mod fmaps;
pub mod landmarks;
pub mod method;
pub mod rematching;
pub mod run;
pub mod scalable;
pub mod zoomout;

use anyhow::{bail, Result};
use nalgebra::DMatrix;

use crate::nn::{NdIndex, NnSearch};
use crate::spectral::{scale_rows, Eigenbasis, SparseSym};

/// The mass matrix M of a [`SpectralShape`] at unit area (entries sum to 1).
#[derive(Clone, Debug)]
pub enum ShapeMass {
    /// A mesh's lumped masses (the diagonal of M).
    Lumped(Vec<f64>),
    /// The consistent Ā = Uᵀ M U of a reduced basis (Scalable FMaps), symmetric.
    Consistent(SparseSym),
}

impl ShapeMass {
    /// M X (X: n × any).
    pub fn times(&self, x: DMatrix<f64>) -> DMatrix<f64> {
        match self {
            ShapeMass::Lumped(m) => scale_rows(x, m),
            ShapeMass::Consistent(a) => a.mul_dense(&x),
        }
    }

    /// fᵀ M f.
    pub fn norm_squared(&self, f: &[f64]) -> f64 {
        match self {
            ShapeMass::Lumped(m) => f.iter().zip(m).map(|(f, m)| m * f * f).sum(),
            ShapeMass::Consistent(a) => a.mul_vec(f).iter().zip(f).map(|(mf, f)| mf * f).sum(),
        }
    }
}

/// The Laplace–Beltrami eigenpairs of one shape scaled to unit area.
#[derive(Clone, Debug)]
pub struct SpectralShape {
    /// λ₀ ≤ λ₁ ≤ …, at unit area.
    pub values: Vec<f64>,
    /// n × k, column j = φ_j, M-orthonormal at unit area.
    pub vectors: DMatrix<f64>,
    /// M at unit area.
    pub mass: ShapeMass,
}

impl SpectralShape {
    /// From an eigenbasis computed on the mesh scaled to total area `area` (lumped mass),
    /// rescaled to unit area: λ·area, φ·√area, M/area.
    pub fn from_eigenbasis(basis: Eigenbasis, area: f64) -> Result<SpectralShape> {
        let Some(mass) = basis.mass.as_diagonal() else {
            bail!("matching needs the lumped (diagonal) mass; this eigenbasis has a consistent one")
        };
        if !(area > 0.0 && area.is_finite()) {
            bail!("the eigenbasis's mesh area is {area}");
        }
        Ok(SpectralShape {
            values: basis.values.iter().map(|v| v * area).collect(),
            vectors: basis.vectors * area.sqrt(),
            mass: ShapeMass::Lumped(mass.iter().map(|m| m / area).collect()),
        })
    }

    pub fn n(&self) -> usize {
        self.vectors.nrows()
    }

    pub fn k(&self) -> usize {
        self.values.len()
    }

    /// Checks that the first `k` eigenpairs exist.
    pub fn require(&self, k: usize) -> Result<()> {
        if k > self.k() {
            bail!("{k} eigenpairs needed, the basis has {}", self.k());
        }
        Ok(())
    }
}

/// The functional map of a vertex map, `C = Φ_A[:, :k_a]ᵀ M_A Φ_B[T, :k_b]` (k_a × k_b).
pub fn fmap_from_p2p(
    t: &[u32],
    a: &SpectralShape,
    b: &SpectralShape,
    k_a: usize,
    k_b: usize,
) -> DMatrix<f64> {
    fmap_from_bases(t, &a.vectors, &a.mass, &b.vectors, k_a, k_b)
}

/// [`fmap_from_p2p`] with any per-vertex bases: `phi_a` (n_A × ≥ k_a, orthonormal in
/// `mass_a`), `phi_b` (n_B × ≥ k_b), e.g. Scalable FMaps' extended bases U Φ̄.
pub fn fmap_from_bases(
    t: &[u32],
    phi_a: &DMatrix<f64>,
    mass_a: &ShapeMass,
    phi_b: &DMatrix<f64>,
    k_a: usize,
    k_b: usize,
) -> DMatrix<f64> {
    assert_eq!(t.len(), phi_a.nrows(), "one image per vertex of A");
    let pulled = DMatrix::from_fn(t.len(), k_b, |x, j| phi_b[(t[x] as usize, j)]);
    phi_a.columns(0, k_a).transpose() * mass_a.times(pulled)
}

/// The vertex map of a functional map `c` (k_a × k_b): for every vertex x of A, the vertex
/// y of B whose row of Φ_B[:, :k_b] Cᵀ is nearest to Φ_A[x, :k_a]. `hints`: a guess per
/// vertex of A (e.g. the previous map of an iteration), which speeds up an exact search
/// without changing its answers.
pub fn p2p_from_fmap(
    c: &DMatrix<f64>,
    a: &SpectralShape,
    b: &SpectralShape,
    nn: NnSearch,
    seed: u32,
    hints: Option<&[u32]>,
) -> Result<Vec<u32>> {
    p2p_from_bases(c, &a.vectors, &b.vectors, nn, seed, hints)
}

/// [`p2p_from_fmap`] with any per-vertex bases: `phi_a` (n_A × ≥ k_a), `phi_b`
/// (n_B × ≥ k_b), e.g. ReMatching's extended bases.
pub fn p2p_from_bases(
    c: &DMatrix<f64>,
    phi_a: &DMatrix<f64>,
    phi_b: &DMatrix<f64>,
    nn: NnSearch,
    seed: u32,
    hints: Option<&[u32]>,
) -> Result<Vec<u32>> {
    let (k_a, k_b) = c.shape();
    let started = std::time::Instant::now();
    // Column-major k_a × n transposes give packed rows.
    let data = (phi_b.columns(0, k_b) * c.transpose()).transpose();
    let queries = phi_a.columns(0, k_a).transpose();
    let embedded = started.elapsed();
    let index = NdIndex::new(data.as_slice(), k_a, nn, seed)?;
    let built = started.elapsed();
    let map = index.nearest_hinted(queries.as_slice(), hints)?;
    // TACO_LOG=taco::matching=trace: where a conversion spends its time.
    tracing::trace!(
        k = k_a,
        embedding = embedded.as_secs_f64(),
        index = (built - embedded).as_secs_f64(),
        search = (started.elapsed() - built).as_secs_f64(),
        "p2p from fmap"
    );
    Ok(map)
}
