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

use std::collections::{BTreeMap, BTreeSet};

use anyhow::Result;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::pairs::compose;
use crate::spectral::{fmap_quality, functional_map, Eigenbasis};
use crate::store::cache::key;
use crate::store::eigen::{EigenCache, ShapeSpectral};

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

/// The fmaps stage of one class: every ordered pair (x, y) of `shapes`, both ground
/// truths, every k, in pair order. A pair the cache lacks is computed when
/// `computes(x, y)` (indices into `shapes`), else left out of the rows.
pub fn class_fmaps(
    stage: &EigenCache,
    shapes: &[FmapShape],
    computes: &(dyn Fn(usize, usize) -> bool + Sync),
    pool: &rayon::ThreadPool,
) -> Result<Vec<FmapRow>> {
    let ordered: Vec<(usize, usize)> = (0..shapes.len())
        .flat_map(|x| {
            (0..shapes.len())
                .filter(move |&y| y != x)
                .map(move |y| (x, y))
        })
        .collect();
    let pair_key = |x: &FmapShape, y: &FmapShape| {
        key(&[
            "fmaps",
            &x.spectral.original.npz_sha256,
            &y.spectral.original.npz_sha256,
            &x.spectral.remesh.npz_sha256,
            &y.spectral.remesh.npz_sha256,
            &x.maps_sha,
            &y.maps_sha,
            stage.source,
        ])
    };
    let rel = |x: &FmapShape, y: &FmapShape| {
        format!("fmaps/{}/{}.json", x.spectral.name, y.spectral.name)
    };
    let mut rows: BTreeMap<(usize, usize), Vec<FmapRow>> = ordered
        .iter()
        .filter_map(|&(x, y)| {
            let (a, b) = (&shapes[x], &shapes[y]);
            stage
                .cache
                .get::<Vec<FmapRow>>(&rel(a, b), &pair_key(a, b))
                .map(|r| ((x, y), r))
        })
        .collect();
    let missing: Vec<(usize, usize)> = ordered
        .iter()
        .copied()
        .filter(|&(x, y)| !rows.contains_key(&(x, y)) && computes(x, y))
        .collect();
    if !missing.is_empty() {
        // The bases these pairs need, loaded once (the largest class, michael: 40 bases,
        // 1.7 GB).
        let needed: BTreeSet<usize> = missing.iter().flat_map(|&(x, y)| [x, y]).collect();
        let bases: BTreeMap<usize, (Eigenbasis, Eigenbasis)> = pool.install(|| {
            needed
                .par_iter()
                .map(|&i| {
                    let s = &shapes[i].spectral;
                    let n = &s.name;
                    Ok((
                        i,
                        (
                            stage.load(&format!("{n}.orig"), &s.original)?,
                            stage.load(&format!("{n}.remesh"), &s.remesh)?,
                        ),
                    ))
                })
                .collect::<Result<_>>()
        })?;
        let computed = pool.install(|| {
            missing
                .par_iter()
                .map(|&(x, y)| {
                    let (a, b) = (&shapes[x], &shapes[y]);
                    let r = pair_rows(a, b, &bases[&x], &bases[&y]);
                    stage.cache.put(&rel(a, b), &pair_key(a, b), &r)?;
                    Ok(r)
                })
                .collect::<Result<Vec<Vec<FmapRow>>>>()
        })?;
        rows.extend(missing.iter().copied().zip(computed));
    }
    Ok(rows.into_values().flatten().collect())
}

/// The rows of one ordered pair (M1 = a, M2 = b).
fn pair_rows(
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
