//! `taco match`: a method on every selected pair of TOSCA and/or TACO, written as
//! `OUT/matches/METHOD/DATASET/A/B.txt` (per vertex of A, the 0-based vertex of B it is
//! matched to, one per line, the layout of `pairs/`) with `B.json` beside it (the record:
//! landmarks used, seconds, optimiser outcome, the map's sha256, and the key of everything
//! it depends on). A pair whose record holds the current key and whose map is intact is not
//! recomputed, so an interrupted run resumes; files are written atomically. Pairs run in
//! parallel; every step is deterministic (exact nearest neighbours, or seeded trees).

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};
use rayon::prelude::*;
use regex::Regex;
use serde::{Deserialize, Serialize};

use super::fmaps::{fmaps, FmapsResult, FmapsSettings};
use super::landmarks::{class_landmarks, pair_landmarks, Landmarks};
use super::rematching::{match_reduced, LowShape, RematchingSettings};
use super::scalable::{reduce, ScalableSettings};
use super::zoomout::{zoomout, ZoomOutSettings};
use super::{p2p_from_fmap, SpectralShape};
use crate::io::sha256_hex;
use crate::io::write_atomic;
use crate::maps;
use crate::nn::NnSearch;
use crate::progress::Observer;
use crate::shard::Shard;
use crate::spectral::EigenSettings;
use crate::store::cache::{key, Cache};
use crate::store::eigen::EigenCache;
use crate::store::folder::{BuildFolder, Dataset, Pair};
use crate::store::matches::{pair_rel, MATCHES_DIR};

#[derive(
    Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Nogneng–Ovsjanikov 2017 functional maps (descriptor commutativity), no ICP.
    Fmaps,
    /// ZoomOut from the FMaps map.
    Zoomout,
    /// ReMatching: FMaps + ZoomOut between low-resolution remeshes (`taco lowres`), the
    /// dense map through the extended bases.
    Rematching,
    /// Scalable FMaps: FMaps + ZoomOut on the reduced basis of sampled hat functions, the
    /// dense map through U Φ̄.
    Scalable,
}

impl Method {
    /// Table 1's order.
    pub const ALL: [Method; 4] = [
        Method::Fmaps,
        Method::Zoomout,
        Method::Scalable,
        Method::Rematching,
    ];

    /// The position of the method named `name` in Table 1 (other names after them,
    /// alphabetically): the order of the report's rows and of Fig. 8's legend.
    pub fn table_order(name: &str) -> (usize, &str) {
        let rank = Method::ALL.iter().position(|m| m.name() == name);
        (rank.unwrap_or(Method::ALL.len()), name)
    }

    pub fn name(self) -> &'static str {
        match self {
            Method::Fmaps => "fmaps",
            Method::Zoomout => "zoomout",
            Method::Rematching => "rematching",
            Method::Scalable => "scalable",
        }
    }
}

/// Parameters of every method (the doc's defaults).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MatchSettings {
    /// Landmark pairs (geodesic FPS on the class's first pose; 0: none).
    pub landmarks: usize,
    pub nn: NnSearch,
    /// Seed of the randomized trees of `--nn approx`.
    pub seed: u32,
    pub fmaps: FmapsSettings,
    pub zoomout: ZoomOutSettings,
    /// Records written before a method existed read with its defaults.
    #[serde(default)]
    pub rematching: RematchingSettings,
    #[serde(default)]
    pub scalable: ScalableSettings,
}

impl Default for MatchSettings {
    fn default() -> Self {
        MatchSettings {
            landmarks: 5,
            nn: NnSearch::Exact,
            seed: 0,
            fmaps: FmapsSettings::default(),
            zoomout: ZoomOutSettings::default(),
            rematching: RematchingSettings::default(),
            scalable: ScalableSettings::default(),
        }
    }
}

#[derive(Clone, Debug)]
pub struct MatchOptions {
    pub jobs: usize,
    pub method: Method,
    pub datasets: Vec<Dataset>,
    pub only: Option<Regex>,
    pub both_directions: bool,
    pub settings: MatchSettings,
    /// The originals' folder when it moved since the build.
    pub input: Option<std::path::PathBuf>,
    /// Only the pairs shard K of N owns: positions `p % N == K` of the selected pair list
    /// (class, then source and target in numeric order); both datasets of a pair.
    pub shard: Option<Shard>,
}

/// How the L-BFGS of FMaps ended.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Optimisation {
    pub energy: f64,
    pub iterations: u64,
    pub termination: String,
}

impl Optimisation {
    fn of(r: FmapsResult) -> Optimisation {
        Optimisation {
            energy: r.energy,
            iterations: r.iterations,
            termination: r.termination,
        }
    }
}

/// `matches/METHOD/DATASET/A/B.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MatchRecord {
    pub method: Method,
    pub dataset: Dataset,
    pub source: String,
    pub target: String,
    pub landmarks: Landmarks,
    /// The method's own time (FMaps: descriptors, operators, optimisation and conversion;
    /// ZoomOut: the refinement from the FMaps map), one thread.
    pub seconds: f64,
    pub optimisation: Option<Optimisation>,
    pub map_sha256: String,
    pub settings: MatchSettings,
}

/// What a run did.
#[derive(Debug, Default)]
pub struct MatchSummary {
    pub computed: usize,
    pub reused: usize,
    /// (`DATASET A/B` or a class, error).
    pub failures: Vec<(String, String)>,
}

/// A shape made ready for a method.
enum Prepared {
    Dense(SpectralShape),
    Low(LowShape),
}

/// What a method's run adds to its record.
struct Computed {
    landmarks: Landmarks,
    seconds: f64,
    optimisation: Option<Optimisation>,
}

struct Job<'a> {
    build: &'a BuildFolder,
    /// `OUT/matches`.
    matches: &'a Path,
    /// The records, `OUT/matches/METHOD/DATASET/A/B.json`.
    records: Cache,
    settings: &'a MatchSettings,
    source: &'a str,
}

/// The shapes of one class in one dataset, and what every pair of them shares.
struct ClassData {
    dataset: Dataset,
    /// The dense eigenbases (FMaps, ZoomOut).
    shapes: BTreeMap<String, SpectralShape>,
    /// The reduced shapes (ReMatching, Scalable FMaps).
    low: BTreeMap<String, LowShape>,
    /// Vertex counts (the manifest's) and mesh digests of the shapes whose meshes verify.
    vertices: BTreeMap<String, usize>,
    landmarks: Vec<u32>,
    digests: BTreeMap<String, String>,
}

impl ClassData {
    /// The class's shapes described, none prepared; a shape whose mesh does not verify
    /// is left out, with its error.
    fn describe(
        build: &BuildFolder,
        dataset: Dataset,
        names: &[&str],
        landmarks: &[u32],
    ) -> (ClassData, Vec<anyhow::Error>) {
        let mut class = ClassData {
            dataset,
            shapes: BTreeMap::new(),
            low: BTreeMap::new(),
            vertices: BTreeMap::new(),
            landmarks: landmarks.to_vec(),
            digests: BTreeMap::new(),
        };
        let mut errors = Vec::new();
        for &n in names {
            match build
                .vertices(dataset, n)
                .and_then(|v| Ok((v, build.mesh_file(dataset, n)?.1)))
            {
                Ok((v, sha)) => {
                    class.vertices.insert(n.to_string(), v);
                    class.digests.insert(n.to_string(), sha);
                }
                Err(e) => errors.push(e),
            }
        }
        (class, errors)
    }

    /// Whether the shape is prepared for the method.
    fn prepared(&self, name: &str) -> bool {
        self.shapes.contains_key(name) || self.low.contains_key(name)
    }
}

impl Job<'_> {
    fn key(&self, method: Method, class: &ClassData, pair: &Pair, gt_sha: &str) -> String {
        // A method's key holds the settings it uses only.
        let mut s = self.settings.clone();
        if method == Method::Fmaps {
            s.zoomout = ZoomOutSettings::default();
        }
        if method != Method::Rematching {
            s.rematching = RematchingSettings::default();
        }
        if method != Method::Scalable {
            s.scalable = ScalableSettings::default();
        }
        key(&[
            "match",
            method.name(),
            class.dataset.name(),
            &class.digests[&pair.source],
            &class.digests[&pair.target],
            gt_sha,
            &serde_json::to_string(&s).expect("settings serialise"),
            self.source,
        ])
    }

    /// The record and map of a finished pair, if they match `key`.
    fn finished(
        &self,
        method: Method,
        class: &ClassData,
        pair: &Pair,
        key: &str,
    ) -> Option<(MatchRecord, Vec<u32>)> {
        let dir = method.name();
        let record: MatchRecord = self.records.get(
            &format!("{dir}/{}", pair_rel(class.dataset, pair, "json")),
            key,
        )?;
        let path = self
            .matches
            .join(dir)
            .join(pair_rel(class.dataset, pair, "txt"));
        let bytes = std::fs::read(path).ok()?;
        if sha256_hex(&bytes) != record.map_sha256 {
            return None;
        }
        let (n_a, n_b) = (class.vertices[&pair.source], class.vertices[&pair.target]);
        let map = maps::from_text(&bytes, n_a, n_b).ok()?;
        Some((record, map))
    }

    /// Writes a computed map and its record (the map first: a record names an intact map).
    fn store(
        &self,
        method: Method,
        class: &ClassData,
        pair: &Pair,
        key: &str,
        map: &[u32],
        run: Computed,
    ) -> Result<()> {
        let dir = method.name();
        let bytes = maps::to_text(map);
        let record = MatchRecord {
            method,
            dataset: class.dataset,
            source: pair.source.clone(),
            target: pair.target.clone(),
            landmarks: run.landmarks,
            seconds: run.seconds,
            optimisation: run.optimisation,
            map_sha256: sha256_hex(&bytes),
            settings: self.settings.clone(),
        };
        let map_path = self
            .matches
            .join(dir)
            .join(pair_rel(class.dataset, pair, "txt"));
        write_atomic(&map_path, &bytes)?;
        let json = format!("{dir}/{}", pair_rel(class.dataset, pair, "json"));
        self.records.put(&json, key, &record)
    }

    /// FMaps on a pair (reused when finished): the map, the landmarks it used, and whether
    /// it was computed now.
    fn fmaps(
        &self,
        class: &ClassData,
        pair: &Pair,
        gt: &(Vec<u32>, String),
    ) -> Result<(Vec<u32>, Landmarks, bool)> {
        let key = self.key(Method::Fmaps, class, pair, &gt.1);
        if let Some((record, map)) = self.finished(Method::Fmaps, class, pair, &key) {
            return Ok((map, record.landmarks, false));
        }
        let (a, b) = (&class.shapes[&pair.source], &class.shapes[&pair.target]);
        let lm = pair_landmarks(self.build, class.dataset, pair, &class.landmarks, &gt.0)?;
        let t = Instant::now();
        let s = self.settings;
        let r = fmaps(a, b, &lm.source, &lm.target, &s.fmaps)?;
        let map = p2p_from_fmap(&r.c, a, b, s.nn, s.seed)?;
        let run = Computed {
            landmarks: lm.clone(),
            seconds: t.elapsed().as_secs_f64(),
            optimisation: Some(Optimisation::of(r)),
        };
        self.store(Method::Fmaps, class, pair, &key, &map, run)?;
        Ok((map, lm, true))
    }

    /// Whether every pair of `pairs` has its finished map, judged from the described class
    /// alone: a class done in an earlier run is not prepared again.
    fn all_finished(&self, method: Method, class: &ClassData, pairs: &[&Pair]) -> bool {
        pairs.iter().all(|pair| {
            class.digests.contains_key(&pair.source)
                && class.digests.contains_key(&pair.target)
                && self
                    .build
                    .ground_truth(class.dataset, pair)
                    .is_ok_and(|gt| {
                        let key = self.key(method, class, pair, &gt.1);
                        self.finished(method, class, pair, &key).is_some()
                    })
        })
    }

    /// One pair with `method`; returns whether anything was computed.
    fn pair(&self, method: Method, class: &ClassData, pair: &Pair) -> Result<bool> {
        let gt = self.build.ground_truth(class.dataset, pair)?;
        match method {
            Method::Fmaps => Ok(self.fmaps(class, pair, &gt)?.2),
            Method::Rematching | Method::Scalable => {
                let key = self.key(method, class, pair, &gt.1);
                if self.finished(method, class, pair, &key).is_some() {
                    return Ok(false);
                }
                let (a, b) = (&class.low[&pair.source], &class.low[&pair.target]);
                let lm = pair_landmarks(self.build, class.dataset, pair, &class.landmarks, &gt.0)?;
                let t = Instant::now();
                let s = self.settings;
                let dense_iterations = match method {
                    Method::Scalable => s.scalable.dense_iterations,
                    _ => 0,
                };
                let (map, r) = match_reduced(
                    a,
                    b,
                    &lm.source,
                    &lm.target,
                    &s.fmaps,
                    &s.zoomout,
                    dense_iterations,
                    s.nn,
                    s.seed,
                )?;
                let run = Computed {
                    landmarks: lm,
                    seconds: t.elapsed().as_secs_f64(),
                    optimisation: Some(Optimisation::of(r)),
                };
                self.store(method, class, pair, &key, &map, run)?;
                Ok(true)
            }
            Method::Zoomout => {
                let key = self.key(Method::Zoomout, class, pair, &gt.1);
                if self.finished(Method::Zoomout, class, pair, &key).is_some() {
                    return Ok(false);
                }
                let (t0, landmarks, _) = self.fmaps(class, pair, &gt)?;
                let (a, b) = (&class.shapes[&pair.source], &class.shapes[&pair.target]);
                let t = Instant::now();
                let s = self.settings;
                let map = zoomout(&t0, a, b, &s.zoomout, s.nn, s.seed)?;
                let seconds = t.elapsed().as_secs_f64();
                let run = Computed {
                    landmarks,
                    seconds,
                    optimisation: None,
                };
                self.store(method, class, pair, &key, &map, run)?;
                Ok(true)
            }
        }
    }
}

/// Runs `opts.method` on the selected pairs of the build in `out`; progress goes to
/// `observer` (stage `match`, one item per pair and dataset).
pub fn run(out: &Path, opts: &MatchOptions, observer: &dyn Observer) -> Result<MatchSummary> {
    let build = BuildFolder::open(out, opts.input.as_deref())?;
    let mut pairs = build.pairs(opts.only.as_ref(), opts.both_directions);
    if let Some(shard) = opts.shard {
        pairs = pairs
            .into_iter()
            .enumerate()
            .filter(|(p, _)| shard.owns(*p))
            .map(|(_, pair)| pair)
            .collect();
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.jobs.max(1))
        .build()?;
    let cache = Cache::new(out);
    let source = crate::versions().source;
    let matches = out.join(MATCHES_DIR);
    let job = Job {
        build: &build,
        matches: &matches,
        records: Cache::new_at(&matches),
        settings: &opts.settings,
        source: &source,
    };
    let eigen_settings = EigenSettings::default();
    let eigen = EigenCache {
        cache: &cache,
        settings: &eigen_settings,
        source: &source,
        compute: true,
    };
    let mut by_class: BTreeMap<&str, Vec<&Pair>> = BTreeMap::new();
    for p in &pairs {
        by_class.entry(&p.class).or_default().push(p);
    }
    let mut summary = MatchSummary::default();
    observer.begin("match", pairs.len() * opts.datasets.len());
    for (class, class_pairs) in by_class {
        let landmarks = match class_landmarks(&build, class, opts.settings.landmarks) {
            Ok(l) => l,
            Err(e) => {
                summary.failures.push((class.to_string(), format!("{e:#}")));
                continue;
            }
        };
        let mut names: Vec<&str> = class_pairs
            .iter()
            .flat_map(|p| [p.source.as_str(), p.target.as_str()])
            .collect();
        names.sort();
        names.dedup();
        for &dataset in &opts.datasets {
            let (mut data, errors) = ClassData::describe(&build, dataset, &names, &landmarks);
            for e in errors {
                summary
                    .failures
                    .push((format!("{} {class}", dataset.name()), format!("{e:#}")));
            }
            if job.all_finished(opts.method, &data, &class_pairs) {
                for p in &class_pairs {
                    observer.advance("match", &format!("{} {}", dataset.name(), p.path()));
                }
                summary.reused += class_pairs.len();
                continue;
            }
            let described: Vec<&str> = names
                .iter()
                .copied()
                .filter(|n| data.digests.contains_key(*n))
                .collect();
            let loaded: Vec<Result<(String, Prepared)>> = pool.install(|| {
                described
                    .par_iter()
                    .map(|&n| {
                        let prepared = if opts.method == Method::Rematching {
                            let mesh = build.mesh(dataset, n)?;
                            let stem = format!("{}/{n}", dataset.name());
                            LowShape::new(&mesh, &stem, &opts.settings.rematching, &cache, &source)
                                .map(Prepared::Low)
                                .with_context(|| {
                                    format!("low-resolution shape of {n} ({})", dataset.name())
                                })?
                        } else if opts.method == Method::Scalable {
                            let mesh = build.mesh(dataset, n)?;
                            reduce(&mesh, &opts.settings.scalable)
                                .and_then(|r| r.into_low_shape(&mesh))
                                .map(Prepared::Low)
                                .with_context(|| {
                                    format!("reduced basis of {n} ({})", dataset.name())
                                })?
                        } else {
                            eigen
                                .build_shape(&build, dataset, n)
                                .and_then(|(basis, area)| {
                                    SpectralShape::from_eigenbasis(basis, area)
                                })
                                .map(Prepared::Dense)
                                .with_context(|| {
                                    format!("eigenbasis of {n} ({})", dataset.name())
                                })?
                        };
                        Ok((n.to_string(), prepared))
                    })
                    .collect()
            });
            for r in loaded {
                match r {
                    Ok((n, Prepared::Dense(s))) => {
                        data.shapes.insert(n, s);
                    }
                    Ok((n, Prepared::Low(s))) => {
                        data.low.insert(n, s);
                    }
                    Err(e) => summary
                        .failures
                        .push((format!("{} {class}", dataset.name()), format!("{e:#}"))),
                }
            }
            let results: Vec<(String, Result<bool>)> = pool.install(|| {
                class_pairs
                    .par_iter()
                    .map(|p| {
                        let name = format!("{} {}", dataset.name(), p.path());
                        let r = if data.prepared(&p.source) && data.prepared(&p.target) {
                            job.pair(opts.method, &data, p)
                        } else {
                            Err(anyhow::anyhow!(
                                "an eigenbasis is missing (see the class's error)"
                            ))
                        };
                        observer.advance("match", &name);
                        (name, r)
                    })
                    .collect()
            });
            for (name, r) in results {
                match r {
                    Ok(true) => summary.computed += 1,
                    Ok(false) => summary.reused += 1,
                    Err(e) => summary.failures.push((name, format!("{e:#}"))),
                }
            }
        }
    }
    observer.end("match");
    summary.failures.sort();
    Ok(summary)
}
