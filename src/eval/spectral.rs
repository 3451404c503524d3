//! The spectral stages of `taco eval` (`docs/metrics.md`):
//! - `spectral`: per shape the eigenbases of the original and its remesh, from the build's
//!   eigenbasis cache ([`crate::store::eigen`]: 101 pairs, unit area of the original for
//!   both, lumped mass unless `--mass consistent`), and the relative differences of the
//!   first 100 spectral offsets (Fig. 5);
//! - `fmaps`: for every ordered same-class pair (M1 = X, M2 = Y) of an identity class, the
//!   ground-truth functional map C = Φ_Yᵀ M_Y Φ_X[T] of TOSCA (T = identity between the
//!   originals) and of TACO (T = π_ŶX̂, `pairs/Y/X.txt`, composed from the maps), its
//!   Laplacian commutativity and orthogonality at k = 30, 50, 100 (Fig. 7), cached per pair
//!   as `OUT/cache/fmaps/X/Y.json`.

use serde::{Deserialize, Serialize};

use crate::pairs::compose;
use crate::spectral::{fmap_quality, functional_map, Eigenbasis};
use crate::store::cache::key;
use crate::store::eigen::ShapeSpectral;

/// The ks of Fig. 7 (the first k eigenfunctions, φ₀ included).
pub const FMAP_KS: [usize; 3] = [30, 50, 100];

/// One row of `fmaps.csv`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct FmapRow {
    /// `tosca` or `taco`.
    pub dataset: String,
    pub m1: String,
    pub m2: String,
    pub k: usize,
    /// ‖CΛ₁ − Λ₂C‖_F / ‖C‖_F.
    pub comm: f64,
    /// ‖CᵀC − I‖_F / √k.
    pub orth: f64,
}

/// One shape of a class in the fmaps stage: its spectral records and its maps.
pub struct FmapShape<'a> {
    pub spectral: &'a ShapeSpectral,
    /// π_M̂M and π_MM̂ (checked against the manifest), and the digests of their files.
    pub to_orig: Vec<u32>,
    pub from_orig: Vec<u32>,
    pub maps_sha: String,
}

/// The cache key of the pair (M1 = x, M2 = y): both eigenbases of both shapes, their
/// maps, the code.
pub fn pair_key(x: &FmapShape, y: &FmapShape, source: &str) -> String {
    key(&[
        "fmaps",
        &x.spectral.original.npz_sha256,
        &y.spectral.original.npz_sha256,
        &x.spectral.remesh.npz_sha256,
        &y.spectral.remesh.npz_sha256,
        &x.maps_sha,
        &y.maps_sha,
        source,
    ])
}

/// The rows of one ordered pair (M1 = a, M2 = b).
pub fn pair_rows(
    a: &FmapShape,
    b: &FmapShape,
    (a_orig, a_remesh): &(Eigenbasis, Eigenbasis),
    (b_orig, b_remesh): &(Eigenbasis, Eigenbasis),
) -> Vec<FmapRow> {
    let kmax = *FMAP_KS.iter().max().expect("ks");
    let identity: Vec<u32> = (0..b_orig.n() as u32).collect();
    // π_B̂Â: for each vertex of B̂, a vertex of Â (pairs/B/A.txt).
    let taco_map = compose(&b.to_orig, &a.from_orig);
    let mut rows = Vec::new();
    for (dataset, from, to, map) in [
        ("tosca", a_orig, b_orig, &identity),
        ("taco", a_remesh, b_remesh, &taco_map),
    ] {
        let c = functional_map(from, to, map, kmax);
        for k in FMAP_KS {
            let block = c.view((0, 0), (k, k)).into_owned();
            let (comm, orth) = fmap_quality(&block, &from.values[..k], &to.values[..k]);
            rows.push(FmapRow {
                dataset: dataset.to_string(),
                m1: a.spectral.name.clone(),
                m2: b.spectral.name.clone(),
                k,
                comm,
                orth,
            });
        }
    }
    rows
}
