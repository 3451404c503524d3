//! Stage 4: the whole dataset build (`taco build IN -o OUT`).
//!
//! Layout of OUT:
//! - `shapes/NAME.off`: the remeshed shape;
//! - `maps/NAME.to_orig.txt`: π_M̂M, per remesh vertex the 0-based index of its nearest
//!   original vertex, one per line; `maps/NAME.from_orig.txt`: π_MM̂, likewise;
//! - `pairs/A/B.txt`: π_ÂB̂, per vertex of Â the 0-based index of a vertex of B̂;
//! - `manifest.json`: versions, parameters, sha256 of every input and output file, per
//!   shape counts and timings, per class the shared-edge ratio, and the failures.
//!
//! Every file is written atomically. The manifest is rewritten after each shape, so an
//! interrupted run resumes: shapes whose input digest, parameters and output digests match
//! the manifest are reused, and the final bytes equal those of an uninterrupted run. Apart
//! from timings, all outputs are the same for any number of jobs.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Mutex;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use rayon::prelude::*;
use regex::Regex;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::dataset::{Dataset, Shape};
use crate::io::{read_mesh, write_atomic, MeshFormat};
use crate::maps::{self, Maps};
use crate::mesh::Mesh;
use crate::pairs::{compose, shared_edge_ratio, Adjacency};
use crate::remesh::{remesh, RemeshParams, RemeshStats};
use crate::Versions;

pub const MANIFEST: &str = "manifest.json";

/// What to build.
#[derive(Clone, Debug)]
pub struct BuildOptions {
    pub params: RemeshParams,
    /// Worker threads (shapes remeshed at once); memory grows with it.
    pub jobs: usize,
    /// Only shapes whose name matches.
    pub only: Option<Regex>,
    /// Class rule (first capture group); default: [`crate::dataset::default_class_regex`].
    pub class_regex: Option<Regex>,
    /// Write the pair ground truth.
    pub pairs: bool,
    /// Show progress bars.
    pub progress: bool,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShapeRecord {
    pub name: String,
    pub class: String,
    /// Input file name (inside the input folder).
    pub input: String,
    pub input_sha256: String,
    pub vertices: usize,
    pub faces: usize,
    pub ls3_vertices: usize,
    pub ls3_faces: usize,
    pub remesh_vertices: usize,
    pub remesh_faces: usize,
    pub stats: RemeshStats,
    pub maps_seconds: f64,
    /// Output path (relative to OUT) → sha256.
    pub outputs: BTreeMap<String, String>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RatioStats {
    pub mean: f64,
    pub min: f64,
    pub max: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClassRecord {
    pub name: String,
    pub shapes: Vec<String>,
    pub pairs: usize,
    /// Over the ordered pairs of the class (`../shared/docs/evaluation.md` §2).
    pub shared_edge_ratio: Option<RatioStats>,
}

#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Failure {
    /// Shape or class name.
    pub name: String,
    pub error: String,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    pub versions: Versions,
    pub input: String,
    pub params: RemeshParams,
    pub class_regex: Option<String>,
    pub pairs_written: bool,
    /// Sorted by name.
    pub shapes: Vec<ShapeRecord>,
    pub classes: Vec<ClassRecord>,
    /// Pair file (relative to OUT) → sha256.
    pub pairs: BTreeMap<String, String>,
    pub failures: Vec<Failure>,
    pub seconds: f64,
}

impl Manifest {
    pub fn read(out: &Path) -> Result<Manifest> {
        let p = out.join(MANIFEST);
        let bytes = std::fs::read(&p).with_context(|| {
            format!(
                "{} is not a taco build folder (cannot read {MANIFEST}): run `taco build` first",
                out.display()
            )
        })?;
        serde_json::from_slice(&bytes)
            .with_context(|| format!("{} is not a taco manifest", p.display()))
    }

    fn write(&self, out: &Path) -> Result<()> {
        let mut bytes = serde_json::to_vec_pretty(self)?;
        bytes.push(b'\n');
        write_atomic(&out.join(MANIFEST), &bytes)
    }
}

/// What happened, for the closing summary.
#[derive(Debug)]
pub struct BuildReport {
    pub manifest: Manifest,
    pub built: usize,
    pub reused: usize,
}

pub fn sha256_hex(bytes: &[u8]) -> String {
    let d = Sha256::digest(bytes);
    d.iter().map(|b| format!("{b:02x}")).collect()
}

/// A shape ready for the pair stage.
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

/// Reuses a shape's outputs when the previous manifest vouches for them.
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
    let remesh = read_mesh(&out.join(&shape_paths(&shape.name)[0])).ok()?;
    let to_orig = maps::from_text(&bytes[1], remesh.n_vertices(), prev.vertices).ok()?;
    let from_orig = maps::from_text(&bytes[2], prev.vertices, remesh.n_vertices()).ok()?;
    Some(Done {
        record: prev.clone(),
        remesh,
        maps: Maps { to_orig, from_orig },
    })
}

fn build_shape(
    out: &Path,
    shape: &Shape,
    input_bytes: &[u8],
    params: &RemeshParams,
) -> Result<Done> {
    let mesh = read_mesh(&shape.path)?;
    let r =
        remesh(&mesh, params).with_context(|| format!("{}: remeshing", shape.path.display()))?;
    let t = Instant::now();
    let maps = maps::compute(&mesh, &r.mesh)?;
    let maps_seconds = t.elapsed().as_secs_f64();
    let [shape_path, to_path, from_path] = shape_paths(&shape.name);
    let files = [
        (shape_path, crate::io::mesh_bytes(&r.mesh, MeshFormat::Off)),
        (to_path, maps::to_text(&maps.to_orig)),
        (from_path, maps::to_text(&maps.from_orig)),
    ];
    let mut outputs = BTreeMap::new();
    for (p, bytes) in &files {
        write_atomic(&out.join(p), bytes)?;
        outputs.insert(p.clone(), sha256_hex(bytes));
    }
    let record = ShapeRecord {
        name: shape.name.clone(),
        class: shape.class.clone(),
        input: shape
            .path
            .file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_default(),
        input_sha256: sha256_hex(input_bytes),
        vertices: mesh.n_vertices(),
        faces: mesh.n_faces(),
        ls3_vertices: r.ls3.n_vertices(),
        ls3_faces: r.ls3.n_faces(),
        remesh_vertices: r.mesh.n_vertices(),
        remesh_faces: r.mesh.n_faces(),
        stats: r.stats,
        maps_seconds,
        outputs,
    };
    Ok(Done {
        record,
        remesh: r.mesh,
        maps,
    })
}

/// Deletes the temporary files a killed run left behind (never a file with a final name).
fn remove_stale_temporaries(out: &Path) {
    let mut dirs = vec![out.to_path_buf(), out.join("shapes"), out.join("maps")];
    if let Ok(rd) = std::fs::read_dir(out.join("pairs")) {
        dirs.extend(rd.flatten().map(|e| e.path()).filter(|p| p.is_dir()));
    }
    for d in dirs {
        for e in std::fs::read_dir(&d).into_iter().flatten().flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if name.starts_with(crate::io::TEMP_PREFIX) && name.ends_with(".tmp") {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
}

/// Builds the dataset of `input` into `out`.
pub fn build(input: &Path, out: &Path, opts: &BuildOptions) -> Result<BuildReport> {
    let start = Instant::now();
    let mut dataset = Dataset::scan(input, opts.class_regex.as_ref())?;
    if let Some(re) = &opts.only {
        dataset.filter(re);
        if dataset.shapes.is_empty() {
            bail!("--only '{re}' matches no shape in {}", input.display());
        }
    }
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    remove_stale_temporaries(out);
    let versions = crate::versions();
    let previous = Manifest::read(out)
        .ok()
        .filter(|m| m.versions == versions && m.params == opts.params);
    let prev_shapes: BTreeMap<&str, &ShapeRecord> = previous
        .iter()
        .flat_map(|m| m.shapes.iter())
        .map(|s| (s.name.as_str(), s))
        .collect();

    let mut manifest = Manifest {
        versions,
        // Absolute, so `taco eval` finds the originals from any working directory.
        input: std::fs::canonicalize(input)
            .unwrap_or_else(|_| input.to_path_buf())
            .display()
            .to_string(),
        params: opts.params.clone(),
        class_regex: opts.class_regex.as_ref().map(|r| r.as_str().to_string()),
        pairs_written: opts.pairs,
        shapes: Vec::new(),
        classes: Vec::new(),
        pairs: BTreeMap::new(),
        failures: Vec::new(),
        seconds: 0.0,
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.jobs.max(1))
        .build()?;
    let bar = crate::progress::bar(dataset.shapes.len(), "shapes", opts.progress);
    // The checkpoint starts from the previous run's records of this dataset's shapes (their
    // outputs are still checked by digest before reuse), so a second interruption loses
    // nothing either; each finished shape replaces its record.
    let names: std::collections::BTreeSet<&str> =
        dataset.shapes.iter().map(|s| s.name.as_str()).collect();
    let mut checkpoint = manifest.clone();
    checkpoint.shapes = prev_shapes
        .values()
        .filter(|r| names.contains(r.name.as_str()))
        .map(|r| (*r).clone())
        .collect();
    let state = Mutex::new(checkpoint);
    let results: Vec<(Result<Done>, bool)> = pool.install(|| {
        dataset
            .shapes
            .par_iter()
            .map(|shape| {
                bar.set_message(shape.name.clone());
                let outcome = std::fs::read(&shape.path)
                    .with_context(|| format!("{}: cannot read", shape.path.display()))
                    .and_then(|bytes| {
                        let sha = sha256_hex(&bytes);
                        match reuse(
                            out,
                            shape,
                            &sha,
                            prev_shapes.get(shape.name.as_str()).copied(),
                        ) {
                            Some(done) => Ok((done, true)),
                            None => {
                                build_shape(out, shape, &bytes, &opts.params).map(|d| (d, false))
                            }
                        }
                    });
                bar.inc(1);
                match outcome {
                    Ok((done, reused)) => {
                        let mut st = state.lock().expect("manifest lock");
                        st.shapes.retain(|r| r.name != done.record.name);
                        st.shapes.push(done.record.clone());
                        st.shapes.sort_by(|a, b| a.name.cmp(&b.name));
                        // Checkpoint: what is done so far survives an interruption.
                        if let Err(e) = st.write(out) {
                            tracing::warn!("cannot checkpoint the manifest: {e:#}");
                        }
                        (Ok(done), reused)
                    }
                    Err(e) => (Err(e), false),
                }
            })
            .collect()
    });
    bar.finish_and_clear();

    let mut done: BTreeMap<String, Done> = BTreeMap::new();
    let (mut built, mut reused) = (0, 0);
    for (shape, (r, was_reused)) in dataset.shapes.iter().zip(results) {
        match r {
            Ok(d) => {
                if was_reused {
                    reused += 1;
                } else {
                    built += 1;
                }
                done.insert(shape.name.clone(), d);
            }
            Err(e) => {
                manifest.failures.push(Failure {
                    name: shape.name.clone(),
                    error: format!("{e:#}"),
                });
            }
        }
    }
    manifest.shapes = done.values().map(|d| d.record.clone()).collect();

    // Pairs, class by class.
    let classes = dataset.classes();
    let pair_count: usize = classes
        .values()
        .map(|m| {
            m.iter()
                .filter(|&&i| done.contains_key(&dataset.shapes[i].name))
                .count()
        })
        .map(|n| n * n.saturating_sub(1))
        .sum();
    let bar = crate::progress::bar(
        if opts.pairs { pair_count } else { 0 },
        "pairs",
        opts.progress && opts.pairs,
    );
    let counts: Vec<Option<usize>> = dataset
        .shapes
        .iter()
        .map(|s| done.get(&s.name).map(|d| d.record.vertices))
        .collect();
    for (class, members) in &classes {
        let names: Vec<&str> = members
            .iter()
            .map(|&i| dataset.shapes[i].name.as_str())
            .filter(|n| done.contains_key(*n))
            .collect();
        let mut record = ClassRecord {
            name: class.to_string(),
            shapes: names.iter().map(|s| s.to_string()).collect(),
            pairs: 0,
            shared_edge_ratio: None,
        };
        if let Err(e) = dataset.check_class(class, members, &counts) {
            manifest.failures.push(Failure {
                name: class.to_string(),
                error: format!("{e:#}"),
            });
            manifest.classes.push(record);
            continue;
        }
        let edges: BTreeMap<&str, Vec<(u32, u32)>> = names
            .iter()
            .map(|n| (*n, done[*n].remesh.edges()))
            .collect();
        let adjacency: BTreeMap<&str, Adjacency> = names
            .iter()
            .map(|n| (*n, Adjacency::new(&done[*n].remesh)))
            .collect();
        let ordered: Vec<(&str, &str)> = names
            .iter()
            .flat_map(|a| names.iter().filter(move |b| *b != a).map(move |b| (*a, *b)))
            .collect();
        let results: Vec<Result<(String, String, f64)>> = pool.install(|| {
            ordered
                .par_iter()
                .map(|&(a, b)| {
                    let pi = compose(&done[a].maps.to_orig, &done[b].maps.from_orig);
                    let ratio = shared_edge_ratio(&edges[a], &pi, &adjacency[b]);
                    let rel = format!("pairs/{a}/{b}.txt");
                    let sha = if opts.pairs {
                        let text = maps::to_text(&pi);
                        let path = out.join(&rel);
                        // Rewrite only what differs: resuming leaves finished pairs alone.
                        if std::fs::read(&path).ok().as_deref() != Some(&text[..]) {
                            write_atomic(&path, &text)?;
                        }
                        bar.inc(1);
                        sha256_hex(&text)
                    } else {
                        String::new()
                    };
                    Ok((rel, sha, ratio))
                })
                .collect()
        });
        let mut ratios = Vec::new();
        for r in results {
            let (rel, sha, ratio) = r?;
            if opts.pairs {
                manifest.pairs.insert(rel, sha);
            }
            ratios.push(ratio);
        }
        record.pairs = ratios.len();
        if !ratios.is_empty() {
            record.shared_edge_ratio = Some(RatioStats {
                mean: ratios.iter().sum::<f64>() / ratios.len() as f64,
                min: ratios.iter().copied().fold(f64::INFINITY, f64::min),
                max: ratios.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            });
        }
        manifest.classes.push(record);
    }
    bar.finish_and_clear();
    manifest.failures.sort_by(|a, b| a.name.cmp(&b.name));
    manifest.seconds = start.elapsed().as_secs_f64();
    manifest.write(out)?;
    Ok(BuildReport {
        manifest,
        built,
        reused,
    })
}
