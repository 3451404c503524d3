//! `taco match`: a method on every selected pair of TOSCA, TACO and/or MIXED, written as
//! `OUT/matches/METHOD/DATASET/A/B.txt` (per vertex of A, the 0-based vertex of B it is
//! matched to, one per line, the layout of `pairs/`) with `B.json` beside it (the record:
//! landmarks used, seconds, optimiser outcome, the map's sha256, and the key of everything
//! it depends on). A pair whose record holds the current key and whose map is intact is not
//! recomputed, so an interrupted run resumes; files are written atomically. The pairs of a
//! class and dataset share the per-shape work; they run on the [`Runner`], which shards them
//! (shard K of N: positions `p % N == K` of the selected pair list, every dataset) and
//! names the shard of every pair a merge finds missing. Every step is deterministic (exact
//! nearest neighbours, or seeded trees).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Result;
use rayon::prelude::*;
use regex_lite::Regex;
use serde::{Deserialize, Serialize};

use super::landmarks::{class_landmarks, pair_landmarks, Landmarks};
use super::method::{Fmaps, Matcher, Rematching, Scalable, ShapeSource, Zoomout};
pub use super::method::{MatchSettings, Method, Optimisation};
use crate::io::sha256_hex;
use crate::io::write_atomic;
use crate::maps;
use crate::mesh::Mesh;
use crate::progress::Observer;
use crate::runner::{self, Item, Lookup, Runner, Stage};
use crate::shard::Portion;
use crate::spectral::{EigenSettings, Eigenbasis};
use crate::store::cache::{key, Cache};
use crate::store::eigen::EigenCache;
use crate::store::folder::{BuildFolder, Dataset, Pair, PairSample};
use crate::store::matches::{pair_rel, MATCHES_DIR};

#[derive(Clone, Debug)]
pub struct MatchOptions {
    pub jobs: usize,
    pub method: Method,
    pub datasets: Vec<Dataset>,
    pub only: Option<Regex>,
    pub both_directions: bool,
    /// A deterministic subset of the pairs (all when `None`).
    pub pairs_sample: Option<PairSample>,
    pub settings: MatchSettings,
    /// The originals' folder when it moved since the build.
    pub input: Option<PathBuf>,
    /// Every pair, the pairs shard K of N owns (positions `p % N == K` of the selected pair
    /// list: class, then source and target in numeric order; every dataset of a pair), or
    /// the merge: nothing computed, every missing pair named with its shard.
    pub portion: Portion,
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
    /// (`DATASET A/B` or `DATASET class`, error).
    pub failures: Vec<(String, String)>,
}

/// A shape as one side of a dataset's pairs: (the dataset holding it, its name).
type SideShape = (Dataset, String);

/// One class of one dataset as the manifest describes it: what the keys of its pairs need.
struct ClassData {
    dataset: Dataset,
    class: String,
    /// Vertex counts (the manifest's) and mesh digests of the shapes whose meshes verify,
    /// on each side of the pairs ([`Dataset::source_side`], [`Dataset::target_side`]).
    vertices: BTreeMap<SideShape, usize>,
    digests: BTreeMap<SideShape, String>,
    /// Why a shape is left out, on the side it failed.
    errors: BTreeMap<SideShape, String>,
}

impl ClassData {
    fn describe(build: &BuildFolder, dataset: Dataset, class: &str, names: &[&str]) -> ClassData {
        let mut data = ClassData {
            dataset,
            class: class.to_string(),
            vertices: BTreeMap::new(),
            digests: BTreeMap::new(),
            errors: BTreeMap::new(),
        };
        let mut sides = vec![dataset.source_side(), dataset.target_side()];
        sides.dedup();
        for &n in names {
            for &side in &sides {
                match build
                    .vertices(side, n)
                    .and_then(|v| Ok((v, build.mesh_file(side, n)?.1)))
                {
                    Ok((v, sha)) => {
                        data.vertices.insert((side, n.to_string()), v);
                        data.digests.insert((side, n.to_string()), sha);
                    }
                    Err(e) => {
                        data.errors.insert((side, n.to_string()), format!("{e:#}"));
                    }
                }
            }
        }
        data
    }

    /// The source and the target of `pair` as [`SideShape`]s.
    fn sides(&self, pair: &Pair) -> (SideShape, SideShape) {
        (
            (self.dataset.source_side(), pair.source.clone()),
            (self.dataset.target_side(), pair.target.clone()),
        )
    }
}

/// One pair of one dataset.
struct PairItem {
    /// Key of its [`ClassData`].
    group: String,
    pair: Pair,
}

/// What the pairs of a class share: the prepared shapes and the class's landmarks.
struct Prepared<S> {
    shapes: BTreeMap<SideShape, S>,
    landmarks: Vec<u32>,
}

/// A shape of the build folder as a method's [`ShapeSource`].
struct BuildShape<'a> {
    build: &'a BuildFolder,
    eigen: &'a EigenCache<'a>,
    cache: &'a Cache,
    source: &'a str,
    dataset: Dataset,
    name: &'a str,
}

impl ShapeSource for BuildShape<'_> {
    fn label(&self) -> String {
        format!("{} ({})", self.name, self.dataset.name())
    }
    fn mesh(&self) -> Result<Mesh> {
        if self.dataset == Dataset::Points {
            anyhow::bail!(
                "{}: a point cloud, without faces: Scalable FMaps and ReMatching remesh or \
                 sample a triangle mesh; POINTS pairs are for FMaps and ZoomOut",
                self.label()
            );
        }
        self.build.mesh(self.dataset, self.name)
    }
    fn eigenbasis(&self) -> Result<(Eigenbasis, f64)> {
        self.eigen.build_shape(self.build, self.dataset, self.name)
    }
    fn cache(&self) -> Option<(&Cache, String, &str)> {
        Some((
            self.cache,
            format!("{}/{}", self.dataset.name(), self.name),
            self.source,
        ))
    }
}

/// The match stage of one method.
struct MatchStage<'a, M: Matcher> {
    matcher: &'a M,
    build: &'a BuildFolder,
    /// `OUT/matches`.
    matches: PathBuf,
    /// The records, `OUT/matches/METHOD/DATASET/A/B.json`.
    records: Cache,
    /// `OUT/cache` (eigenbases, low-resolution shapes).
    cache: &'a Cache,
    eigen: EigenCache<'a>,
    settings: &'a MatchSettings,
    source: &'a str,
    /// What shards and merge share beyond the method's settings: the pair selection.
    selection: String,
    classes: BTreeMap<String, ClassData>,
}

impl<M: Matcher> MatchStage<'_, M> {
    fn class(&self, item: &Item<PairItem>) -> &ClassData {
        &self.classes[&item.data.group]
    }

    /// The key of a pair's map by `method`: the meshes, the ground truth, the settings the
    /// method uses, the code.
    fn key(
        &self,
        method: &dyn UsedSettings,
        class: &ClassData,
        pair: &Pair,
        gt_sha: &str,
    ) -> String {
        key(&[
            "match",
            method.method_name(),
            class.dataset.name(),
            &class.digests[&class.sides(pair).0],
            &class.digests[&class.sides(pair).1],
            gt_sha,
            &method.used(self.settings).to_string(),
            self.source,
        ])
    }

    fn map_path(&self, method: Method, class: &ClassData, pair: &Pair) -> PathBuf {
        self.matches
            .join(method.name())
            .join(pair_rel(class.dataset, pair, "txt"))
    }

    /// The record and map of a finished pair, if they match `key`.
    fn finished(
        &self,
        method: Method,
        class: &ClassData,
        pair: &Pair,
        key: &str,
    ) -> Option<(MatchRecord, Vec<u32>)> {
        let rel = format!(
            "{}/{}",
            method.name(),
            pair_rel(class.dataset, pair, "json")
        );
        let record: MatchRecord = self.records.get(&rel, key)?;
        let bytes = std::fs::read(self.map_path(method, class, pair)).ok()?;
        if sha256_hex(&bytes) != record.map_sha256 {
            return None;
        }
        let (a, b) = class.sides(pair);
        let (n_a, n_b) = (class.vertices[&a], class.vertices[&b]);
        let map = maps::from_text(&bytes, n_a, n_b).ok()?;
        Some((record, map))
    }

    /// The pair's map by `method`, from its record or computed and stored (the map first:
    /// a record names an intact map).
    fn map(
        &self,
        method: &dyn Matcher<Shape = M::Shape>,
        class: &ClassData,
        prepared: &Prepared<M::Shape>,
        pair: &Pair,
    ) -> Result<Vec<u32>> {
        let gt = self.build.ground_truth(class.dataset, pair)?;
        let key = self.key(&method, class, pair, &gt.1);
        if let Some((_, map)) = self.finished(method.method(), class, pair, &key) {
            return Ok(map);
        }
        let start = match method.starts_from() {
            Some(base) => Some(self.map(base, class, prepared, pair)?),
            None => None,
        };
        let lm = pair_landmarks(self.build, class.dataset, pair, &prepared.landmarks, &gt.0)?;
        let (a, b) = class.sides(pair);
        let (a, b) = (&prepared.shapes[&a], &prepared.shapes[&b]);
        let t = Instant::now();
        let m = method.match_pair(self.settings, a, b, &lm, start.as_deref())?;
        let seconds = t.elapsed().as_secs_f64();
        let bytes = maps::to_text(&m.map);
        let record = MatchRecord {
            method: method.method(),
            dataset: class.dataset,
            source: pair.source.clone(),
            target: pair.target.clone(),
            landmarks: lm,
            seconds,
            optimisation: m.optimisation,
            map_sha256: sha256_hex(&bytes),
            settings: self.settings.clone(),
        };
        write_atomic(&self.map_path(method.method(), class, pair), &bytes)?;
        let rel = format!(
            "{}/{}",
            method.method().name(),
            pair_rel(class.dataset, pair, "json")
        );
        self.records.put(&rel, &key, &record)?;
        Ok(m.map)
    }
}

/// The name and used settings of a method, for keys (object-safe for every shape type).
trait UsedSettings {
    fn method_name(&self) -> &'static str;
    fn used(&self, s: &MatchSettings) -> serde_json::Value;
}

impl<T: Matcher + ?Sized> UsedSettings for &T {
    fn method_name(&self) -> &'static str {
        self.method().name()
    }
    fn used(&self, s: &MatchSettings) -> serde_json::Value {
        self.used_settings(s)
    }
}

impl<M: Matcher> Stage for MatchStage<'_, M> {
    type Data = PairItem;
    type Shared = Prepared<M::Shape>;
    type Output = ();

    fn name(&self) -> String {
        format!("match-{}", self.matcher.method().name())
    }

    fn settings(&self) -> String {
        key(&[
            &self.name(),
            &self.matcher.used_settings(self.settings).to_string(),
            &self.selection,
            self.source,
        ])
    }

    fn lookup(&self, item: &Item<PairItem>) -> Result<Lookup<()>> {
        let class = self.class(item);
        let pair = &item.data.pair;
        let (a, b) = class.sides(pair);
        for side in [&a, &b] {
            if let Some(e) = class.errors.get(side) {
                anyhow::bail!("{}: {e}", side.1);
            }
        }
        let gt = self.build.ground_truth(class.dataset, pair)?;
        let key = self.key(&self.matcher, class, pair, &gt.1);
        Ok(
            match self.finished(self.matcher.method(), class, pair, &key) {
                Some(_) => Lookup::Found(()),
                None => Lookup::absent(),
            },
        )
    }

    fn prepare(&self, group: &str, items: &[&Item<PairItem>]) -> Result<Prepared<M::Shape>> {
        let class = &self.classes[group];
        let landmarks = class_landmarks(self.build, &class.class, self.settings.landmarks)?;
        let mut sides: Vec<SideShape> = items
            .iter()
            .flat_map(|i| {
                let (a, b) = class.sides(&i.data.pair);
                [a, b]
            })
            .collect();
        sides.sort();
        sides.dedup();
        let shapes = sides
            .into_par_iter()
            .map(|(dataset, name)| {
                let shape = BuildShape {
                    build: self.build,
                    eigen: &self.eigen,
                    cache: self.cache,
                    source: self.source,
                    dataset,
                    name: &name,
                };
                let prepared = self.matcher.prepare(self.settings, &shape)?;
                Ok(((dataset, name), prepared))
            })
            .collect::<Result<_>>()?;
        Ok(Prepared { shapes, landmarks })
    }

    fn compute(&self, prepared: &Prepared<M::Shape>, item: &Item<PairItem>) -> Result<()> {
        self.map(self.matcher, self.class(item), prepared, &item.data.pair)
            .map(|_| ())
    }
}

/// Runs `opts.method` on the selected pairs of the build in `out`; progress goes to
/// `observer` (stage `match-METHOD`, one item per pair and dataset).
pub fn run(out: &Path, opts: &MatchOptions, observer: &dyn Observer) -> Result<MatchSummary> {
    match opts.method {
        Method::Fmaps => run_with(&Fmaps, out, opts, observer),
        Method::Zoomout => run_with(&Zoomout, out, opts, observer),
        Method::Rematching => run_with(&Rematching, out, opts, observer),
        Method::Scalable => run_with(&Scalable, out, opts, observer),
    }
}

fn run_with<M: Matcher>(
    matcher: &M,
    out: &Path,
    opts: &MatchOptions,
    observer: &dyn Observer,
) -> Result<MatchSummary> {
    opts.settings.validate()?;
    let build = BuildFolder::open(out, opts.input.as_deref())?;
    let pairs = build.pairs(opts.only.as_ref(), opts.both_directions, opts.pairs_sample);
    let pool = runner::pool(opts.jobs)?;
    let cache = Cache::new(out);
    let source = crate::versions().source;
    let eigen_settings = EigenSettings::default();
    let matches = out.join(MATCHES_DIR);
    // Items class by class (the pair list's order), then dataset, then pair.
    let mut by_class: BTreeMap<&str, Vec<(usize, &Pair)>> = BTreeMap::new();
    for (position, p) in pairs.iter().enumerate() {
        by_class.entry(&p.class).or_default().push((position, p));
    }
    let mut classes = BTreeMap::new();
    let mut items = Vec::new();
    for (class, class_pairs) in &by_class {
        let mut names: Vec<&str> = class_pairs
            .iter()
            .flat_map(|(_, p)| [p.source.as_str(), p.target.as_str()])
            .collect();
        names.sort();
        names.dedup();
        for &dataset in &opts.datasets {
            let group = format!("{} {class}", dataset.name());
            classes.insert(
                group.clone(),
                ClassData::describe(&build, dataset, class, &names),
            );
            for &(position, pair) in class_pairs {
                items.push(Item {
                    position,
                    name: format!("{} {}", dataset.name(), pair.path()),
                    group: group.clone(),
                    data: PairItem {
                        group: group.clone(),
                        pair: pair.clone(),
                    },
                });
            }
        }
    }
    let datasets: Vec<&str> = opts.datasets.iter().map(|d| d.name()).collect();
    let stage = MatchStage {
        matcher,
        build: &build,
        matches: matches.clone(),
        records: Cache::new_at(&matches),
        cache: &cache,
        eigen: EigenCache {
            cache: &cache,
            settings: &eigen_settings,
            source: &source,
            compute: true,
        },
        settings: &opts.settings,
        source: &source,
        selection: format!(
            "{} {:?} {} {:?}",
            datasets.join(","),
            opts.only.as_ref().map(Regex::as_str),
            opts.both_directions,
            opts.pairs_sample
        ),
        classes,
    };
    let runner = Runner {
        out,
        pool: &pool,
        portion: opts.portion,
        observer,
    };
    let outcome = runner.run(&stage, items)?;
    Ok(MatchSummary {
        computed: outcome.computed,
        reused: outcome.reused,
        failures: outcome.failures,
    })
}
