//! The geodesic stage of `taco eval` (paper §4.2, Fig. 6; `docs/metrics.md`):
//! per shape, the distortion of eq. 4 of π_MM̂ over k = min(N, |V|) geodesic FPS samples of
//! M (N = 5000 unless `--geodesic-samples`), with heat-method distances (intrinsic Delaunay,
//! t = (2·h_rms)²) on M and M̂; δ_M = the largest sample distance. Cached per shape as
//! `OUT/cache/geodesic/NAME.json`.

use anyhow::Result;
use serde::{Deserialize, Serialize};

use crate::geodesics::{distortion, farthest_point_samples, HeatGeodesics};
use crate::mesh::Mesh;
use crate::store::cache::{key, Cache};

/// The heat method's time-step factor for eq. 4 (the doc's recommended setting).
pub const DISTORTION_C: f64 = 2.0;

/// The paper's bound on the distortion of its ground truth (eq. 4): 2.2 % of δ_M.
pub const PAPER_DISTORTION_BOUND: f64 = 0.022;

/// Eq. 4 of one shape.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ShapeGeodesic {
    pub name: String,
    pub class: String,
    /// A fraction of δ_M (the paper's "2.2 %" is 0.022).
    pub distortion: f64,
    /// δ_M: the largest geodesic distance among the samples, in the original's units.
    pub diameter: f64,
    pub samples: usize,
    /// Distinct images π(s_i) of the samples on M̂.
    pub unique_images: usize,
    pub seconds: f64,
}

/// What one shape's geodesic stage reads (checked against the manifest by the caller).
pub struct GeodesicInputs<'a> {
    pub name: &'a str,
    pub class: &'a str,
    pub original_sha: &'a str,
    pub remesh_sha: &'a str,
    pub map_sha: &'a str,
    pub original: &'a dyn Fn() -> Result<Mesh>,
    pub remesh: &'a dyn Fn() -> Result<Mesh>,
    /// π_MM̂ (`maps/NAME.from_orig.txt`).
    pub from_orig: &'a dyn Fn() -> Result<Vec<u32>>,
}

/// Eq. 4 of one shape from the cache, or computed when `compute` (and cached).
pub fn shape(
    cache: &Cache,
    s: &GeodesicInputs,
    samples: usize,
    source: &str,
    compute: bool,
) -> Result<Option<ShapeGeodesic>> {
    let k = key(&[
        "geodesic",
        s.original_sha,
        s.remesh_sha,
        s.map_sha,
        &samples.to_string(),
        &DISTORTION_C.to_string(),
        source,
    ]);
    let rel = format!("geodesic/{}.json", s.name);
    if let Some(g) = cache.get::<ShapeGeodesic>(&rel, &k) {
        return Ok(Some(g));
    }
    if !compute {
        return Ok(None);
    }
    let t = std::time::Instant::now();
    let (orig, remesh, map) = ((s.original)()?, (s.remesh)()?, (s.from_orig)()?);
    let ((fps, a), b) = rayon::join(
        || {
            let fps = farthest_point_samples(&orig, samples);
            (fps, HeatGeodesics::new(&orig, DISTORTION_C))
        },
        || HeatGeodesics::new(&remesh, DISTORTION_C),
    );
    let (a, b) = (a?, b?);
    let (d, diameter, unique_images) = distortion(&a, &b, &fps, &map)?;
    let g = ShapeGeodesic {
        name: s.name.to_string(),
        class: s.class.to_string(),
        distortion: d,
        diameter,
        samples: fps.len(),
        unique_images,
        seconds: t.elapsed().as_secs_f64(),
    };
    tracing::debug!(
        "{}: geodesic distortion {:.5} over {} samples ({:.1} s)",
        s.name,
        d,
        fps.len(),
        g.seconds
    );
    cache.put(&rel, &k, &g)?;
    Ok(Some(g))
}
