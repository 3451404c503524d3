//! Stage 4: the whole dataset build (`taco build IN -o OUT`).
//!
//! Layout of OUT:
//! - `shapes/NAME.off`: the remeshed shape;
//! - `maps/NAME.to_orig.txt`: π_M̂M, per remesh vertex the 0-based index of its nearest
//!   original vertex, one per line; `maps/NAME.from_orig.txt`: π_MM̂, likewise;
//! - `pairs/A/B.txt`: π_ÂB̂, per vertex of Â the 0-based index of a vertex of B̂ (identity
//!   classes only);
//! - `vts/NAME.vts`: the remesh's correspondence to the class's template points, 1-based
//!   (see [`crate::vts`]);
//! - `data/NAME.off`: on a track whose data is not the remesh itself
//!   ([`crate::track::Track::data`]), what the methods get: on `noise` vertex for vertex
//!   the remesh's, on `partial` a part of it, on `pointcloud` points on it (an OFF file
//!   without faces), with `data/NAME.to_remesh.txt` (per part vertex or point, its 0-based
//!   remesh vertex) and on `pointcloud` `data/NAME.from_remesh.txt` (per remesh vertex,
//!   its nearest point);
//! - `manifest.json` ([`crate::manifest`]): versions and source fingerprint, parameters,
//!   sha256 of every input and output file, per shape counts and timings, per class the
//!   ground truth and the shared-edge ratio, and the failures.
//!
//! The build runs class by class: the shapes of a class are remeshed in parallel (shape
//! stage), then its ground truth is checked and written (class stage), then its meshes and
//! maps are dropped, so memory is bounded by the largest class. Ground truth is earned:
//! a class gets identity ground truth only when its originals have identical triangle
//! arrays, or explicit ground truth from `.vts` files (`--vts DIR`); any other class is
//! refused and listed in the failures.
//!
//! Every file is written atomically. The manifest is rewritten after each shape, so an
//! interrupted run resumes: shapes whose input digest, parameters, source fingerprint and
//! output digests match the manifest are reused, and the final bytes equal those of an
//! uninterrupted run. At the end OUT holds exactly the files the manifest lists. Apart from
//! timings, all outputs are the same for any number of jobs.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

pub mod merge;

use anyhow::{bail, Context, Result};
use rayon::prelude::*;
use regex_lite::Regex;

use crate::dataset::{Shape, ShapeFolder};
use crate::io::{read_mesh, sha256_hex, write_atomic, MeshFormat, TEMP_PREFIX};
use crate::manifest::{
    connectivity_sha256, data_path, from_remesh_path, path_for_manifest, to_remesh_path, unwound,
    ClassGroundTruth, ClassRecord, Failure, Manifest, RatioStats, ShapeRecord,
};
use crate::maps::{self, Maps};
use crate::mesh::Mesh;
use crate::pairs::{compose, shared_edge_ratio, Adjacency};
use crate::progress::Observer;
use crate::remesh::RemeshParams;
use crate::shard::Shard;
use crate::track::{Track, TrackData};
use crate::vts::Vts;
use merge::{part_records, Part};

/// The folders of OUT that belong to the build (everything in them is listed in the
/// manifest; `report/` belongs to `taco eval`).
pub const OUTPUT_DIRS: [&str; 5] = ["shapes", "maps", "pairs", "vts", "data"];

/// What to build.
#[derive(Clone, Debug)]
pub struct BuildOptions {
    /// The remeshing parameters, the track's already applied ([`Track::params`]).
    pub params: RemeshParams,
    pub track: Track,
    /// Worker threads (shapes remeshed at once); memory grows with it.
    pub jobs: usize,
    /// Only shapes whose name matches.
    pub only: Option<Regex>,
    /// Class rule (first capture group); default: [`crate::dataset::default_class_regex`].
    pub class_regex: Option<Regex>,
    /// Write the pair ground truth of identity classes.
    pub pairs: bool,
    /// Folder of `NAME.vts` correspondence files (explicit ground truth).
    pub vts: Option<PathBuf>,
    /// Only this shard's shapes, checkpointed to its part (no class or pair stage; see
    /// [`merge`]).
    pub shard: Option<Shard>,
}

/// What happened, for the closing summary.
#[derive(Debug)]
pub struct BuildReport {
    pub manifest: Manifest,
    pub built: usize,
    pub reused: usize,
}

/// What every stage of one build reads.
struct Job<'a> {
    pool: rayon::ThreadPool,
    input: &'a Path,
    out: &'a Path,
    opts: &'a BuildOptions,
    observer: &'a dyn Observer,
}

/// A shape ready for the class stage.
impl<'a> Job<'a> {
    fn new(
        input: &'a Path,
        out: &'a Path,
        opts: &'a BuildOptions,
        observer: &'a dyn Observer,
    ) -> Result<Job<'a>> {
        Ok(Job {
            pool: rayon::ThreadPoolBuilder::new()
                .num_threads(opts.jobs.max(1))
                .build()?,
            input,
            out,
            opts,
            observer,
        })
    }
}

struct Done {
    record: ShapeRecord,
    remesh: Mesh,
    maps: Maps,
}

fn shape_paths(name: &str) -> [String; 3] {
    [
        format!("shapes/{name}.off"),
        format!("maps/{name}.to_orig.txt"),
        format!("maps/{name}.from_orig.txt"),
    ]
}

/// Builds the dataset of `input` into `out`, reporting progress to `observer` (stages
/// `shapes` and `pairs`).
pub fn build(
    input: &Path,
    out: &Path,
    opts: &BuildOptions,
    observer: &dyn Observer,
) -> Result<BuildReport> {
    if let Some(shard) = opts.shard {
        return build_shard(input, out, opts, shard, observer);
    }
    let start = Instant::now();
    let dataset = select_shapes(input, opts)?;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    remove_stale_temporaries(out);
    let previous = previous_shapes(out, opts);
    let mut manifest = new_manifest(input, out, opts);
    let job = Job::new(input, out, opts, observer)?;
    let checkpoint = Checkpoint::new(&manifest, &dataset, &previous, None);
    let classes = dataset.classes();
    observer.begin("shapes", dataset.shapes.len());
    if opts.pairs {
        let pairs = classes.values().map(|m| m.len() * (m.len() - 1)).sum();
        observer.begin("pairs", pairs);
    }
    let (mut built, mut reused) = (0, 0);
    for (class, members) in &classes {
        let shapes: Vec<&Shape> = members.iter().map(|&i| &dataset.shapes[i]).collect();
        let mut ready = Vec::new();
        for (shape, r) in shapes
            .iter()
            .zip(shape_stages(&job, &shapes, &previous, &checkpoint))
        {
            match r {
                Ok((d, was_reused)) => {
                    *(if was_reused { &mut reused } else { &mut built }) += 1;
                    ready.push(d);
                }
                Err(e) => manifest.failures.push(Failure {
                    name: shape.name.clone(),
                    error: format!("{e:#}"),
                }),
            }
        }
        let record = class_stage(&job, class, &ready, &mut manifest);
        manifest.classes.push(record);
        // The class's meshes and maps are dropped here: memory is bounded by one class.
        manifest.shapes.extend(ready.into_iter().map(|d| d.record));
    }
    observer.end("shapes");
    if opts.pairs {
        observer.end("pairs");
    }
    finish(out, &mut manifest, start)?;
    Ok(BuildReport {
        manifest,
        built,
        reused,
    })
}

/// Shard `shard`'s shapes only (see [`merge`]): remeshed in parallel and
/// checkpointed to the shard's part. Temporary files are left alone (other shards may be
/// writing theirs); `taco merge` removes leftovers.
fn build_shard(
    input: &Path,
    out: &Path,
    opts: &BuildOptions,
    shard: Shard,
    observer: &dyn Observer,
) -> Result<BuildReport> {
    let start = Instant::now();
    let mut dataset = select_shapes(input, opts)?;
    dataset.shapes = std::mem::take(&mut dataset.shapes)
        .into_iter()
        .enumerate()
        .filter(|(position, _)| Shard::owner(*position, shard.count) == shard)
        .map(|(_, s)| s)
        .collect();
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let previous = previous_shapes(out, opts);
    let only = opts.only.as_ref().map(|r| r.as_str().to_string());
    let mut manifest = new_manifest(input, out, opts);
    let job = Job::new(input, out, opts, observer)?;
    let checkpoint = Checkpoint::new(&manifest, &dataset, &previous, Some((shard, only.clone())));
    observer.begin("shapes", dataset.shapes.len());
    let shapes: Vec<&Shape> = dataset.shapes.iter().collect();
    let (mut built, mut reused) = (0, 0);
    for (shape, r) in shapes
        .iter()
        .zip(shape_stages(&job, &shapes, &previous, &checkpoint))
    {
        match r {
            Ok((d, was_reused)) => {
                *(if was_reused { &mut reused } else { &mut built }) += 1;
                manifest.shapes.push(d.record);
            }
            Err(e) => manifest.failures.push(Failure {
                name: shape.name.clone(),
                error: format!("{e:#}"),
            }),
        }
    }
    observer.end("shapes");
    manifest.shapes.sort_by(|a, b| a.name.cmp(&b.name));
    manifest.failures.sort_by(|a, b| a.name.cmp(&b.name));
    manifest.seconds = start.elapsed().as_secs_f64();
    Part {
        shard,
        only,
        manifest: manifest.clone(),
    }
    .write(out)?;
    Ok(BuildReport {
        manifest,
        built,
        reused,
    })
}

/// The manifest of this run, before any shape is done.
fn new_manifest(input: &Path, out: &Path, opts: &BuildOptions) -> Manifest {
    Manifest {
        versions: crate::versions(),
        input: path_for_manifest(input, out),
        vts_input: opts.vts.as_deref().map(|d| path_for_manifest(d, out)),
        params: opts.params.clone(),
        track: opts.track.clone(),
        class_regex: opts.class_regex.as_ref().map(|r| r.as_str().to_string()),
        pairs_written: opts.pairs,
        shapes: Vec::new(),
        classes: Vec::new(),
        pairs: BTreeMap::new(),
        vts: BTreeMap::new(),
        failures: Vec::new(),
        seconds: 0.0,
    }
}

/// The shape stage of one class's shapes, in parallel, each checkpointed when done.
fn shape_stages(
    job: &Job,
    shapes: &[&Shape],
    previous: &BTreeMap<String, ShapeRecord>,
    checkpoint: &Checkpoint,
) -> Vec<Result<(Done, bool)>> {
    job.pool.install(|| {
        shapes
            .par_iter()
            .map(|shape| {
                let r = shape_stage(job.out, shape, previous.get(&shape.name), job.opts);
                job.observer.advance("shapes", &shape.name);
                if let Ok((d, _)) = &r {
                    checkpoint.record(job.out, &d.record);
                }
                r
            })
            .collect()
    })
}

/// Orders the manifest, removes every file it does not list, writes it.
fn finish(out: &Path, manifest: &mut Manifest, start: Instant) -> Result<()> {
    manifest.shapes.sort_by(|a, b| a.name.cmp(&b.name));
    manifest.failures.sort_by(|a, b| a.name.cmp(&b.name));
    manifest.seconds = start.elapsed().as_secs_f64();
    remove_unlisted(out, manifest)?;
    manifest.write(out)
}

/// The dataset's shapes, filtered by `--only`, in name order.
fn select_shapes(input: &Path, opts: &BuildOptions) -> Result<ShapeFolder> {
    let mut dataset = ShapeFolder::scan(input, opts.class_regex.as_ref())?;
    if let Some(re) = &opts.only {
        dataset.filter(re);
        if dataset.shapes.is_empty() {
            bail!("--only '{re}' matches no shape in {}", input.display());
        }
    }
    Ok(dataset)
}

/// Records of the previous build in `out` and of its shard parts that may be reused: same
/// code (source fingerprint and library versions), same parameters and track.
fn previous_shapes(out: &Path, opts: &BuildOptions) -> BTreeMap<String, ShapeRecord> {
    let versions = crate::versions();
    let mut records = part_records(out, &opts.params, &opts.track);
    records.extend(
        Manifest::read(out)
            .ok()
            .filter(|m| m.versions == versions && m.params == opts.params && m.track == opts.track)
            .into_iter()
            .flat_map(|m| m.shapes)
            .map(|s| (s.name.clone(), s)),
    );
    records
}

/// The manifest rewritten after every finished shape, so that an interruption loses at
/// most the shapes in progress. It starts from the previous run's records of this
/// dataset's shapes (their outputs are still checked by digest before reuse), so a second
/// interruption loses nothing either.
/// A shard checkpoints to its part instead (shard, `--only`).
struct Checkpoint {
    manifest: Mutex<Manifest>,
    part: Option<(Shard, Option<String>)>,
}

impl Checkpoint {
    fn new(
        base: &Manifest,
        dataset: &ShapeFolder,
        previous: &BTreeMap<String, ShapeRecord>,
        part: Option<(Shard, Option<String>)>,
    ) -> Self {
        let mut m = base.clone();
        m.shapes = dataset
            .shapes
            .iter()
            .filter_map(|s| previous.get(&s.name).cloned())
            .collect();
        Checkpoint {
            manifest: Mutex::new(m),
            part,
        }
    }

    fn record(&self, out: &Path, record: &ShapeRecord) {
        let mut m = self.manifest.lock().expect("checkpoint lock");
        m.shapes.retain(|r| r.name != record.name);
        m.shapes.push(record.clone());
        m.shapes.sort_by(|a, b| a.name.cmp(&b.name));
        let written = match &self.part {
            None => m.write(out),
            Some((shard, only)) => Part {
                shard: *shard,
                only: only.clone(),
                manifest: m.clone(),
            }
            .write(out),
        };
        if let Err(e) = written {
            tracing::warn!("cannot checkpoint the manifest: {e:#}");
        }
    }
}

/// One shape: its previous outputs when the manifest vouches for them, else remeshed.
/// Returns the shape and whether it was reused.
fn shape_stage(
    out: &Path,
    shape: &Shape,
    previous: Option<&ShapeRecord>,
    opts: &BuildOptions,
) -> Result<(Done, bool)> {
    let bytes = std::fs::read(&shape.path).map_err(|e| {
        anyhow::anyhow!(
            "{}: cannot read: {}",
            shape.path.display(),
            crate::io::read_error(&shape.path, &e)
        )
    })?;
    let sha = sha256_hex(&bytes);
    if let Some(done) = reuse(out, shape, &sha, previous) {
        tracing::debug!("{}: reused", shape.name);
        return Ok((done, true));
    }
    remesh_shape(out, shape, sha, opts).map(|d| (d, false))
}

/// Reuses a shape's outputs when the previous manifest vouches for them (every output it
/// lists, the track's data included).
fn reuse(out: &Path, shape: &Shape, input_sha: &str, prev: Option<&ShapeRecord>) -> Option<Done> {
    let prev = prev?;
    if prev.input_sha256 != input_sha || prev.class != shape.class {
        return None;
    }
    let mut bytes = Vec::new();
    for p in shape_paths(&shape.name) {
        let b = std::fs::read(out.join(&p)).ok()?;
        if prev.outputs.get(&p) != Some(&sha256_hex(&b)) {
            return None;
        }
        bytes.push(b);
    }
    let own = shape_paths(&shape.name);
    for (p, sha) in prev.outputs.iter().filter(|(p, _)| !own.contains(p)) {
        if &sha256_hex(&std::fs::read(out.join(p)).ok()?) != sha {
            return None;
        }
    }
    let remesh = read_mesh(&out.join(&shape_paths(&shape.name)[0])).ok()?;
    let to_orig = maps::from_text(&bytes[1], remesh.n_vertices(), prev.vertices).ok()?;
    let from_orig = maps::from_text(&bytes[2], prev.vertices, remesh.n_vertices()).ok()?;
    Some(Done {
        record: prev.clone(),
        remesh,
        maps: Maps { to_orig, from_orig },
    })
}

fn remesh_shape(out: &Path, shape: &Shape, input_sha: String, opts: &BuildOptions) -> Result<Done> {
    let name = &shape.name;
    let t = Instant::now();
    let mesh = read_mesh(&shape.path)?;
    tracing::debug!(
        "{name}: read {} vertices, {} faces ({:.3} s)",
        mesh.n_vertices(),
        mesh.n_faces(),
        t.elapsed().as_secs_f64()
    );
    let r = opts
        .track
        .remesh(&mesh, &opts.params, name)
        .with_context(|| format!("{}: remeshing", shape.path.display()))?;
    tracing::debug!(
        "{name}: LS3 Loop -> {} vertices ({:.3} s), QECD -> {} vertices, {} faces ({:.3} s)",
        r.ls3.n_vertices(),
        r.stats.ls3_seconds,
        r.mesh.n_vertices(),
        r.mesh.n_faces(),
        r.stats.qecd_seconds
    );
    let t = Instant::now();
    let maps = maps::compute(&mesh, &r.mesh)?;
    let maps_seconds = t.elapsed().as_secs_f64();
    tracing::debug!("{name}: nearest-neighbour maps ({maps_seconds:.3} s)");
    let t = Instant::now();
    let [shape_path, to_path, from_path] = shape_paths(name);
    let mut files = vec![
        (shape_path, crate::io::mesh_bytes(&r.mesh, MeshFormat::Off)),
        (to_path, maps::to_text(&maps.to_orig)),
        (from_path, maps::to_text(&maps.from_orig)),
    ];
    let mut data_vertices = None;
    match opts
        .track
        .data(&r.mesh, name)
        .with_context(|| format!("{}: track {}", shape.path.display(), opts.track.name()))?
    {
        None => {}
        Some(TrackData::Moved(data)) => files.push((
            data_path(name),
            crate::io::mesh_bytes(&data, MeshFormat::Off),
        )),
        Some(TrackData::Part { mesh, to_remesh }) => {
            data_vertices = Some(mesh.n_vertices());
            files.push((
                data_path(name),
                crate::io::mesh_bytes(&mesh, MeshFormat::Off),
            ));
            files.push((to_remesh_path(name), maps::to_text(&to_remesh)));
        }
        Some(TrackData::Points {
            points,
            to_remesh,
            from_remesh,
        }) => {
            data_vertices = Some(points.len());
            let cloud = Mesh::new(points, Vec::new());
            files.push((
                data_path(name),
                crate::io::mesh_bytes(&cloud, MeshFormat::Off),
            ));
            files.push((to_remesh_path(name), maps::to_text(&to_remesh)));
            files.push((from_remesh_path(name), maps::to_text(&from_remesh)));
        }
    }
    let mut outputs = BTreeMap::new();
    for (p, bytes) in &files {
        write_atomic(&out.join(p), bytes)?;
        outputs.insert(p.clone(), sha256_hex(bytes));
    }
    tracing::debug!("{name}: written ({:.3} s)", t.elapsed().as_secs_f64());
    let record = ShapeRecord {
        name: name.clone(),
        class: shape.class.clone(),
        input: shape
            .path
            .file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_default(),
        input_sha256: input_sha,
        connectivity_sha256: connectivity_sha256(&mesh.triangles),
        vertices: mesh.n_vertices(),
        faces: mesh.n_faces(),
        ls3_vertices: r.ls3.n_vertices(),
        ls3_faces: r.ls3.n_faces(),
        remesh_vertices: r.mesh.n_vertices(),
        remesh_faces: r.mesh.n_faces(),
        stats: r.stats,
        maps_seconds,
        data_vertices,
        outputs,
    };
    Ok(Done {
        record,
        remesh: r.mesh,
        maps,
    })
}

/// One class: establishes its ground truth, then writes `vts/` and (identity classes)
/// the pair maps with their shared-edge ratios. Problems go to `manifest.failures`.
fn class_stage(job: &Job, class: &str, done: &[Done], manifest: &mut Manifest) -> ClassRecord {
    let (input, out, opts) = (job.input, job.out, job.opts);
    let mut record = ClassRecord {
        name: class.to_string(),
        shapes: done.iter().map(|d| d.record.name.clone()).collect(),
        ground_truth: ClassGroundTruth::Refused,
        pairs: 0,
        shared_edge_ratio: None,
    };
    let established = match &opts.vts {
        Some(dir) if done.iter().any(|d| vts_path(dir, &d.record.name).exists()) => {
            vts_ground_truth(class, done, dir)
        }
        _ => identity_ground_truth(class, done, input, opts.vts.as_deref()),
    };
    let (ground_truth, template) = match established {
        Ok(g) => g,
        Err(e) => {
            manifest.failures.push(Failure {
                name: class.to_string(),
                error: format!("{e:#}"),
            });
            return record;
        }
    };
    for (d, vts) in done.iter().zip(&template) {
        let rel = format!("vts/{}.vts", d.record.name);
        let text = vts.through(&d.maps.from_orig).to_text();
        match write_if_changed(&out.join(&rel), &text) {
            Ok(()) => {
                manifest.vts.insert(rel, sha256_hex(&text));
            }
            Err(e) => manifest.failures.push(Failure {
                name: d.record.name.clone(),
                error: format!("{e:#}"),
            }),
        }
    }
    if ground_truth == ClassGroundTruth::Identity {
        let ratios = identity_pairs(job, done, manifest);
        record.pairs = ratios.len();
        if !ratios.is_empty() {
            record.shared_edge_ratio = Some(RatioStats {
                mean: ratios.iter().sum::<f64>() / ratios.len() as f64,
                min: ratios.iter().copied().fold(f64::INFINITY, f64::min),
                max: ratios.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            });
        }
    }
    record.ground_truth = ground_truth;
    record
}

fn vts_path(dir: &Path, name: &str) -> PathBuf {
    dir.join(format!("{name}.vts"))
}

/// Identity ground truth: every original of the class has the same triangle array. The
/// template points are all original vertices.
fn identity_ground_truth(
    class: &str,
    done: &[Done],
    input: &Path,
    vts_dir: Option<&Path>,
) -> Result<(ClassGroundTruth, Vec<Vts>)> {
    let hint = match vts_dir {
        Some(d) => format!(
            "give every shape of the class a .vts file in {}",
            d.display()
        ),
        None => "give explicit correspondences with --vts DIR".to_string(),
    };
    if let Some(first) = done.first() {
        let a = &first.record;
        for d in &done[1..] {
            let b = &d.record;
            if b.connectivity_sha256 != a.connectivity_sha256 {
                bail!(
                    "class '{class}': {} does not share the triangulation of {} ({}); identity \
                     ground truth needs identical triangle arrays (face f of every pose on the \
                     same three vertices): {hint}, or group shapes differently with --class-regex",
                    b.name,
                    a.name,
                    first_difference(input, a, b)
                );
            }
        }
    }
    let template = done
        .iter()
        .map(|d| Vts::identity(d.record.vertices))
        .collect();
    Ok((ClassGroundTruth::Identity, template))
}

/// Where the triangle arrays of two originals first differ, read again from their input
/// files (the build keeps only their digests).
fn first_difference(input: &Path, a: &ShapeRecord, b: &ShapeRecord) -> String {
    if a.vertices != b.vertices || a.faces != b.faces {
        return format!(
            "{} has {} vertices and {} faces, {} has {} and {}",
            a.name, a.vertices, a.faces, b.name, b.vertices, b.faces
        );
    }
    match (
        read_mesh(&input.join(&a.input)),
        read_mesh(&input.join(&b.input)),
    ) {
        (Ok(ma), Ok(mb)) => match ma
            .triangles
            .iter()
            .zip(&mb.triangles)
            .position(|(x, y)| unwound(*x) != unwound(*y))
        {
            Some(f) => format!(
                "first difference at face {f}: {:?} in {}, {:?} in {}",
                ma.triangles[f], a.name, mb.triangles[f], b.name
            ),
            None => "their triangle arrays differ".to_string(),
        },
        (Err(e), _) | (_, Err(e)) => format!("cannot read it again: {e}"),
    }
}

/// Explicit ground truth from `DIR/NAME.vts`: every shape of the class has one, all with
/// the same number of template points.
fn vts_ground_truth(
    class: &str,
    done: &[Done],
    dir: &Path,
) -> Result<(ClassGroundTruth, Vec<Vts>)> {
    let missing: Vec<&str> = done
        .iter()
        .map(|d| d.record.name.as_str())
        .filter(|n| !vts_path(dir, n).exists())
        .collect();
    if !missing.is_empty() {
        bail!(
            "class '{class}': no .vts file for {} in {} (a class needs one for every shape, or none)",
            missing.join(", "),
            dir.display()
        );
    }
    let mut inputs = BTreeMap::new();
    let mut template: Vec<Vts> = Vec::new();
    for d in done {
        let path = vts_path(dir, &d.record.name);
        let bytes =
            std::fs::read(&path).with_context(|| format!("{}: cannot read", path.display()))?;
        let vts = Vts::parse(&bytes, &path, d.record.vertices)?;
        if let Some(first) = template.first() {
            if vts.points.len() != first.points.len() {
                bail!(
                    "{}:{}: {} template points, but {}.vts of the same class has {}",
                    path.display(),
                    vts.points.len().min(first.points.len()) + 1,
                    vts.points.len(),
                    done[0].record.name,
                    first.points.len()
                );
            }
        }
        inputs.insert(format!("{}.vts", d.record.name), sha256_hex(&bytes));
        template.push(vts);
    }
    let template_points = template.first().map_or(0, |v| v.points.len());
    Ok((
        ClassGroundTruth::Vts {
            template_points,
            inputs,
        },
        template,
    ))
}

/// The ordered pairs of an identity class: π_ÂB̂ = π_BB̂ ∘ π_ÂA, written when `write`;
/// returns the shared-edge ratios. Failed writes go to `manifest.failures`.
fn identity_pairs(job: &Job, done: &[Done], manifest: &mut Manifest) -> Vec<f64> {
    let (out, write) = (job.out, job.opts.pairs);
    let edges: Vec<Vec<(u32, u32)>> = done.iter().map(|d| d.remesh.edges()).collect();
    let adjacency: Vec<Adjacency> = done.iter().map(|d| Adjacency::new(&d.remesh)).collect();
    let ordered: Vec<(usize, usize)> = (0..done.len())
        .flat_map(|a| {
            (0..done.len())
                .filter(move |&b| b != a)
                .map(move |b| (a, b))
        })
        .collect();
    let results: Vec<(String, Result<Option<String>>, f64)> = job.pool.install(|| {
        ordered
            .par_iter()
            .map(|&(a, b)| {
                let (na, nb) = (&done[a].record.name, &done[b].record.name);
                let pi = compose(&done[a].maps.to_orig, &done[b].maps.from_orig);
                let ratio = shared_edge_ratio(&edges[a], &pi, &adjacency[b]);
                let rel = format!("pairs/{na}/{nb}.txt");
                let written = write.then(|| {
                    let text = maps::to_text(&pi);
                    let r = write_if_changed(&out.join(&rel), &text).map(|()| sha256_hex(&text));
                    tracing::trace!("{rel} written");
                    job.observer.advance("pairs", &format!("{na}/{nb}"));
                    r
                });
                (rel, written.transpose(), ratio)
            })
            .collect()
    });
    let mut ratios = Vec::new();
    for (rel, written, ratio) in results {
        match written {
            Ok(Some(sha)) => {
                manifest.pairs.insert(rel, sha);
            }
            Ok(None) => {}
            Err(e) => {
                let pair = rel.trim_start_matches("pairs/").trim_end_matches(".txt");
                manifest.failures.push(Failure {
                    name: format!("pair {pair}"),
                    error: format!("{e:#}"),
                });
                continue;
            }
        }
        ratios.push(ratio);
    }
    ratios
}

/// Writes atomically unless the file already holds these bytes (resuming leaves finished
/// files alone).
fn write_if_changed(path: &Path, bytes: &[u8]) -> Result<()> {
    if std::fs::read(path).ok().as_deref() == Some(bytes) {
        return Ok(());
    }
    write_atomic(path, bytes)
}

/// Deletes the temporary files a killed run left behind (never a file with a final name).
fn remove_stale_temporaries(out: &Path) {
    for f in files_under(out, &[""])
        .into_iter()
        .chain(files_under(out, &OUTPUT_DIRS))
    {
        let name = f.file_name().unwrap_or_default().to_string_lossy();
        if name.starts_with(TEMP_PREFIX) && name.ends_with(".tmp") {
            let _ = std::fs::remove_file(&f);
        }
    }
}

/// Every file under `out/dir` for each of `dirs` (recursively; `""` = the files directly
/// in `out`).
fn files_under(out: &Path, dirs: &[&str]) -> Vec<PathBuf> {
    dirs.iter()
        .flat_map(|d| crate::io::files_in(&out.join(d), !d.is_empty()))
        .collect()
}

/// Removes every file of the build's folders that the manifest does not list (shapes no
/// longer in the input or excluded by `--only`, pairs under `--pairs none`, refused
/// classes), and the folders left empty.
fn remove_unlisted(out: &Path, manifest: &Manifest) -> Result<()> {
    let listed: BTreeSet<PathBuf> = manifest.files().map(|(p, _)| out.join(p)).collect();
    for f in files_under(out, &OUTPUT_DIRS) {
        if !listed.contains(&f) {
            tracing::debug!("removing {} (not part of this build)", f.display());
            std::fs::remove_file(&f)
                .with_context(|| format!("cannot remove stale file {}", f.display()))?;
        }
    }
    for d in OUTPUT_DIRS {
        let dir = out.join(d);
        for sub in std::fs::read_dir(&dir).into_iter().flatten().flatten() {
            let _ = std::fs::remove_dir(sub.path()); // only succeeds when empty
        }
        let _ = std::fs::remove_dir(&dir);
    }
    Ok(())
}
