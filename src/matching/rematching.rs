//! ReMatching (Maggioli, Baieri, Rodolà, Melzi, ECCV 2024; the doc's §5): both shapes
//! remeshed to a low resolution that keeps their topology ([`crate::lowres`]), FMaps and
//! ZoomOut between the low-resolution meshes, and the dense map from the last functional
//! map through the extended bases Φ̃ = U Φ_low (U: the barycentric weight map, so Φ̃ is the
//! low-resolution basis interpolated at every input vertex).
//!
//! Landmarks go to the low-resolution vertex nearest to each (3-D, exact). The
//! low-resolution eigenbases (the same settings as the dense ones: 101 pairs, cotangent
//! Laplacian, lumped mass, unit area) are cached in `OUT/cache/eigen/lowres/` under a
//! digest of the low-resolution mesh.

use anyhow::{bail, Context, Result};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use super::fmaps::{fmaps, FmapsResult, FmapsSettings};
use super::zoomout::{zoomout_steps, ZoomOutSettings};
use super::{fmap_from_bases, p2p_from_bases, p2p_from_fmap, ShapeMass, SpectralShape};
use crate::io::sha256_hex;
use crate::io::{mesh_bytes, MeshFormat};
use crate::lowres::lowres;
use crate::mesh::Mesh;
use crate::nn::{nearest_map, NnSearch};
use crate::spectral::EigenSettings;
use crate::store::cache::{key, Cache};
use crate::store::eigen::EigenCache;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RematchingSettings {
    /// Samples of the low-resolution remesher (the repair adds some).
    pub samples: usize,
}

impl Default for RematchingSettings {
    fn default() -> Self {
        RematchingSettings { samples: 3000 }
    }
}

/// One shape reduced for matching (ReMatching: its low-resolution mesh; Scalable FMaps:
/// its samples).
pub struct LowShape {
    /// The unit-area eigenbasis of the reduced shape (one row per reduced vertex).
    pub low: SpectralShape,
    /// n × k: the reduced eigenfunctions interpolated at the input's vertices (U Φ_low).
    pub extended: DMatrix<f64>,
    /// Per input vertex, its nearest reduced vertex (3-D), for the landmarks.
    pub nearest_low: Vec<u32>,
    /// The input's mass M (lumped, unit area) when `extended` is M-orthonormal: Scalable
    /// FMaps, whose Ā = Uᵀ M U makes U Φ̄ so exactly. None for ReMatching's barycentric
    /// extension, which is orthonormal only approximately.
    pub extended_mass: Option<ShapeMass>,
}

impl LowShape {
    /// From a reduced basis, the reduced vertices' positions and, per input vertex, its
    /// interpolation weights on reduced vertices (a row of U).
    pub fn assemble<'r>(
        mesh: &Mesh,
        low: SpectralShape,
        low_positions: &[[f64; 3]],
        row: impl Fn(usize) -> &'r [(u32, f64)],
        extended_mass: Option<ShapeMass>,
    ) -> Result<LowShape> {
        let extended = DMatrix::from_fn(mesh.n_vertices(), low.k(), |x, j| {
            row(x)
                .iter()
                .map(|&(v, w)| w * low.vectors[(v as usize, j)])
                .sum()
        });
        Ok(LowShape {
            nearest_low: nearest_map(low_positions, &mesh.positions)?,
            low,
            extended,
            extended_mass,
        })
    }
}

impl LowShape {
    /// Remeshes `mesh` (stem `DATASET/NAME`, for the cache), takes the low-resolution
    /// eigenbasis from `cache` (computed there when missing) and extends it.
    pub fn new(
        mesh: &Mesh,
        stem: &str,
        s: &RematchingSettings,
        cache: &Cache,
        source: &str,
    ) -> Result<LowShape> {
        let manifold = crate::surface::check(mesh)?.manifold();
        let r = lowres(mesh, s.samples, manifold).context("low-resolution remesh")?;
        let digest = sha256_hex(&mesh_bytes(&r.mesh, MeshFormat::Off));
        let settings = EigenSettings::default();
        let stage = EigenCache {
            cache,
            settings: &settings,
            source,
            compute: true,
        };
        let k = key(&[
            "eigen lowres",
            &digest,
            &serde_json::to_string(&settings).expect("settings serialise"),
            source,
        ]);
        let stem = format!("lowres/{stem}-{}", s.samples);
        let record = stage
            .eigenbasis(&stem, &k, &|| Ok(r.mesh.clone()), None)?
            .context("low-resolution eigenbasis")?;
        let low = SpectralShape::from_eigenbasis(stage.load(&stem, &record)?, 1.0)?;
        LowShape::assemble(
            mesh,
            low,
            &r.mesh.positions,
            |x| &r.weights.rows[x][..],
            None,
        )
    }
}

/// A pair through reduced shapes (ReMatching's low-resolution meshes, Scalable FMaps'
/// samples): FMaps and ZoomOut on the reduced bases, then the dense map A → B from the
/// last functional map through the extended bases, refined by `dense_iterations` steps
/// T → C = Φ̃_Aᵀ M_A Φ̃_B[T] → T at ZoomOut's last size (0 for none; more need A's
/// `extended_mass`, M_A); also the FMaps optimisation.
#[allow(clippy::too_many_arguments)]
pub fn match_reduced(
    a: &LowShape,
    b: &LowShape,
    lm_a: &[u32],
    lm_b: &[u32],
    fm: &FmapsSettings,
    zo: &ZoomOutSettings,
    dense_iterations: usize,
    nn: NnSearch,
    seed: u32,
) -> Result<(Vec<u32>, FmapsResult)> {
    let carry = |s: &LowShape, lm: &[u32]| -> Vec<u32> {
        lm.iter().map(|&v| s.nearest_low[v as usize]).collect()
    };
    let r = fmaps(&a.low, &b.low, &carry(a, lm_a), &carry(b, lm_b), fm)?;
    let t0 = p2p_from_fmap(&r.c, &a.low, &b.low, nn, seed, None)?;
    let (mut c, _) = zoomout_steps(&t0, &a.low, &b.low, zo, nn, seed)?;
    let mut t = p2p_from_bases(&c, &a.extended, &b.extended, nn, seed, None)?;
    if dense_iterations > 0 {
        let Some(mass_a) = &a.extended_mass else {
            bail!("dense iterations need an extended basis orthonormal in the input's mass");
        };
        let k = c.nrows();
        for _ in 0..dense_iterations {
            c = fmap_from_bases(&t, &a.extended, mass_a, &b.extended, k, k);
            t = p2p_from_bases(&c, &a.extended, &b.extended, nn, seed, Some(&t))?;
        }
    }
    Ok((t, r))
}
