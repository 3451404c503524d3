//! Stage 5: the paper's mesh-quality evaluation (§4.1) of a build folder (`taco eval OUT`).
//!
//! Per shape, for the original and its remesh: CGAL topology (manifoldness, components,
//! boundary loops, genus) and counts; Hausdorff and Chamfer distances with exact
//! point–triangle distances over all vertices, both directions, after the paper's
//! normalisation (centre = area-weighted surface centroid of the original at the origin,
//! uniform scale so the original fits in [−1, 1]³, the same transform applied to the
//! remesh); `hausdorff_rel_diag` = raw Hausdorff / original bbox diagonal (MeshLab's
//! convention). Per class: averages, count spread, degree histograms, shared-edge ratio.
//! Writes `OUT/report/`: `quality.csv`, `classes.csv`, `summary.md` and figures (SVG, PNG).
//!
//! Evaluation is bound to its inputs: every original and remesh read is checked against
//! the sha256 the manifest recorded, and a changed file is refused (that shape fails,
//! named, and the others are evaluated).
//!
//! Data flows one way: measurements ([`shape_quality`]) → [`aggregate`] → figures →
//! report (which embeds the figures).

pub mod aggregate;
mod figures;
mod report;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use rayon::prelude::*;
use serde::Serialize;

use crate::distance::TriangleTree;
use crate::io::read_mesh;
use crate::manifest::{sha256_hex, Manifest, RatioStats, ShapeRecord};
use crate::mesh::Mesh;
use crate::progress::Observer;
use crate::surface::{check, SurfaceReport};

/// Vertex degrees at or above this share the last histogram bin.
pub const MAX_DEGREE: usize = 12;

/// Everything measured on one shape.
#[derive(Clone, Debug, Serialize)]
pub struct ShapeQuality {
    pub name: String,
    pub class: String,
    pub vertices: usize,
    pub faces: usize,
    pub remesh_vertices: usize,
    pub remesh_faces: usize,
    pub original: SurfaceReport,
    pub remesh: SurfaceReport,
    /// After normalisation: max of both one-sided maxima.
    pub hausdorff: f64,
    /// After normalisation: mean squared distance, both directions, summed.
    pub chamfer: f64,
    /// Raw Hausdorff over the original's bbox diagonal.
    pub hausdorff_rel_diag: f64,
    /// Raw one-sided maxima over the diagonal: remesh → original, original → remesh.
    pub remesh_to_orig_rel_diag: f64,
    pub orig_to_remesh_rel_diag: f64,
    /// Vertex-degree histograms, bins 0..=MAX_DEGREE (last = MAX_DEGREE or more).
    pub degrees: [usize; MAX_DEGREE + 1],
    pub remesh_degrees: [usize; MAX_DEGREE + 1],
}

impl ShapeQuality {
    /// Manifold, one component per original component, same boundary loops and genus.
    pub fn topology_kept(&self) -> bool {
        self.remesh.manifold()
            && self.remesh.components == self.original.components
            && self.remesh.boundary_cycles == self.original.boundary_cycles
            && self.remesh.genus == self.original.genus
    }
}

/// The similarity transform of the paper: x ↦ (x − c)·s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Normalisation {
    pub centre: [f64; 3],
    pub scale: f64,
}

impl Normalisation {
    /// Centre = area-weighted surface centroid; scale = 1 / largest |coordinate − centre|.
    pub fn of(mesh: &Mesh) -> Normalisation {
        let centre = mesh.surface_centroid();
        let extent = mesh
            .positions
            .iter()
            .flat_map(|p| (0..3).map(move |k| (p[k] - centre[k]).abs()))
            .fold(0.0f64, f64::max);
        Normalisation {
            centre,
            scale: if extent > 0.0 { 1.0 / extent } else { 1.0 },
        }
    }

    pub fn apply(&self, mesh: &Mesh) -> Mesh {
        let mut m = mesh.clone();
        for p in &mut m.positions {
            for (x, c) in p.iter_mut().zip(self.centre) {
                *x = (*x - c) * self.scale;
            }
        }
        m
    }
}

fn histogram(mesh: &Mesh) -> [usize; MAX_DEGREE + 1] {
    let mut h = [0usize; MAX_DEGREE + 1];
    for d in mesh.vertex_degrees() {
        h[(d as usize).min(MAX_DEGREE)] += 1;
    }
    h
}

/// Squared vertex-to-surface distances both ways.
fn distances(a: &Mesh, b: &Mesh) -> Result<(Vec<f64>, Vec<f64>)> {
    let ab = TriangleTree::new(b)?.sq_distances(&a.positions)?;
    let ba = TriangleTree::new(a)?.sq_distances(&b.positions)?;
    Ok((ab, ba))
}

fn max_sqrt(d: &[f64]) -> f64 {
    d.iter().copied().fold(0.0, f64::max).sqrt()
}

fn mean(d: &[f64]) -> f64 {
    d.iter().sum::<f64>() / d.len().max(1) as f64
}

/// Measures one shape of a build.
pub fn shape_quality(original: &Mesh, remesh: &Mesh, record: &ShapeRecord) -> Result<ShapeQuality> {
    let diag = original.bbox_diagonal();
    let (o2r, r2o) = distances(original, remesh)?;
    // Normalising is a similarity: every distance scales by s (squared ones by s²), so the
    // raw distances serve both conventions.
    let s = Normalisation::of(original).scale;
    Ok(ShapeQuality {
        name: record.name.clone(),
        class: record.class.clone(),
        vertices: original.n_vertices(),
        faces: original.n_faces(),
        remesh_vertices: remesh.n_vertices(),
        remesh_faces: remesh.n_faces(),
        original: check(original)?,
        remesh: check(remesh)?,
        hausdorff: s * max_sqrt(&o2r).max(max_sqrt(&r2o)),
        chamfer: s * s * (mean(&r2o) + mean(&o2r)),
        hausdorff_rel_diag: max_sqrt(&o2r).max(max_sqrt(&r2o)) / diag,
        remesh_to_orig_rel_diag: max_sqrt(&r2o) / diag,
        orig_to_remesh_rel_diag: max_sqrt(&o2r) / diag,
        degrees: histogram(original),
        remesh_degrees: histogram(remesh),
    })
}

/// What `evaluate` produced.
pub struct Evaluation {
    pub shapes: Vec<ShapeQuality>,
    /// (shape name, error), in name order.
    pub failures: Vec<(String, String)>,
    pub classes: Vec<aggregate::ClassQuality>,
}

/// How to evaluate.
#[derive(Clone, Debug, Default)]
pub struct EvalOptions {
    /// Worker threads (0 or 1: one).
    pub jobs: usize,
    /// The originals' folder, when it moved since the build (default: the manifest's
    /// `input`, relative to the build folder).
    pub input: Option<PathBuf>,
}

/// Reads `path` and checks it against the sha256 the manifest recorded.
fn read_verified(path: &Path, sha256: Option<&String>, what: &str) -> Result<Mesh> {
    let bytes = std::fs::read(path).with_context(|| format!("{}: cannot read", path.display()))?;
    match sha256 {
        Some(expected) if *expected == sha256_hex(&bytes) => {}
        Some(_) => bail!(
            "{}: the {what} changed since the build (sha256 differs from the manifest):              rebuild, or restore the file",
            path.display()
        ),
        None => bail!("{}: the manifest records no digest for it", path.display()),
    }
    drop(bytes);
    Ok(read_mesh(path)?)
}

/// Measures one shape of the build in `out`, originals in `input`.
fn evaluate_shape(out: &Path, input: &Path, s: &ShapeRecord) -> Result<ShapeQuality> {
    let orig = read_verified(&input.join(&s.input), Some(&s.input_sha256), "original")?;
    let rel = s.remesh_path();
    let remesh = read_verified(&out.join(&rel), s.outputs.get(&rel), "remesh")?;
    shape_quality(&orig, &remesh, s)
}

/// Evaluates the build in `out` (originals found through its manifest, or in
/// `opts.input`) and writes `out/report/`; progress goes to `observer` (stage `eval`).
pub fn evaluate(out: &Path, opts: &EvalOptions, observer: &dyn Observer) -> Result<Evaluation> {
    let manifest = Manifest::read(out)?;
    let input = opts
        .input
        .clone()
        .unwrap_or_else(|| manifest.input_dir(out));
    if !input.is_dir() {
        bail!(
            "the originals' folder {} does not exist (moved since the build? give it with --input DIR)",
            input.display()
        );
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.jobs.max(1))
        .build()?;
    observer.begin("eval", manifest.shapes.len());
    let results: Vec<Result<ShapeQuality>> = pool.install(|| {
        manifest
            .shapes
            .par_iter()
            .map(|s| {
                let r = evaluate_shape(out, &input, s)
                    .with_context(|| format!("evaluating {}", s.name));
                observer.advance("eval", &s.name);
                r
            })
            .collect()
    });
    observer.end("eval");
    let mut shapes = Vec::new();
    let mut failures = Vec::new();
    for (s, r) in manifest.shapes.iter().zip(results) {
        match r {
            Ok(q) => shapes.push(q),
            Err(e) => failures.push((s.name.clone(), format!("{e:#}"))),
        }
    }
    let ratios: BTreeMap<String, Option<RatioStats>> = manifest
        .classes
        .iter()
        .map(|c| (c.name.clone(), c.shared_edge_ratio.clone()))
        .collect();
    let classes = aggregate::classes(&shapes, &ratios);
    let dir = out.join("report");
    figures::write_all(&dir, &classes)?;
    report::write(&dir, &shapes, &classes, &failures)?;
    Ok(Evaluation {
        shapes,
        failures,
        classes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normalisation_fits_the_cube_and_is_shared() {
        let m = crate::synth::torus(20, 10, 3.0, 1.0);
        let n = Normalisation::of(&m);
        let a = n.apply(&m);
        let ext = a
            .positions
            .iter()
            .flatten()
            .fold(0.0f64, |x, y| x.max(y.abs()));
        assert!((ext - 1.0).abs() < 1e-12);
        assert!(
            n.centre.iter().all(|c| c.abs() < 1e-12),
            "symmetric torus is centred at 0"
        );
        assert!((n.scale - 0.25).abs() < 1e-12);
    }

    #[test]
    fn a_mesh_against_itself_has_zero_distances() {
        let m = crate::synth::icosphere(2, 2.0);
        let rec = ShapeRecord {
            name: "s".into(),
            class: "s".into(),
            input: String::new(),
            input_sha256: String::new(),
            connectivity_sha256: String::new(),
            vertices: 0,
            faces: 0,
            ls3_vertices: 0,
            ls3_faces: 0,
            remesh_vertices: 0,
            remesh_faces: 0,
            stats: Default::default(),
            maps_seconds: 0.0,
            outputs: Default::default(),
        };
        let q = shape_quality(&m, &m, &rec).unwrap();
        assert!(q.hausdorff < 1e-12 && q.chamfer < 1e-24 && q.topology_kept());
        // A sphere of radius 2 against radius 2.1: Hausdorff 0.1 raw, 0.05 normalised
        // (within the chord error of the icosphere), Chamfer ≈ 2·0.05².
        let mut big = m.clone();
        for p in &mut big.positions {
            *p = p.map(|x| x * 1.05);
        }
        let q = shape_quality(&m, &big, &rec).unwrap();
        assert!((q.hausdorff - 0.05).abs() < 0.01, "{}", q.hausdorff);
        assert!((q.hausdorff_rel_diag - 0.1 / m.bbox_diagonal()).abs() < 0.002);
        assert!(
            (q.chamfer / (2.0 * 0.05 * 0.05) - 1.0).abs() < 0.3,
            "{}",
            q.chamfer
        );
        assert_eq!(q.degrees, q.remesh_degrees);
    }
}
