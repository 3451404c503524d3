//! `taco bench`: scores every map of every method against the ground truth (paper §4.3,
//! the doc's §6), and writes Table 1 and Fig. 8.
//!
//! Maps: `OUT/matches/METHOD/DATASET/A/B.txt` of `taco match`, and external methods'
//! folders laid out as `DIR/DATASET/A/B.txt` (DATASET = `tosca` or `taco`; per vertex of A
//! the 0-based vertex of B, one per line). Distances: heat-method geodesics on the target's
//! surface (the original, or the clean remesh: a track's data, such as a noisy remesh,
//! indexes its vertices; intrinsic Delaunay, t = h_rms², [`HeatGeodesics`]), from a uniform random sample S_B of
//! K target vertices (fixed seed; all vertices when K = 0 or K ≥ n_B), computed once per
//! target and shared by every pair and method that ends there; a source vertex x is scored
//! when its true image G(x) is in S_B (an unbiased estimate of the all-vertex scores).
//! diam(B) = the largest distance over those fields and a 4-step double sweep from vertex 0.
//! Scores are cached per map in `OUT/cache/bench/` under a digest of the map, the ground
//! truth, the target mesh and the settings. A shard ([`Portion::Shard`]) scores the maps
//! into its targets (position `p % N == K` of the sorted target names); the merge reads
//! every score from the cache.

pub mod score;

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use anyhow::{bail, Context, Result};
use rand::SeedableRng;
use regex_lite::Regex;
use serde::{Deserialize, Serialize};

use crate::geodesics::{argmax, HeatGeodesics, BLOCK};
use crate::io::{sha256_hex, write_atomic};
use crate::progress::Observer;
use crate::runner::{self, Lookup, Runner, Stage};
use crate::shard::Portion;
use crate::store::cache::{key, Cache};
use crate::store::folder::{BuildFolder, Dataset, Pair, PairSample};
use crate::store::matches::{matched_methods, pair_rel, recorded_seconds, MATCHES_DIR};
use score::{scores, Scores};

/// Steps of the double sweep that estimates the diameter.
const SWEEPS: usize = 4;

#[derive(Clone, Debug)]
pub struct BenchOptions {
    pub jobs: usize,
    /// Target samples K per target shape (0: every vertex).
    pub eval_sample: usize,
    pub seed: u64,
    pub datasets: Vec<Dataset>,
    pub only: Option<Regex>,
    pub both_directions: bool,
    /// A deterministic subset of the pairs (all when `None`).
    pub pairs_sample: Option<PairSample>,
    /// Methods of `taco match` to score (empty: every folder in OUT/matches).
    pub methods: Vec<String>,
    /// (name, folder) of external methods.
    pub external: Vec<(String, PathBuf)>,
    pub input: Option<PathBuf>,
    /// Every target (default), one shard's targets (by position in the name-sorted list
    /// of the selected pairs' targets), or the merge of the shards' scores.
    pub portion: Portion,
}

impl Default for BenchOptions {
    fn default() -> Self {
        BenchOptions {
            jobs: 1,
            eval_sample: 4000,
            seed: 0,
            datasets: vec![
                Dataset::Tosca,
                Dataset::Taco,
                Dataset::Mixed,
                Dataset::Partial,
                Dataset::Points,
            ],
            only: None,
            both_directions: false,
            pairs_sample: None,
            methods: Vec::new(),
            external: Vec::new(),
            input: None,
            portion: Portion::All,
        }
    }
}

/// Where a bench run that writes the report records its options (inside `OUT/cache`), so
/// that `taco report` reads the same scores back.
pub const BENCH_RECORD: &str = "bench/options.json";

/// The options of the last reporting bench run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BenchRecord {
    pub eval_sample: usize,
    pub seed: u64,
    pub datasets: Vec<Dataset>,
    pub only: Option<String>,
    pub both_directions: bool,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pairs_sample: Option<PairSample>,
    pub methods: Vec<String>,
    pub external: Vec<(String, PathBuf)>,
}

impl BenchOptions {
    fn record(&self) -> BenchRecord {
        BenchRecord {
            eval_sample: self.eval_sample,
            seed: self.seed,
            datasets: self.datasets.clone(),
            only: self.only.as_ref().map(|r| r.as_str().to_string()),
            both_directions: self.both_directions,
            pairs_sample: self.pairs_sample,
            methods: self.methods.clone(),
            // Absolute, so that `taco report` finds them from any working folder.
            external: self
                .external
                .iter()
                .map(|(n, d)| {
                    (
                        n.clone(),
                        std::fs::canonicalize(d).unwrap_or_else(|_| d.clone()),
                    )
                })
                .collect(),
        }
    }

    /// Options that score nothing and read back the scores the run of `record` cached.
    pub fn cached(
        record: &BenchRecord,
        jobs: usize,
        input: Option<PathBuf>,
    ) -> Result<BenchOptions> {
        let only = match &record.only {
            Some(r) => Some(Regex::new(r).with_context(|| format!("the recorded --only {r}"))?),
            None => None,
        };
        Ok(BenchOptions {
            jobs,
            eval_sample: record.eval_sample,
            seed: record.seed,
            datasets: record.datasets.clone(),
            only,
            both_directions: record.both_directions,
            pairs_sample: record.pairs_sample,
            methods: record.methods.clone(),
            external: record.external.clone(),
            input,
            portion: Portion::Cached,
        })
    }
}

/// One row of `report/matching.csv`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairScore {
    pub method: String,
    pub dataset: Dataset,
    pub class: String,
    pub source: String,
    pub target: String,
    /// Errors over diam(B).
    pub diameter: Scores,
    /// Errors over √area(B).
    pub sqrt_area: Scores,
    pub n_source: usize,
    pub n_evaluated: usize,
    pub n_target: usize,
    pub diam: f64,
    pub sqrt_area_value: f64,
    /// The method's own seconds (from its record; external methods: none).
    pub seconds: Option<f64>,
}

/// What `bench` produced.
pub struct Bench {
    pub scores: Vec<PairScore>,
    pub failures: Vec<(String, String)>,
    pub eval_sample: usize,
    /// The pair subset scored (all pairs when `None`).
    pub pairs_sample: Option<PairSample>,
    /// (name, folder holding `DATASET/A/B.txt`) of every method scored, in option order.
    pub methods: Vec<(String, PathBuf)>,
}

/// Where a method's maps are.
struct MethodMaps {
    name: String,
    /// Holds `DATASET/A/B.txt`.
    dir: PathBuf,
    /// `taco match` records beside the maps.
    records: bool,
}

/// One map to score.
struct Item<'a> {
    method: &'a MethodMaps,
    /// The pair's dataset (MIXED's maps share TACO's targets).
    dataset: Dataset,
    pair: &'a Pair,
    map: Vec<u32>,
    truth: Arc<Vec<u32>>,
    key: String,
    /// Where its score is cached, relative to `OUT/cache`.
    cache_rel: String,
    seconds: Option<f64>,
}

/// The methods to score: `taco match`'s (selected, or every folder) and the external ones.
/// A selected method without maps in `OUT/matches` is an error naming the ones there.
fn methods(out: &Path, opts: &BenchOptions) -> Result<Vec<MethodMaps>> {
    let matches = out.join(MATCHES_DIR);
    let present = matched_methods(out)?;
    let unknown: Vec<&String> = opts
        .methods
        .iter()
        .filter(|m| !present.contains(m))
        .collect();
    if !unknown.is_empty() {
        let unknown: Vec<&str> = unknown.iter().map(|s| s.as_str()).collect();
        bail!(
            "--methods {}: no maps in {} (it holds: {}); run `taco match OUT --method M` first",
            unknown.join(", "),
            matches.display(),
            if present.is_empty() {
                "nothing".to_string()
            } else {
                present.join(", ")
            }
        );
    }
    let names = if opts.methods.is_empty() {
        present
    } else {
        opts.methods.clone()
    };
    let mut out_methods: Vec<MethodMaps> = names
        .into_iter()
        .map(|n| MethodMaps {
            dir: matches.join(&n),
            name: n,
            records: true,
        })
        .collect();
    for (n, d) in &opts.external {
        if !d.is_dir() {
            bail!("--external {n}={}: not a folder", d.display());
        }
        out_methods.push(MethodMaps {
            name: n.clone(),
            dir: d.clone(),
            records: false,
        });
    }
    if out_methods.is_empty() {
        bail!("no maps to score: run `taco match` first, or name a method's folder with --external NAME=DIR");
    }
    Ok(out_methods)
}

/// The target sample S_B (sorted) of a target with `n` vertices.
pub fn target_sample(n: usize, k: usize, seed: u64, target: &str, dataset: Dataset) -> Vec<u32> {
    if k == 0 || k >= n {
        return (0..n as u32).collect();
    }
    let digest = sha256_hex(format!("{seed} {} {target}", dataset.name()).as_bytes());
    let s = u64::from_str_radix(&digest[..16], 16).expect("hex digest");
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(s);
    let mut v: Vec<u32> = rand::seq::index::sample(&mut rng, n, k)
        .into_iter()
        .map(|i| i as u32)
        .collect();
    v.sort_unstable();
    v
}

/// The per-target work: fields from the sample, then the errors of every item.
fn score_target(
    build: &BuildFolder,
    side: Dataset,
    target: &str,
    items: &[&Item],
    opts: &BenchOptions,
) -> Result<Vec<(PairScore, VertexErrors)>> {
    let mesh = build.surface(side, target)?;
    let n = mesh.n_vertices();
    let sqrt_area = mesh.area().sqrt();
    let solver =
        HeatGeodesics::new(&mesh, 1.0).with_context(|| format!("geodesics on {target}"))?;
    let sample = target_sample(n, opts.eval_sample, opts.seed, target, side);
    let mut slot = vec![u32::MAX; n];
    for (i, &s) in sample.iter().enumerate() {
        slot[s as usize] = i as u32;
    }
    // Per item: (sample slot, source vertex) of every scored vertex, by slot.
    let scored: Vec<Vec<(u32, u32)>> = items
        .iter()
        .map(|it| {
            let mut v: Vec<(u32, u32)> = it
                .truth
                .iter()
                .enumerate()
                .filter(|(_, &g)| slot[g as usize] != u32::MAX)
                .map(|(x, &g)| (slot[g as usize], x as u32))
                .collect();
            v.sort_unstable();
            v
        })
        .collect();
    let mut raw: Vec<Vec<(u32, f64)>> = items.iter().map(|_| Vec::new()).collect();
    let mut cursor = vec![0usize; items.len()];
    let mut diam: f64 = 0.0;
    for (b, block) in sample.chunks(BLOCK).enumerate() {
        let fields = solver.distances(block)?;
        diam = fields.iter().copied().fold(diam, f64::max);
        let end = ((b + 1) * BLOCK) as u32;
        for (i, it) in items.iter().enumerate() {
            let list = &scored[i];
            while cursor[i] < list.len() && list[cursor[i]].0 < end {
                let (s, x) = list[cursor[i]];
                let col = (s as usize) - b * BLOCK;
                let d = fields[col * n + it.map[x as usize] as usize].max(0.0);
                raw[i].push((x, d));
                cursor[i] += 1;
            }
        }
    }
    let mut v = 0u32;
    for _ in 0..SWEEPS {
        let f = solver.distances(&[v])?;
        v = argmax(&f) as u32;
        diam = diam.max(f[v as usize]);
    }
    if diam.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        bail!("{target}: geodesic diameter {diam}");
    }
    Ok(items
        .iter()
        .zip(raw)
        .map(|(it, mut r)| {
            r.sort_by_key(|&(x, _)| x);
            let by_diam: Vec<f64> = r.iter().map(|&(_, d)| d / diam).collect();
            let by_area: Vec<f64> = r.iter().map(|&(_, d)| d / sqrt_area).collect();
            let errors = VertexErrors {
                vertices: r.iter().map(|&(x, _)| x).collect(),
                errors: by_diam.iter().map(|&e| e as f32).collect(),
            };
            let score = PairScore {
                method: it.method.name.clone(),
                dataset: it.dataset,
                class: it.pair.class.clone(),
                source: it.pair.source.clone(),
                target: it.pair.target.clone(),
                diameter: scores(&by_diam),
                sqrt_area: scores(&by_area),
                n_source: it.truth.len(),
                n_evaluated: r.len(),
                n_target: n,
                diam,
                sqrt_area_value: sqrt_area,
                seconds: it.seconds,
            };
            (score, errors)
        })
        .collect())
}

/// The error of every scored source vertex of one map (`x` with G(x) in the target
/// sample), over diam(B), as `taco bench` measured it: what the report draws on A.
#[derive(Clone, Debug, PartialEq)]
pub struct VertexErrors {
    /// 0-based source vertices, increasing.
    pub vertices: Vec<u32>,
    /// Their geodesic errors over diam(B).
    pub errors: Vec<f32>,
}

/// First line of a `.errors` file.
const ERRORS_MAGIC: &str = "taco-errors 1";

impl VertexErrors {
    /// The file: `taco-errors 1`, the score's cache key, each on a line, then per vertex a
    /// little-endian u32 vertex and f32 error.
    fn bytes(&self, key: &str) -> Vec<u8> {
        let mut b = format!("{ERRORS_MAGIC}\n{key}\n").into_bytes();
        for (&x, &e) in self.vertices.iter().zip(&self.errors) {
            b.extend(x.to_le_bytes());
            b.extend(e.to_le_bytes());
        }
        b
    }

    fn parse(bytes: &[u8]) -> Option<(String, VertexErrors)> {
        let text_end = bytes
            .iter()
            .enumerate()
            .filter(|(_, &c)| c == b'\n')
            .nth(1)?
            .0;
        let head = std::str::from_utf8(&bytes[..text_end]).ok()?;
        let (magic, key) = head.split_once('\n')?;
        let body = &bytes[text_end + 1..];
        if magic != ERRORS_MAGIC || body.len() % 8 != 0 {
            return None;
        }
        let (vertices, errors) = body
            .chunks_exact(8)
            .map(|c| {
                let x = u32::from_le_bytes(c[..4].try_into().expect("4 bytes"));
                let e = f32::from_le_bytes(c[4..].try_into().expect("4 bytes"));
                (x, e)
            })
            .unzip();
        Some((key.to_string(), VertexErrors { vertices, errors }))
    }
}

/// Where the errors of the score cached at `cache_rel` (`bench/…/B.json`) are.
fn errors_rel(cache_rel: &str) -> String {
    format!("{}.errors", cache_rel.trim_end_matches(".json"))
}

/// The cache key of a map's score: the map's bytes, the ground truth, the target mesh,
/// the target sample and taco's source.
fn score_key(
    map_bytes: &[u8],
    truth_sha: &str,
    target_sha: &str,
    sampling: &str,
    source: &str,
) -> String {
    key(&[
        "bench",
        &sha256_hex(map_bytes),
        truth_sha,
        target_sha,
        sampling,
        source,
    ])
}

/// The key recorded in a `.errors` file, when it is one (its first two lines only).
fn errors_key(path: &Path) -> Option<String> {
    use std::io::BufRead;
    let mut lines = std::io::BufReader::new(std::fs::File::open(path).ok()?).lines();
    let magic = lines.next()?.ok()?;
    (magic == ERRORS_MAGIC).then(|| lines.next()?.ok())?
}

/// The part of a score's cache key that the target sample contributes.
fn sampling(eval_sample: usize, seed: u64) -> String {
    format!("{eval_sample} {seed}")
}

/// The per-vertex errors that the last reporting `taco bench` cached, looked up by map:
/// what the report draws on A.
pub struct ScoredErrors<'a> {
    build: &'a BuildFolder,
    cache: Cache,
    /// The recorded run's target sample (none recorded: `None`, and no errors found).
    sampling: Option<String>,
    source: String,
    /// (dataset, `A/B`) → the pair's digests, computed once for all the methods' maps of
    /// the pair (`None`: unreadable).
    digests: Mutex<BTreeMap<(Dataset, String), Option<PairDigests>>>,
}

/// What a pair's scores depend on besides the map: sha256 of the ground truth and of the
/// target mesh.
#[derive(Clone)]
struct PairDigests {
    truth: String,
    target: String,
}

impl<'a> ScoredErrors<'a> {
    /// The errors of the build's last reporting bench run (none recorded: none found).
    pub fn new(build: &'a BuildFolder) -> ScoredErrors<'a> {
        let cache = Cache::new(&build.out);
        let record: Option<BenchRecord> = cache.value(BENCH_RECORD);
        ScoredErrors {
            build,
            sampling: record.map(|r| sampling(r.eval_sample, r.seed)),
            cache,
            source: crate::versions().source,
            digests: Mutex::new(BTreeMap::new()),
        }
    }

    fn pair_digests(&self, dataset: Dataset, pair: &Pair) -> Option<PairDigests> {
        let at = (dataset, pair.path());
        if let Some(d) = self.digests.lock().expect("digests").get(&at) {
            return d.clone();
        }
        let computed = (|| {
            let (_, truth) = self.build.ground_truth(dataset, pair).ok()?;
            let (_, target) = self
                .build
                .surface_file(dataset.target_side(), &pair.target)
                .ok()?;
            Some(PairDigests { truth, target })
        })();
        self.digests
            .lock()
            .expect("digests")
            .insert(at, computed.clone());
        computed
    }

    /// The errors cached for `method`'s map of `pair` in `dataset` whose bytes are
    /// `map_bytes` — only when they were measured on this very map, ground truth, target
    /// mesh and sample (their key is the one it would score under now); `None` otherwise.
    pub fn get(
        &self,
        method: &str,
        dataset: Dataset,
        pair: &Pair,
        map_bytes: &[u8],
    ) -> Option<VertexErrors> {
        let sampling = self.sampling.as_deref()?;
        let digests = self.pair_digests(dataset, pair)?;
        let expected = score_key(
            map_bytes,
            &digests.truth,
            &digests.target,
            sampling,
            &self.source,
        );
        let rel = format!("bench/{method}/{}", pair_rel(dataset, pair, "json"));
        let bytes = std::fs::read(self.cache.path(&errors_rel(&rel))).ok()?;
        let (key, errors) = VertexErrors::parse(&bytes)?;
        (key == expected).then_some(errors)
    }
}

/// The maps into one target mesh (of TOSCA or TACO; MIXED's maps end on TACO's): the unit
/// of the scoring stage.
struct TargetMaps<'a> {
    /// The dataset the target mesh belongs to.
    side: Dataset,
    target: &'a str,
    maps: Vec<Item<'a>>,
}

/// The scoring stage: items are the (dataset, target) of the selected pairs, all in one
/// group; a target's geodesic fields are shared by every map into it.
struct BenchStage<'a> {
    build: &'a BuildFolder,
    cache: &'a Cache,
    opts: &'a BenchOptions,
    settings: String,
}

impl BenchStage<'_> {
    /// The cached score of a map, when its per-vertex errors are cached beside it too.
    fn cached(&self, it: &Item) -> Option<PairScore> {
        if errors_key(&self.cache.path(&errors_rel(&it.cache_rel))).as_deref() != Some(&it.key) {
            return None;
        }
        let mut s = self.cache.get::<PairScore>(&it.cache_rel, &it.key)?;
        s.seconds = it.seconds;
        Some(s)
    }
}

impl<'a> Stage for BenchStage<'a> {
    type Data = TargetMaps<'a>;
    type Shared = ();
    type Output = Vec<PairScore>;

    fn name(&self) -> String {
        "bench".to_string()
    }

    fn settings(&self) -> String {
        self.settings.clone()
    }

    fn lookup(&self, item: &runner::Item<TargetMaps>) -> Result<Lookup<Vec<PairScore>>> {
        let (mut found, mut lacking) = (Vec::new(), Vec::new());
        for it in &item.data.maps {
            match self.cached(it) {
                Some(s) => found.push(s),
                None if it.dataset == item.data.side => {
                    lacking.push(format!("{} {}", it.method.name, it.pair.path()))
                }
                None => lacking.push(format!(
                    "{} {} {}",
                    it.method.name,
                    it.dataset.name(),
                    it.pair.path()
                )),
            }
        }
        Ok(if lacking.is_empty() {
            Lookup::Found(found)
        } else {
            Lookup::Missing {
                partial: Some(found),
                lacking: format!("{} not scored:", lacking.join(", ")),
            }
        })
    }

    fn prepare(&self, _: &str, _: &[&runner::Item<TargetMaps>]) -> Result<()> {
        Ok(())
    }

    fn compute(&self, _: &(), item: &runner::Item<TargetMaps>) -> Result<Vec<PairScore>> {
        let t = &item.data;
        let mut found = Vec::new();
        let mut missing: Vec<&Item> = Vec::new();
        for it in &t.maps {
            match self.cached(it) {
                Some(s) => found.push(s),
                None => missing.push(it),
            }
        }
        let scored = score_target(self.build, t.side, t.target, &missing, self.opts)?;
        for ((s, errors), it) in scored.iter().zip(&missing) {
            write_atomic(
                &self.cache.path(&errors_rel(&it.cache_rel)),
                &errors.bytes(&it.key),
            )?;
            self.cache.put(&it.cache_rel, &it.key, s)?;
        }
        found.extend(scored.into_iter().map(|(s, _)| s));
        Ok(found)
    }
}

/// Scores every map of the selected pairs; progress goes to `observer` (stage `bench`,
/// one item per target shape and dataset).
pub fn bench(out: &Path, opts: &BenchOptions, observer: &dyn Observer) -> Result<Bench> {
    let build = BuildFolder::open(out, opts.input.as_deref())?;
    let pairs = build.pairs(opts.only.as_ref(), opts.both_directions, opts.pairs_sample);
    let mut failures = Vec::new();
    // A report from the cache leaves out an external method whose folder has gone since
    // it was scored, naming it; a run that scores refuses it (in `methods`).
    let mut opts = opts.clone();
    if matches!(opts.portion, Portion::Cached) {
        opts.external.retain(|(name, dir)| {
            let present = dir.is_dir();
            if !present {
                failures.push((
                    name.clone(),
                    format!(
                        "external maps {}: no longer a folder (moved or deleted); left out of \
                         the report, score them again with `taco bench OUT --external {name}=DIR`",
                        dir.display()
                    ),
                ));
            }
            present
        });
    }
    let opts = &opts;
    let methods = methods(out, opts).map_err(|e| match failures.first() {
        Some((name, why)) => e.context(format!("{name}: {why}")),
        None => e,
    })?;
    let cache = Cache::new(out);
    let source = crate::versions().source;
    let pool = runner::pool(opts.jobs)?;
    // The shard unit: a target shape (both datasets), by position in the sorted targets.
    let target_names: BTreeSet<&str> = pairs.iter().map(|p| p.target.as_str()).collect();
    let position: BTreeMap<&str, usize> = target_names
        .iter()
        .enumerate()
        .map(|(i, &t)| (t, i))
        .collect();
    let sampling = sampling(opts.eval_sample, opts.seed);
    let selection = format!(
        "{:?} {} {:?}",
        opts.only.as_ref().map(Regex::as_str),
        opts.both_directions,
        opts.pairs_sample
    );
    // (dataset, target) → the maps into it.
    let mut targets: BTreeMap<(Dataset, &str), Vec<Item>> = BTreeMap::new();
    for &dataset in &opts.datasets {
        for pair in &pairs {
            let rel = pair_rel(dataset, pair, "txt");
            if !methods.iter().any(|m| m.dir.join(&rel).exists()) {
                continue; // no method matched this pair
            }
            let name = format!("{} {}", dataset.name(), pair.path());
            let truth = match build.ground_truth(dataset, pair) {
                Ok(t) => t,
                Err(e) => {
                    failures.push((name, format!("{e:#}")));
                    continue;
                }
            };
            // POINTS' maps and truth name points of B's cloud: scored at their nearest
            // remesh vertices, on B̂ with TACO's sample and fields.
            let side = dataset.surface_side();
            let target = build.surface_file(side, &pair.target).and_then(|(_, sha)| {
                let n_b = build.vertices(dataset.target_side(), &pair.target)?;
                let to_remesh = (dataset == Dataset::Points)
                    .then(|| build.to_remesh(dataset, &pair.target))
                    .transpose()?;
                Ok((sha, n_b, to_remesh))
            });
            let (target_sha, n_b, to_remesh) = match target {
                Ok(t) => t,
                Err(e) => {
                    failures.push((name, format!("{e:#}")));
                    continue;
                }
            };
            let on_surface = |map: Vec<u32>| match &to_remesh {
                Some(to) => map.iter().map(|&j| to[j as usize]).collect(),
                None => map,
            };
            let (truth, truth_sha) = (Arc::new(on_surface(truth.0)), truth.1);
            for m in &methods {
                let path = m.dir.join(&rel);
                let read = match std::fs::read(&path) {
                    Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                        continue; // this method did not match this pair
                    }
                    read => read.map_err(anyhow::Error::from).and_then(|bytes| {
                        let map = crate::maps::from_text(&bytes, truth.len(), n_b)?;
                        Ok((bytes, on_surface(map)))
                    }),
                };
                let (bytes, map) = match read {
                    Ok(m) => m,
                    Err(e) => {
                        let item = format!("{} {name}", m.name);
                        failures.push((item, format!("{}: {e:#}", path.display())));
                        continue;
                    }
                };
                let seconds = m
                    .records
                    .then(|| recorded_seconds(&m.dir, dataset, pair))
                    .flatten();
                let k = score_key(&bytes, &truth_sha, &target_sha, &sampling, &source);
                targets
                    .entry((side, pair.target.as_str()))
                    .or_default()
                    .push(Item {
                        method: m,
                        dataset,
                        pair,
                        map,
                        truth: Arc::clone(&truth),
                        cache_rel: format!("bench/{}/{}", m.name, pair_rel(dataset, pair, "json")),
                        key: k,
                        seconds,
                    });
            }
        }
    }
    let items: Vec<runner::Item<TargetMaps>> = targets
        .into_iter()
        .map(|((side, target), maps)| runner::Item {
            position: position[target],
            name: format!("{} {target}", side.name()),
            group: String::new(),
            data: TargetMaps { side, target, maps },
        })
        .collect();
    let stage = BenchStage {
        build: &build,
        cache: &cache,
        opts,
        settings: key(&["bench", &sampling, &selection, &source]),
    };
    let runner = Runner {
        out,
        pool: &pool,
        portion: opts.portion,
        observer,
    };
    let outcome = runner.run(&stage, items)?;
    failures.extend(outcome.failures);
    let mut all: Vec<PairScore> = outcome.done.into_iter().flat_map(|(_, s)| s).collect();
    all.sort_by(|a, b| {
        (&a.method, a.dataset, &a.class, &a.source, &a.target)
            .cmp(&(&b.method, b.dataset, &b.class, &b.source, &b.target))
    });
    failures.sort();
    if matches!(opts.portion, Portion::All | Portion::Merge) {
        cache.put(BENCH_RECORD, "options", &opts.record())?;
    }
    Ok(Bench {
        scores: all,
        failures,
        eval_sample: opts.eval_sample,
        pairs_sample: opts.pairs_sample,
        methods: methods
            .iter()
            .map(|m| (m.name.clone(), m.dir.clone()))
            .collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vertex_errors_read_back_with_their_key() {
        let e = VertexErrors {
            vertices: vec![0, 7, 4_000_000],
            errors: vec![0.0, 0.125, 1e-7],
        };
        let bytes = e.bytes("k1");
        assert_eq!(VertexErrors::parse(&bytes), Some(("k1".to_string(), e)));
        assert_eq!(
            VertexErrors::parse(&bytes[..bytes.len() - 1]),
            None,
            "a torn record"
        );
        assert_eq!(VertexErrors::parse(b"other\nk\n"), None);
    }
}
