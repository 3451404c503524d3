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
pub mod geodesic;
pub mod spectral;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use rayon::prelude::*;
use regex_lite::Regex;
use serde::{Deserialize, Serialize};

use crate::distance::TriangleTree;
use crate::io::read_mesh;
use crate::manifest::{ClassGroundTruth, Manifest, RatioStats, ShapeRecord};
use crate::mesh::Mesh;
use crate::progress::Observer;
use crate::runner::{self, Item, Lookup, Runner, Stage};
use crate::shard::Portion;
use crate::spectral::{EigenSettings, Eigenbasis};
use crate::store::cache::{key, Cache};
use crate::store::eigen::{EigenCache, ShapeInputs, ShapeSpectral};
use crate::store::{verified_map, verified_read, verify};
use crate::surface::{check, SurfaceReport};
use geodesic::{GeodesicInputs, ShapeGeodesic};
use spectral::{pair_key, pair_rows, FmapRow, FmapShape};

/// Vertex degrees at or above this share the last histogram bin.
pub const MAX_DEGREE: usize = 12;

/// Everything measured on one shape by the distances stage.
#[derive(Clone, Debug, Serialize, Deserialize)]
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

/// Hausdorff and Chamfer distances between an original and its remesh, both directions,
/// exact point–triangle distances from every vertex.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceDistances {
    /// Symmetric Hausdorff distance after the paper's normalisation ([`Normalisation`]).
    pub hausdorff: f64,
    /// Chamfer distance (sum of the mean squared distances both ways), normalised.
    pub chamfer: f64,
    /// Raw Hausdorff distance over the original's bbox diagonal (MeshLab's convention).
    pub hausdorff_rel_diag: f64,
    /// Raw max distance remesh → original over the diagonal.
    pub remesh_to_orig_rel_diag: f64,
    /// Raw max distance original → remesh over the diagonal.
    pub orig_to_remesh_rel_diag: f64,
}

/// Distances of the report's quality columns.
pub fn surface_distances(original: &Mesh, remesh: &Mesh) -> Result<SurfaceDistances> {
    let diag = original.bbox_diagonal();
    let (o2r, r2o) = distances(original, remesh)?;
    // Normalising is a similarity: every distance scales by s (squared ones by s²), so the
    // raw distances serve both conventions.
    let s = Normalisation::of(original).scale;
    Ok(SurfaceDistances {
        hausdorff: s * max_sqrt(&o2r).max(max_sqrt(&r2o)),
        chamfer: s * s * (mean(&r2o) + mean(&o2r)),
        hausdorff_rel_diag: max_sqrt(&o2r).max(max_sqrt(&r2o)) / diag,
        remesh_to_orig_rel_diag: max_sqrt(&r2o) / diag,
        orig_to_remesh_rel_diag: max_sqrt(&o2r) / diag,
    })
}

/// Measures one shape of a build.
pub fn shape_quality(original: &Mesh, remesh: &Mesh, record: &ShapeRecord) -> Result<ShapeQuality> {
    let d = surface_distances(original, remesh)?;
    Ok(ShapeQuality {
        name: record.name.clone(),
        class: record.class.clone(),
        vertices: original.n_vertices(),
        faces: original.n_faces(),
        remesh_vertices: remesh.n_vertices(),
        remesh_faces: remesh.n_faces(),
        original: check(original)?,
        remesh: check(remesh)?,
        hausdorff: d.hausdorff,
        chamfer: d.chamfer,
        hausdorff_rel_diag: d.hausdorff_rel_diag,
        remesh_to_orig_rel_diag: d.remesh_to_orig_rel_diag,
        orig_to_remesh_rel_diag: d.orig_to_remesh_rel_diag,
        degrees: histogram(original),
        remesh_degrees: histogram(remesh),
    })
}

/// The stages of an evaluation (`--metrics`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, clap::ValueEnum)]
pub enum Metric {
    /// Topology, Hausdorff and Chamfer distances, degrees (paper §4.1, Fig. 3).
    Distances,
    /// Eigenbases of originals and remeshes, spectral-offset differences (Fig. 5).
    Spectral,
    /// Ground-truth functional maps of TOSCA and TACO (Fig. 7); computes eigenbases too.
    Fmaps,
    /// Geodesic distortion of π_MM̂, eq. 4 over FPS samples (Fig. 6).
    Geodesic,
}

/// What `evaluate` produced. A stage not selected contributes what the cache holds.
pub struct Evaluation {
    pub shapes: Vec<ShapeQuality>,
    pub spectral: Vec<ShapeSpectral>,
    pub geodesic: Vec<ShapeGeodesic>,
    pub fmaps: Vec<FmapRow>,
    /// (shape or class name, error), in name order.
    pub failures: Vec<(String, String)>,
    /// Shapes read without error (a shape shard: its own shapes).
    pub evaluated: usize,
    /// Per class: the distances' aggregates, the spectral offsets' means.
    pub classes: Vec<aggregate::ClassQuality>,
    pub spectral_classes: Vec<aggregate::ClassSpectral>,
    /// The build's challenge track.
    pub track: crate::track::Track,
}

/// How to evaluate.
#[derive(Clone, Debug)]
pub struct EvalOptions {
    /// Worker threads (0 or 1: one).
    pub jobs: usize,
    /// The originals' folder, when it moved since the build (default: the manifest's
    /// `input`, relative to the build folder).
    pub input: Option<PathBuf>,
    /// Stages to compute (default: all).
    pub metrics: Vec<Metric>,
    /// Eigenproblem settings of the spectral stages (default: 101 pairs, lumped mass).
    pub eigen: EigenSettings,
    /// FPS samples of eq. 4 (default 5000; all vertices of smaller meshes).
    pub geodesic_samples: usize,
    /// Only the shapes whose name matches (and the pairs of two such shapes).
    pub only: Option<Regex>,
    /// Everything (default), one shard's items, or the merge of the shards' results.
    pub portion: Portion,
    /// With [`Portion::Shard`]: the shard's half of the evaluation.
    pub shard_stage: ShardStage,
}

/// The two halves of a sharded evaluation: the per-shape stages (distances, spectral,
/// geodesic: shard K evaluates the shapes at positions `p % N == K` of the manifest's
/// shape list, the shapes its build shard remeshed), then the pair stage (fmaps: the
/// ordered same-class pairs, class by class in manifest order, at positions `p % N == K`),
/// which reads the eigenbases the shape stage cached.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum ShardStage {
    #[default]
    Shapes,
    Pairs,
}

impl ShardStage {
    fn part_name(self) -> &'static str {
        match self {
            ShardStage::Shapes => "eval-shapes",
            ShardStage::Pairs => "eval-pairs",
        }
    }
}

impl Default for EvalOptions {
    fn default() -> Self {
        EvalOptions {
            jobs: 1,
            input: None,
            metrics: vec![
                Metric::Distances,
                Metric::Spectral,
                Metric::Fmaps,
                Metric::Geodesic,
            ],
            eigen: EigenSettings::default(),
            geodesic_samples: 5000,
            only: None,
            portion: Portion::All,
            shard_stage: ShardStage::Shapes,
        }
    }
}

/// Where an evaluation that writes the report records its settings (inside `OUT/cache`),
/// so that `taco report` reads the same cache entries back.
pub const EVAL_RECORD: &str = "eval/settings.json";

/// The settings the cached results of the last reporting evaluation are keyed by.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvalRecord {
    pub eigen: EigenSettings,
    pub geodesic_samples: usize,
    /// `--only`'s regular expression.
    pub only: Option<String>,
}

impl EvalOptions {
    /// Options that compute nothing and read back what the evaluation of `record` cached
    /// (a stage not selected contributes what the cache holds).
    pub fn cached(record: &EvalRecord, jobs: usize, input: Option<PathBuf>) -> Result<EvalOptions> {
        let only = match &record.only {
            Some(r) => Some(Regex::new(r).with_context(|| format!("the recorded --only {r}"))?),
            None => None,
        };
        Ok(EvalOptions {
            jobs,
            input,
            metrics: Vec::new(),
            eigen: record.eigen.clone(),
            geodesic_samples: record.geodesic_samples,
            only,
            ..Default::default()
        })
    }

    /// What every shard of `stage` must share with its merge (the code included).
    fn stage_settings(&self, stage: ShardStage, source: &str) -> String {
        let text = match stage {
            ShardStage::Shapes => format!(
                "{:?} {} {:?}",
                self.metrics, self.geodesic_samples, self.eigen
            ),
            ShardStage::Pairs => format!("{:?}", self.eigen),
        };
        key(&[stage.part_name(), &text, source])
    }
}

/// Everything evaluated of one shape.
struct ShapeResult {
    quality: Option<ShapeQuality>,
    spectral: Option<ShapeSpectral>,
    geodesic: Option<ShapeGeodesic>,
}

impl ShapeResult {
    /// The per-shape stages of `metrics` this result lacks.
    fn lacking(&self, metrics: &[Metric]) -> Vec<&'static str> {
        let wants = |m: Metric| metrics.contains(&m);
        [
            (
                wants(Metric::Distances) && self.quality.is_none(),
                "distances",
            ),
            (
                (wants(Metric::Spectral) || wants(Metric::Fmaps)) && self.spectral.is_none(),
                "eigenbases",
            ),
            (
                wants(Metric::Geodesic) && self.geodesic.is_none(),
                "geodesic distortion",
            ),
        ]
        .into_iter()
        .filter_map(|(lacks, what)| lacks.then_some(what))
        .collect()
    }
}

/// The per-shape stages of one shape: inputs verified, then each stage from the cache or
/// computed when selected.
///
/// On a track with data (`noise`), the distances and the spectra are the data's (what the
/// methods get, against the original surface) and the geodesic distortion the clean
/// remesh's (geodesics are measured on it).
fn evaluate_shape(job: &Job, s: &ShapeRecord) -> Result<ShapeResult> {
    let orig_path = job.input.join(&s.input);
    let orig_sha = verify(&orig_path, Some(&s.input_sha256), "original")?;
    let output = |rel: String| -> Result<(PathBuf, String)> {
        let path = job.out.join(&rel);
        let sha = verify(&path, s.outputs.get(&rel), "remesh")?;
        Ok((path, sha))
    };
    let (remesh_path, remesh_sha) = output(s.data_path())?;
    let (surface_path, surface_sha) = if s.data_path() == s.remesh_path() {
        (remesh_path.clone(), remesh_sha.clone())
    } else {
        output(s.remesh_path())?
    };
    let read_orig = || -> Result<Mesh> { Ok(read_mesh(&orig_path)?) };
    let read_remesh = || -> Result<Mesh> { Ok(read_mesh(&remesh_path)?) };
    let read_surface = || -> Result<Mesh> { Ok(read_mesh(&surface_path)?) };
    let dkey = key(&["distances", &orig_sha, &remesh_sha, job.source]);
    let drel = format!("distances/{}.json", s.name);
    let quality = match job.cache.get::<ShapeQuality>(&drel, &dkey) {
        Some(q) => Some(q),
        None if job.metrics.contains(&Metric::Distances) => {
            let q = shape_quality(&read_orig()?, &read_remesh()?, s)?;
            job.cache.put(&drel, &dkey, &q)?;
            Some(q)
        }
        None => None,
    };
    let spectral = job.spectral.shape(&ShapeInputs {
        name: &s.name,
        class: &s.class,
        original_sha: &orig_sha,
        remesh_sha: &remesh_sha,
        original: &read_orig,
        remesh: &read_remesh,
    })?;
    let map_rel = format!("maps/{}.from_orig.txt", s.name);
    let map_path = job.out.join(&map_rel);
    let (map_bytes, map_sha) = verified_read(&map_path, s.outputs.get(&map_rel), "map")?;
    let read_map = || -> Result<Vec<u32>> {
        crate::maps::from_text(&map_bytes, s.vertices, s.remesh_vertices)
            .with_context(|| map_path.display().to_string())
    };
    let geodesic = geodesic::shape(
        job.cache,
        &GeodesicInputs {
            name: &s.name,
            class: &s.class,
            original_sha: &orig_sha,
            remesh_sha: &surface_sha,
            map_sha: &map_sha,
            original: &read_orig,
            remesh: &read_surface,
            from_orig: &read_map,
        },
        job.geodesic_samples,
        job.source,
        job.metrics.contains(&Metric::Geodesic),
    )?;
    Ok(ShapeResult {
        quality,
        spectral,
        geodesic,
    })
}

/// What every stage of one evaluation reads.
struct Job<'a> {
    out: &'a Path,
    input: PathBuf,
    cache: &'a Cache,
    metrics: &'a [Metric],
    source: &'a str,
    spectral: EigenCache<'a>,
    geodesic_samples: usize,
}

/// The per-shape stages: items are the manifest's shapes, each its own group.
struct ShapeStage<'a> {
    /// Computes the selected metrics.
    computing: &'a Job<'a>,
    /// Reads what the cache holds.
    reading: &'a Job<'a>,
    metrics: &'a [Metric],
    settings: String,
}

impl<'a> Stage for ShapeStage<'a> {
    type Data = &'a ShapeRecord;
    type Shared = ();
    type Output = ShapeResult;

    fn name(&self) -> String {
        ShardStage::Shapes.part_name().to_string()
    }

    fn settings(&self) -> String {
        self.settings.clone()
    }

    fn lookup(&self, item: &Item<&ShapeRecord>) -> Result<Lookup<ShapeResult>> {
        let r = evaluate_shape(self.reading, item.data)
            .with_context(|| format!("evaluating {}", item.name))?;
        let lacking = r.lacking(self.metrics);
        Ok(if lacking.is_empty() {
            Lookup::Found(r)
        } else {
            Lookup::Missing {
                partial: Some(r),
                lacking: lacking.join(", "),
            }
        })
    }

    fn prepare(&self, _: &str, _: &[&Item<&ShapeRecord>]) -> Result<()> {
        Ok(())
    }

    fn compute(&self, _: &(), item: &Item<&ShapeRecord>) -> Result<ShapeResult> {
        evaluate_shape(self.computing, item.data)
            .with_context(|| format!("evaluating {}", item.name))
    }
}

/// Evaluates the build in `out` (originals found through its manifest, or in
/// `opts.input`); progress goes to `observer` (stages `eval-shapes`, `eval-pairs`).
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
    let pool = runner::pool(opts.jobs)?;
    let cache = Cache::new(out);
    let source = crate::versions().source;
    let eigen_needed = opts
        .metrics
        .iter()
        .any(|m| matches!(m, Metric::Spectral | Metric::Fmaps));
    let job = |computes: bool| Job {
        out,
        input: input.clone(),
        cache: &cache,
        metrics: if computes { &opts.metrics } else { &[] },
        source: &source,
        spectral: EigenCache {
            cache: &cache,
            settings: &opts.eigen,
            source: &source,
            compute: computes && eigen_needed,
        },
        geodesic_samples: opts.geodesic_samples,
    };
    let (computing, reading) = (job(true), job(false));
    let selected = |name: &str| opts.only.as_ref().map_or(true, |r| r.is_match(name));
    let runner = |portion| Runner {
        out,
        pool: &pool,
        portion,
        observer,
    };
    let shape_items: Vec<Item<&ShapeRecord>> = manifest
        .shapes
        .iter()
        .enumerate()
        .filter(|(_, s)| selected(&s.name))
        .map(|(position, s)| Item {
            position,
            name: s.name.clone(),
            group: s.name.clone(),
            data: s,
        })
        .collect();
    let shape_stage = ShapeStage {
        computing: &computing,
        reading: &reading,
        metrics: &opts.metrics,
        settings: opts.stage_settings(ShardStage::Shapes, &source),
    };
    // A pair shard reads the shape stage: what it lacks is the merge's to name.
    let shapes_outcome = match opts.portion {
        Portion::Shard(_) if opts.shard_stage == ShardStage::Pairs => {
            runner(opts.portion).read(&shape_stage, shape_items)
        }
        p => runner(p).run(&shape_stage, shape_items)?,
    };
    let mut failures = shapes_outcome.failures;
    let evaluated = shapes_outcome.done.len();
    let (mut shapes, mut spectral, mut geodesic) = (Vec::new(), Vec::new(), Vec::new());
    for (_, r) in shapes_outcome.done {
        shapes.extend(r.quality);
        spectral.extend(r.spectral);
        geodesic.extend(r.geodesic);
    }
    let fmaps =
        if matches!(opts.portion, Portion::Shard(_)) && opts.shard_stage == ShardStage::Shapes {
            Vec::new()
        } else {
            let stage = FmapsStage::new(
                &computing,
                &manifest,
                &spectral,
                &selected,
                opts.stage_settings(ShardStage::Pairs, &source),
                &mut failures,
            );
            let items = stage.items();
            let outcome = if opts.metrics.contains(&Metric::Fmaps) {
                runner(opts.portion).run(&stage, items)?
            } else {
                runner(opts.portion).read(&stage, items)
            };
            failures.extend(outcome.failures);
            outcome.done.into_iter().flat_map(|(_, r)| r).collect()
        };
    failures.sort();
    let ratios: BTreeMap<String, Option<RatioStats>> = manifest
        .classes
        .iter()
        .map(|c| (c.name.clone(), c.shared_edge_ratio.clone()))
        .collect();
    let classes = aggregate::classes(&shapes, &ratios);
    if opts.portion.reports() && !opts.metrics.is_empty() {
        let record = EvalRecord {
            eigen: opts.eigen.clone(),
            geodesic_samples: opts.geodesic_samples,
            only: opts.only.as_ref().map(|r| r.as_str().to_string()),
        };
        cache.put(EVAL_RECORD, "settings", &record)?;
    }
    let e = Evaluation {
        spectral_classes: aggregate::spectral_classes(&spectral),
        geodesic,
        shapes,
        spectral,
        fmaps,
        failures,
        evaluated,
        classes,
        track: manifest.track.clone(),
    };
    Ok(e)
}

/// One ordered pair (M1 = x, M2 = y) of the fmaps stage.
struct FmapPair<'a> {
    x: &'a FmapShape<'a>,
    y: &'a FmapShape<'a>,
}

/// The fmaps stage: the ordered pairs of the identity classes, class by class (a class
/// is a group: its pairs share the eigenbases loaded for them).
struct FmapsStage<'a> {
    job: &'a Job<'a>,
    settings: String,
    /// Per identity class: its name, the shapes with eigenbases and their positions in
    /// the class, the class's shape count and the position of its first pair.
    classes: Vec<FmapClass<'a>>,
}

struct FmapClass<'a> {
    name: String,
    shapes: Vec<(usize, FmapShape<'a>)>,
    size: usize,
    first: usize,
}

impl<'a> FmapsStage<'a> {
    /// The identity classes' shapes with eigenbases (in `spectral`) and selected; a class
    /// whose maps do not verify is a failure.
    fn new(
        job: &'a Job<'a>,
        manifest: &'a Manifest,
        spectral: &'a [ShapeSpectral],
        selected: &dyn Fn(&str) -> bool,
        settings: String,
        failures: &mut Vec<(String, String)>,
    ) -> FmapsStage<'a> {
        let by_name: BTreeMap<&str, &ShapeSpectral> =
            spectral.iter().map(|s| (s.name.as_str(), s)).collect();
        let records: BTreeMap<&str, &ShapeRecord> = manifest
            .shapes
            .iter()
            .map(|s| (s.name.as_str(), s))
            .collect();
        let mut classes = Vec::new();
        // Positions run over every shape of the manifest's identity classes, so that every
        // process numbers the pairs alike.
        let mut offset = 0;
        for c in manifest
            .classes
            .iter()
            .filter(|c| c.ground_truth == ClassGroundTruth::Identity)
        {
            let (size, first) = (c.shapes.len(), offset);
            offset += size * size.saturating_sub(1);
            let shapes: Result<Vec<(usize, FmapShape)>> = c
                .shapes
                .iter()
                .enumerate()
                .filter(|(_, n)| selected(n) && by_name.contains_key(n.as_str()))
                .map(|(i, name)| {
                    let rec = records
                        .get(name.as_str())
                        .with_context(|| format!("{name}: no shape record"))?;
                    Ok((i, Self::shape(job, by_name[name.as_str()], rec)?))
                })
                .collect();
            match shapes {
                Ok(shapes) => classes.push(FmapClass {
                    name: c.name.clone(),
                    shapes,
                    size,
                    first,
                }),
                Err(e) => failures.push((c.name.clone(), format!("fmaps: {e:#}"))),
            }
        }
        FmapsStage {
            job,
            settings,
            classes,
        }
    }

    /// One shape's spectral records and maps (checked against the manifest).
    fn shape<'s>(job: &Job, sp: &'s ShapeSpectral, rec: &ShapeRecord) -> Result<FmapShape<'s>> {
        let read = |rel: &str, len: usize, bound: usize| -> Result<(Vec<u32>, String)> {
            let path = job.out.join(rel);
            verified_map(&path, rec.outputs.get(rel), len, bound)
        };
        let (nv, nr) = (rec.vertices, rec.remesh_vertices);
        let (to_orig, a) = read(&format!("maps/{}.to_orig.txt", rec.name), nr, nv)?;
        let (from_orig, b) = read(&format!("maps/{}.from_orig.txt", rec.name), nv, nr)?;
        Ok(FmapShape {
            spectral: sp,
            to_orig,
            from_orig,
            maps_sha: key(&[&a, &b]),
        })
    }

    /// Every ordered pair of the classes' shapes, class by class, x before y.
    fn items(&self) -> Vec<Item<FmapPair<'_>>> {
        let mut items = Vec::new();
        for c in &self.classes {
            for (i, x) in &c.shapes {
                for (j, y) in &c.shapes {
                    if i == j {
                        continue;
                    }
                    let (a, b) = (&x.spectral.name, &y.spectral.name);
                    items.push(Item {
                        position: c.first + i * (c.size - 1) + j - usize::from(j > i),
                        name: format!("fmaps {a} {b}"),
                        group: c.name.clone(),
                        data: FmapPair { x, y },
                    });
                }
            }
        }
        items
    }
}

fn rel(p: &FmapPair) -> String {
    format!("fmaps/{}/{}.json", p.x.spectral.name, p.y.spectral.name)
}

impl<'a> Stage for FmapsStage<'a> {
    type Data = FmapPair<'a>;
    /// The bases of the shapes the group's pairs need: original and remesh.
    type Shared = BTreeMap<String, (Eigenbasis, Eigenbasis)>;
    type Output = Vec<FmapRow>;

    fn name(&self) -> String {
        ShardStage::Pairs.part_name().to_string()
    }

    fn settings(&self) -> String {
        self.settings.clone()
    }

    fn lookup(&self, item: &Item<FmapPair<'a>>) -> Result<Lookup<Vec<FmapRow>>> {
        let p = &item.data;
        Ok(
            match self
                .job
                .cache
                .get(&rel(p), &pair_key(p.x, p.y, self.job.source))
            {
                Some(rows) => Lookup::Found(rows),
                None => Lookup::absent(),
            },
        )
    }

    fn prepare(&self, _: &str, items: &[&Item<FmapPair<'a>>]) -> Result<Self::Shared> {
        // Loaded once per class (the largest, michael: 40 bases, 1.7 GB).
        let mut needed: BTreeMap<&str, &ShapeSpectral> = BTreeMap::new();
        for i in items {
            for s in [i.data.x.spectral, i.data.y.spectral] {
                needed.insert(&s.name, s);
            }
        }
        let stage = &self.job.spectral;
        needed
            .par_iter()
            .map(|(&n, s)| {
                Ok((
                    n.to_string(),
                    (
                        stage.load(&format!("{n}.orig"), &s.original)?,
                        stage.load(&format!("{n}.remesh"), &s.remesh)?,
                    ),
                ))
            })
            .collect()
    }

    fn compute(&self, bases: &Self::Shared, item: &Item<FmapPair<'a>>) -> Result<Vec<FmapRow>> {
        let p = &item.data;
        let r = pair_rows(
            p.x,
            p.y,
            &bases[&p.x.spectral.name],
            &bases[&p.y.spectral.name],
        );
        self.job
            .cache
            .put(&rel(p), &pair_key(p.x, p.y, self.job.source), &r)?;
        Ok(r)
    }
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
            data_vertices: None,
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
