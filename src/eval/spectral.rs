//! The spectral stages of `taco eval` (`../shared/docs/spectral.md`):
//! - `spectral`: per shape the eigenbases of the original and its remesh (101 pairs, unit
//!   area of the original for both, lumped mass unless `--mass consistent`), cached as
//!   `OUT/cache/eigen/NAME.{orig,remesh}.npz` (the format of `taco spectrum -o`) with a JSON
//!   record beside each (its key, the `.npz` sha256, eigenvalues, solver checks), and the
//!   relative differences of the first 100 spectral offsets (Fig. 5);
//! - `fmaps`: for every ordered same-class pair (M1 = X, M2 = Y) of an identity class, the
//!   ground-truth functional map C = Φ_Yᵀ M_Y Φ_X[T] of TOSCA (T = identity between the
//!   originals) and of TACO (T = π_ŶX̂, `pairs/Y/X.txt`, composed from the maps), its
//!   Laplacian commutativity and orthogonality at k = 30, 50, 100 (Fig. 7), cached per pair
//!   as `OUT/cache/fmaps/X/Y.json`.

use std::collections::{BTreeMap, BTreeSet};

use anyhow::{bail, Context, Result};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::cache::{key, Cache};
use crate::io::write_atomic;
use crate::manifest::sha256_hex;
use crate::mesh::Mesh;
use crate::pairs::compose;
use crate::spectral::{
    fmap_quality, functional_map, offset_differences, EigenChecks, EigenSettings, Eigenbasis,
    Laplacian, OffsetDifferences,
};

/// The ks of Fig. 7 (the first k eigenfunctions, φ₀ included).
pub const FMAP_KS: [usize; 3] = [30, 50, 100];

/// What the cache records beside one mesh's eigenbasis.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct EigenRecord {
    pub npz_sha256: String,
    /// Unit-area eigenvalues, ascending.
    pub values: Vec<f64>,
    pub checks: EigenChecks,
    /// Total area in the mesh's own units.
    pub area: f64,
}

/// Per shape: the spectral-offset differences of the remesh against the original.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ShapeSpectral {
    pub name: String,
    pub class: String,
    pub offsets: OffsetDifferences,
    /// area(M̂) / area(M).
    pub area_ratio: f64,
    pub original: EigenRecord,
    pub remesh: EigenRecord,
}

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

/// The inputs of one shape, read and checked against the manifest by the caller.
pub struct ShapeInputs<'a> {
    pub name: &'a str,
    pub class: &'a str,
    pub original_sha: &'a str,
    pub remesh_sha: &'a str,
    pub original: &'a dyn Fn() -> Result<Mesh>,
    pub remesh: &'a dyn Fn() -> Result<Mesh>,
}

/// The spectral machinery of one evaluation.
pub struct SpectralStage<'a> {
    pub cache: &'a Cache,
    pub settings: &'a EigenSettings,
    /// The code fingerprint (`Versions::source`).
    pub source: &'a str,
    /// Compute the eigenbases the cache lacks (else: only what is cached).
    pub compute: bool,
}

impl SpectralStage<'_> {
    fn settings_text(&self) -> String {
        serde_json::to_string(self.settings).expect("settings serialise")
    }

    /// The eigenbasis record of one mesh, from the cache or computed (and cached).
    pub(crate) fn eigenbasis(
        &self,
        stem: &str,
        key: &str,
        mesh: &dyn Fn() -> Result<Mesh>,
        area_of_original: Option<f64>,
    ) -> Result<Option<EigenRecord>> {
        let json = format!("eigen/{stem}.json");
        if let Some(r) = self.cache.get::<EigenRecord>(&json, key) {
            if self.cache.path(&format!("eigen/{stem}.npz")).exists() {
                return Ok(Some(r));
            }
        }
        if !self.compute {
            return Ok(None);
        }
        let mesh = mesh()?;
        let area = mesh.area();
        let scale = 1.0 / area_of_original.unwrap_or(area);
        let lap = Laplacian::new(&mesh, self.settings.mass, scale);
        let basis = Eigenbasis::compute(&lap, self.settings)?;
        tracing::debug!(
            "{stem}: {} eigenpairs in {:.2} s",
            basis.k(),
            basis.checks.seconds
        );
        let bytes = basis.npz_bytes(&lap.stiffness)?;
        write_atomic(&self.cache.path(&format!("eigen/{stem}.npz")), &bytes)?;
        let record = EigenRecord {
            npz_sha256: sha256_hex(&bytes),
            values: basis.values,
            checks: basis.checks,
            area,
        };
        self.cache.put(&json, key, &record)?;
        Ok(Some(record))
    }

    /// Loads a cached eigenbasis, checking its digest.
    pub fn load(&self, stem: &str, record: &EigenRecord) -> Result<Eigenbasis> {
        let path = self.cache.path(&format!("eigen/{stem}.npz"));
        let bytes =
            std::fs::read(&path).with_context(|| format!("{}: cannot read", path.display()))?;
        if sha256_hex(&bytes) != record.npz_sha256 {
            bail!(
                "{}: changed since it was computed (sha256 differs)",
                path.display()
            );
        }
        Eigenbasis::from_npz(&bytes).with_context(|| path.display().to_string())
    }

    /// The spectral stage of one shape: both eigenbases, then the offset differences
    /// (`None` when not computing and not cached).
    pub fn shape(&self, s: &ShapeInputs) -> Result<Option<ShapeSpectral>> {
        let settings = self.settings_text();
        let korig = key(&["eigen original", s.original_sha, &settings, self.source]);
        let Some(original) =
            self.eigenbasis(&format!("{}.orig", s.name), &korig, s.original, None)?
        else {
            return Ok(None);
        };
        let kremesh = key(&[
            "eigen remesh",
            s.remesh_sha,
            s.original_sha,
            &settings,
            self.source,
        ]);
        let Some(remesh) = self.eigenbasis(
            &format!("{}.remesh", s.name),
            &kremesh,
            s.remesh,
            Some(original.area),
        )?
        else {
            return Ok(None);
        };
        Ok(Some(ShapeSpectral {
            name: s.name.to_string(),
            class: s.class.to_string(),
            offsets: offset_differences(&original.values, &remesh.values),
            area_ratio: remesh.area / original.area,
            original,
            remesh,
        }))
    }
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
    stage: &SpectralStage,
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
