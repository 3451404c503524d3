//! The 3-D report: `OUT/report/index.html`, a page that opens from `file://` with no server
//! and no network — the summary (tables, figures) and a viewer of every class's pairs from
//! its first shape (A = the first shape, B = each other one), per dataset and method: both
//! shapes in linked cameras, coloured by B's [`Pattern`] pulled back through the map, by
//! the map's geodesic error, or plain, wireframe on request. The viewer's code is ours
//! (`viewer.js`, WebGL 2, no library).
//!
//! Data lives beside the page in `report/viewer/` as scripts (a page from `file://` may load
//! scripts but not fetch files), each `taco.data(ID, BASE64)` of a zlib-compressed
//! little-endian record, ID being the script's path inside `viewer/` without `.js` (the
//! page derives it from the file), loaded when a pair is picked:
//! - `mesh/DATASET/NAME.js`: u32 vertex count n, u32 triangle count m, f32 bbox min[3] and
//!   max[3], u16 positions quantised over the bbox [3n], u32 triangles [3m] — unless the
//!   mesh shares them with other poses of its class (most of TOSCA's), which are then
//!   written once, `faces/DATASET/FIRST.js` (FIRST: the first of those poses): u32 m, u32
//!   triangles [3m], named by the catalog's `faces` of each;
//! - `map/I/DATASET/A/B.js`, I the method's position in the catalog's `methods` (0: the
//!   ground truth, named "ground truth"): u32 n_A, u32 image
//!   per vertex of A [n_A], u8 error per vertex of A [n_A] (error over diam(B) × 254 /
//!   [`ERROR_SCALE`], clipped to 254; 255 where no error is known);
//! - `catalog.js`: `taco.catalog({...})`, the classes, pairs, methods, datasets and the
//!   sides of their pairs, each mesh's and map's file or the reason it is missing, each
//!   shape's pattern parameters, and the error colouring's scale.

use std::collections::{BTreeMap, BTreeSet};
use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Result;
use base64::Engine as _;
use rayon::prelude::*;
use serde::Serialize;

use super::pictures::{read_map, spread_errors, ERROR_SCALE};
use crate::bench::ScoredErrors;
use crate::io::{remove_files_except, write_atomic};
use crate::mesh::Mesh;
use crate::render::Pattern;
use crate::store::folder::{BuildFolder, Dataset, Pair};
use crate::store::matches::pair_rel;

/// A method's name and the folder of its `DATASET/A/B.txt` maps.
type MethodFolder<'a> = (&'a str, &'a Path);

/// Per vertex of A, its error over diam(B) when known.
type SpreadErrors = Vec<Option<f64>>;

/// The folder of the viewer's data inside `report/` (`viewer.js` strips it from a file's
/// path to get its data id).
pub const VIEWER_DIR: &str = "viewer";
/// The method name of the ground truth in the viewer.
const TRUTH: &str = "ground truth";
const PAGE: &str = include_str!("viewer.html");
const SCRIPT: &str = include_str!("viewer.js");

#[derive(Serialize)]
struct Catalog {
    classes: Vec<ClassEntry>,
    methods: Vec<String>,
    datasets: Vec<&'static str>,
    /// `DATASET` → the datasets whose meshes are its pairs' A and B (MIXED: TOSCA, TACO).
    sides: BTreeMap<&'static str, [&'static str; 2]>,
    /// `DATASET/NAME` → its mesh file, or why there is none (TOSCA, TACO and PARTIAL's
    /// parts).
    shapes: BTreeMap<String, DataEntry>,
    /// Original shape name → its pattern.
    patterns: BTreeMap<String, Pattern>,
    /// `METHOD/DATASET/A/B` → its file, or why there is none.
    maps: BTreeMap<String, DataEntry>,
    error_scale: f64,
}

#[derive(Serialize)]
struct ClassEntry {
    name: String,
    /// (A, B) of the pairs shown.
    pairs: Vec<(String, String)>,
}

/// A mesh's or a map's data script (`viewer/ID.js`, which passes ID to `taco.data`), or
/// why there is none.
#[derive(Serialize)]
struct DataEntry {
    file: Option<String>,
    missing: Option<String>,
    /// A mesh's triangles when its class shares them (TOSCA's poses): that file's.
    #[serde(skip_serializing_if = "Option::is_none")]
    faces: Option<String>,
}

impl DataEntry {
    fn written(rel: &str) -> DataEntry {
        DataEntry {
            file: Some(format!("{VIEWER_DIR}/{rel}")),
            missing: None,
            faces: None,
        }
    }

    fn missing(e: &anyhow::Error) -> DataEntry {
        DataEntry {
            file: None,
            missing: Some(format!("{e:#}")),
            faces: None,
        }
    }
}

/// A data script: `taco.data(ID, BASE64 of zlib(bytes));`. Level 2: on full TOSCA's report
/// both smaller (85.8 MB against 88.5) and faster (7.0 s against 9.9) than level 6.
fn data_script(id: &str, bytes: &[u8]) -> Result<Vec<u8>> {
    let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::new(2));
    z.write_all(bytes)?;
    let packed = base64::engine::general_purpose::STANDARD.encode(z.finish()?);
    Ok(format!("taco.data({}, \"{packed}\");\n", serde_json::to_string(id)?).into_bytes())
}

/// A mesh record; its triangles only when `with_triangles` (otherwise they are its
/// class's [`faces_bytes`]).
fn mesh_bytes(m: &Mesh, with_triangles: bool) -> Vec<u8> {
    let bbox = m.bbox();
    let mut b = Vec::with_capacity(32 + 6 * m.n_vertices() + 12 * m.n_faces());
    b.extend((m.n_vertices() as u32).to_le_bytes());
    b.extend((m.n_faces() as u32).to_le_bytes());
    for v in bbox.min.iter().chain(&bbox.max) {
        b.extend((*v as f32).to_le_bytes());
    }
    for p in &m.positions {
        for ((&x, &lo), &hi) in p.iter().zip(&bbox.min).zip(&bbox.max) {
            let t = if hi > lo { (x - lo) / (hi - lo) } else { 0.0 };
            b.extend(((t * 65535.0).round() as u16).to_le_bytes());
        }
    }
    if with_triangles {
        b.extend(m.triangles.iter().flatten().flat_map(|i| i.to_le_bytes()));
    }
    b
}

/// The triangles that the poses of a class share: u32 m, u32 triangles [3m].
fn faces_bytes(triangles: &[[u32; 3]]) -> Vec<u8> {
    let mut b = Vec::with_capacity(4 + 12 * triangles.len());
    b.extend((triangles.len() as u32).to_le_bytes());
    b.extend(triangles.iter().flatten().flat_map(|i| i.to_le_bytes()));
    b
}

fn map_bytes(map: &[u32], errors: Option<&[Option<f64>]>) -> Vec<u8> {
    let mut b = Vec::with_capacity(4 + 5 * map.len());
    b.extend((map.len() as u32).to_le_bytes());
    for &y in map {
        b.extend(y.to_le_bytes());
    }
    for x in 0..map.len() {
        b.push(match errors.and_then(|e| e[x]) {
            Some(e) => ((e / ERROR_SCALE * 254.0).round().clamp(0.0, 254.0)) as u8,
            None => 255,
        });
    }
    b
}

/// The pairs the viewer shows: per identity class, its first shape to each other one.
fn shown_pairs(build: &BuildFolder) -> Vec<Pair> {
    let all = build.pairs(None, false, None);
    let mut firsts: BTreeMap<&str, &str> = BTreeMap::new();
    for p in &all {
        firsts.entry(p.class.as_str()).or_insert(p.source.as_str());
    }
    all.iter()
        .filter(|p| firsts.get(p.class.as_str()) == Some(&p.source.as_str()))
        .cloned()
        .collect()
}

/// Writes `report/index.html` (with `summary_md` as its first part) and `report/viewer/`
/// for the maps of `methods` (name, folder with `DATASET/A/B.txt`).
pub fn write(
    build: &BuildFolder,
    methods: &[(String, std::path::PathBuf)],
    summary_md: &str,
) -> Result<()> {
    let report = build.out.join(super::REPORT_DIR);
    let dir = report.join(VIEWER_DIR);
    let pairs = shown_pairs(build);
    // MIXED and PARTIAL when a method matched them; MIXED's meshes are TOSCA's and
    // TACO's, PARTIAL's sources its own parts.
    let matched = |d: Dataset| methods.iter().any(|(_, dir)| dir.join(d.name()).is_dir());
    let mut shape_datasets = vec![Dataset::Tosca, Dataset::Taco];
    let mut datasets = shape_datasets.clone();
    if matched(Dataset::Mixed) {
        datasets.push(Dataset::Mixed);
    }
    if matched(Dataset::Partial) {
        datasets.push(Dataset::Partial);
        shape_datasets.push(Dataset::Partial);
    }
    let mut names: Vec<&str> = pairs
        .iter()
        .flat_map(|p| [p.source.as_str(), p.target.as_str()])
        .collect();
    names.sort_unstable();
    names.dedup();
    // Meshes, and the patterns of the originals, a class at a time: poses that share
    // their triangles (most of TOSCA's) have them in one faces file.
    let mut class_of: BTreeMap<&str, &str> = BTreeMap::new();
    for p in &pairs {
        class_of.insert(p.source.as_str(), p.class.as_str());
        class_of.insert(p.target.as_str(), p.class.as_str());
    }
    let mut groups: BTreeMap<(Dataset, &str), Vec<&str>> = BTreeMap::new(); // and class
    for &d in &shape_datasets {
        for &n in &names {
            groups.entry((d, class_of[n])).or_default().push(n);
        }
    }
    let written: Vec<Vec<(String, DataEntry, Option<Pattern>)>> = groups
        .par_iter()
        .map(|(&(d, _class), members)| -> Result<_> {
            let loaded: Vec<(&str, Result<Mesh>)> =
                members.iter().map(|&n| (n, build.mesh(d, n))).collect();
            // Poses with the same triangles share the file of the first of them.
            let mut faces: Vec<Option<String>> = vec![None; loaded.len()];
            for (i, (first, mesh)) in loaded.iter().enumerate() {
                let Ok(m) = mesh else { continue };
                if faces[i].is_some() {
                    continue;
                }
                let same: Vec<usize> = (i + 1..loaded.len())
                    .filter(|&j| faces[j].is_none())
                    .filter(|&j| matches!(&loaded[j].1, Ok(o) if o.triangles == m.triangles))
                    .collect();
                if same.is_empty() {
                    continue;
                }
                let id = format!("faces/{}/{first}", d.name());
                let rel = format!("{id}.js");
                write_atomic(
                    &dir.join(&rel),
                    &data_script(&id, &faces_bytes(&m.triangles))?,
                )?;
                for j in std::iter::once(i).chain(same) {
                    faces[j] = Some(format!("{VIEWER_DIR}/{rel}"));
                }
            }
            loaded
                .into_iter()
                .zip(faces)
                .map(|((name, mesh), faces)| {
                    let id = format!("{}/{name}", d.name());
                    let rel = format!("mesh/{id}.js");
                    Ok(match mesh {
                        Ok(m) => {
                            let bytes = mesh_bytes(&m, faces.is_none());
                            write_atomic(
                                &dir.join(&rel),
                                &data_script(&format!("mesh/{id}"), &bytes)?,
                            )?;
                            let pattern = (d == Dataset::Tosca).then(|| Pattern::for_mesh(&m));
                            let entry = DataEntry {
                                faces,
                                ..DataEntry::written(&rel)
                            };
                            (id, entry, pattern)
                        }
                        Err(e) => (id, DataEntry::missing(&e), None),
                    })
                })
                .collect()
        })
        .collect::<Result<_>>()?;
    let meshes = written.into_iter().flatten();
    let mut shapes = BTreeMap::new();
    let mut patterns = BTreeMap::new();
    for (id, entry, pattern) in meshes {
        if let Some(p) = pattern {
            patterns.insert(id.strip_prefix("tosca/").unwrap_or(&id).to_string(), p);
        }
        shapes.insert(id, entry);
    }
    // Maps: the ground truth, then every method's.
    // Files go by position (`map/I/…`), names are shown: a method may be called anything.
    let mut method_names = vec![TRUTH.to_string()];
    let mut folders: Vec<Option<MethodFolder>> = vec![None];
    for (n, d) in methods {
        method_names.push(if n == TRUTH {
            format!("{n} (method)")
        } else {
            n.clone()
        });
        folders.push(Some((n.as_str(), d.as_path())));
    }
    let mut map_jobs: Vec<(usize, Option<MethodFolder>, Dataset, &Pair)> = Vec::new();
    for (i, &folder) in folders.iter().enumerate() {
        for &d in &datasets {
            map_jobs.extend(pairs.iter().map(|p| (i, folder, d, p)));
        }
    }
    let scored = ScoredErrors::new(build);
    let maps: BTreeMap<String, DataEntry> = map_jobs
        .par_iter()
        .map(
            |&(index, folder, dataset, pair)| -> Result<(String, DataEntry)> {
                let at = format!("{}/{}", dataset.name(), pair.path());
                let id = format!("{}/{at}", method_names[index]);
                let file_id = format!("map/{index}/{at}");
                let read = (|| -> Result<(Vec<u32>, Option<SpreadErrors>)> {
                    let n_a = build.vertices(dataset.source_side(), &pair.source)?;
                    let n_b = build.vertices(dataset.target_side(), &pair.target)?;
                    match folder {
                        None => Ok((
                            build.ground_truth(dataset, pair)?.0,
                            Some(vec![Some(0.0); n_a]),
                        )),
                        Some((method, f)) => {
                            let path = f.join(pair_rel(dataset, pair, "txt"));
                            let (map, bytes) = read_map(&build.out, &path, n_a, n_b)?;
                            let errors = match scored.get(method, dataset, pair, &bytes) {
                                Some(e) => Some(spread_errors(
                                    &build.mesh(dataset.source_side(), &pair.source)?,
                                    &e,
                                )),
                                None => None,
                            };
                            Ok((map, errors))
                        }
                    }
                })();
                Ok(match read {
                    Ok((map, errors)) => {
                        let rel = format!("{file_id}.js");
                        let bytes = map_bytes(&map, errors.as_deref());
                        write_atomic(&dir.join(&rel), &data_script(&file_id, &bytes)?)?;
                        (id, DataEntry::written(&rel))
                    }
                    Err(e) => (id, DataEntry::missing(&e)),
                })
            },
        )
        .collect::<Result<_>>()?;
    let mut classes: Vec<ClassEntry> = Vec::new();
    for p in &pairs {
        if classes.last().map(|c| c.name.as_str()) != Some(p.class.as_str()) {
            classes.push(ClassEntry {
                name: p.class.clone(),
                pairs: Vec::new(),
            });
        }
        let c = classes.last_mut().expect("pushed");
        c.pairs.push((p.source.clone(), p.target.clone()));
    }
    let catalog = Catalog {
        classes,
        methods: method_names,
        datasets: datasets.iter().map(|d| d.name()).collect(),
        sides: datasets
            .iter()
            .map(|d| (d.name(), [d.source_side().name(), d.target_side().name()]))
            .collect(),
        shapes,
        patterns,
        maps,
        error_scale: ERROR_SCALE,
    };
    write_atomic(
        &dir.join("catalog.js"),
        format!("taco.catalog({});\n", serde_json::to_string(&catalog)?).as_bytes(),
    )?;
    // Files of an earlier report that this one does not name (other pairs, methods or
    // layouts) go.
    let files = catalog.shapes.values().flat_map(|e| [&e.file, &e.faces]);
    let files = files.chain(catalog.maps.values().map(|e| &e.file));
    let named: BTreeSet<PathBuf> = files
        .flatten()
        .map(|f| report.join(f))
        .chain([dir.join("catalog.js")])
        .collect();
    remove_files_except(&dir, &named)?;
    let mut summary = String::new();
    pulldown_cmark::html::push_html(
        &mut summary,
        pulldown_cmark::Parser::new_ext(summary_md, pulldown_cmark::Options::ENABLE_TABLES),
    );
    let page = PAGE
        .replace("{{SUMMARY}}", &summary)
        .replace("{{SCRIPT}}", SCRIPT);
    write_atomic(&report.join("index.html"), page.as_bytes())
}
