//! Nearest neighbours: in 3-D through FLANN's single kd-tree (the paper's matching step,
//! [`KdTree`]); in any dimension for the spectral conversions of functional maps
//! ([`NdIndex`]: FLANN's kd-tree, a blocked scan, or the authors' randomized trees).
//!
//! Exact searches return, for each query, the 0-based index of the closest data point.
//! Ties (several data points at the same distance) resolve to the lowest index, so results
//! never depend on the tree layout or on the number of threads.

use anyhow::{bail, Context, Result};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::ffi::flann as ffi;

/// Queries are answered in chunks of this many points, in parallel.
const CHUNK: usize = 4096;

/// A kd-tree over a fixed point set.
pub struct KdTree {
    inner: cxx::UniquePtr<ffi::KdTree>,
}

/// Nearest data point of every query.
#[derive(Clone, Debug, PartialEq)]
pub struct Nearest {
    pub index: Vec<u32>,
    pub sq_dist: Vec<f64>,
}

impl KdTree {
    pub fn new(points: &[[f64; 3]]) -> Result<KdTree> {
        let inner = ffi::kd_tree_new(points.as_flattened()).context("FLANN kd-tree")?;
        Ok(KdTree { inner })
    }

    pub fn nearest(&self, queries: &[[f64; 3]]) -> Result<Nearest> {
        let tree: &ffi::KdTree = &self.inner;
        let parts: Vec<ffi::NearestOut> = queries
            .par_chunks(CHUNK)
            .map(|c| ffi::kd_tree_nearest(tree, c.as_flattened()))
            .collect::<Result<_, _>>()
            .context("FLANN search")?;
        let mut out = Nearest {
            index: Vec::with_capacity(queries.len()),
            sq_dist: Vec::with_capacity(queries.len()),
        };
        for p in parts {
            out.index.extend_from_slice(&p.index);
            out.sq_dist.extend_from_slice(&p.sq_dist);
        }
        Ok(out)
    }

    /// The `k` nearest data points of every query, packed `k` per query (query i's are
    /// `[k i, k i + k)`), nearest first and equal distances in ascending index;
    /// `1 ≤ k ≤` the number of data points. Which of several points tied at the k-th
    /// distance is kept depends on the data only, never on threads.
    pub fn k_nearest(&self, queries: &[[f64; 3]], k: usize) -> Result<Vec<u32>> {
        let tree: &ffi::KdTree = &self.inner;
        let parts: Vec<Vec<u32>> = queries
            .par_chunks(CHUNK)
            .map(|c| ffi::kd_tree_k_nearest(tree, c.as_flattened(), k))
            .collect::<Result<_, _>>()
            .context("FLANN k-nearest search")?;
        Ok(parts.concat())
    }
}

/// Nearest-neighbour map from `queries` to `data`: for each query, the index of its nearest
/// data point.
pub fn nearest_map(data: &[[f64; 3]], queries: &[[f64; 3]]) -> Result<Vec<u32>> {
    Ok(KdTree::new(data)?.nearest(queries)?.index)
}

/// How nearest neighbours are searched in high dimension (spectral embeddings).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum NnSearch {
    /// The true nearest point, ties to the lowest index: FLANN's single kd-tree where it
    /// prunes, a blocked scan where it would visit most points (chosen per query set from
    /// a probe of 64 queries); both give the same answers.
    Exact,
    /// The true nearest point by FLANN's single kd-tree (unlimited checks) alone.
    Kdtree,
    /// The true nearest point by a blocked scan alone (distances through single-precision
    /// GEMM, every point its rounding could misorder rechecked exactly in f64).
    Scan,
    /// The authors' MATLAB setting: 4 randomized kd-trees, 32 checks, trees seeded.
    Approx,
}

/// Queries of a FLANN search call, and of one scan block.
const TREE_CHUNK: usize = 256;
const SCAN_QUERIES: usize = 512;
/// Points per group of the scan's packed layout (two 8-lane AVX registers of f32).
const LANES: usize = 16;
/// Queries per register tile of the scan: a tile against a group is TILE × LANES sums.
const TILE: usize = 6;
/// Coordinates the scan sums before it checks whether a whole tile × group is too far to
/// matter (in higher dimensions only): a partial squared distance over the first
/// coordinates bounds the whole one from below.
const PRUNE_COORDS: usize = 20;
/// Bytes of packed points the scan keeps in cache (L2) while every query tile of a block
/// passes over them.
const SCAN_CACHE_BYTES: usize = 128 * 1024;

/// One coordinate of a group of [`LANES`] points: one cache line, aligned so that no
/// vector load straddles two.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
struct Lanes([f32; LANES]);
/// Queries of scaled norm above this are scanned in f64 (their f32 tie band would not
/// fit in f32); spectral embeddings never come close.
const SCAN_MAX_NORM: f64 = 1e12;
/// Queries of the probe that chooses the engine of `NnSearch::Exact`.
const PROBE: usize = 64;
/// Costs in nanoseconds, fitted on the project's 2-core AMD EPYC (Zen 3, AVX2) over the
/// ZoomOut steps of wolf and centaur (dimensions 20 to 100): FLANN's tree spends ~40 ns per
/// distance it evaluates plus ~0.2 ns per coordinate; the single-precision scan (AVX2
/// kernel) ~0.024 ns per coordinate of every (query, point) pair plus ~0.38 ns per pair
/// for its tie checks, packing and rechecks. The choice changes the time only, never the
/// answers.
const TREE_NS_PER_EVALUATION: f64 = 40.0;
const TREE_NS_PER_COORD: f64 = 0.2;
const SCAN_NS_PER_COORD: f64 = 0.024;
const SCAN_NS_PER_PAIR: f64 = 0.38;
/// Share of the coordinates past [`PRUNE_COORDS`] a hinted scan still sums (ZoomOut on
/// centaur: most tiles are skipped after the head; an estimate for the engine choice).
const HINTED_SHARE_SUMMED: f64 = 0.25;
/// Squared distances closer than this fraction of (‖q‖ + max ‖x‖)² are near-ties,
/// resolved by recomputing them exactly; rounding errors of either engine are ~1e-14.
const NEAR_TIE: f64 = 1e-9;

/// Nearest neighbours among `n` points of dimension `dim` (rows of a spectral embedding).
///
/// Exact searches return, for every query, the point of least squared distance
/// `Σ_i (q_i − x_i)²` summed in coordinate order, ties to the lowest index: the same answer
/// from the kd-tree and from the scan, with any number of threads.
pub struct NdIndex {
    search: NnSearch,
    dim: usize,
    /// Packed row-major points (empty for `Approx`).
    rows: Vec<f64>,
    /// ‖x‖² per point.
    sq_norms: Vec<f64>,
    /// max ‖x‖.
    radius: f64,
    /// The power of two that brings `radius` into (½, 1] (1 for a zero radius), applied
    /// to the single-precision copies of the scan.
    scale: f64,
    /// `rows` × `scale` in f32, in groups of [`LANES`] points, coordinate-major within a
    /// group (`packed[g·dim + c].0[l]` = coordinate c of point g·LANES + l), the last group
    /// padded with zeros (empty for `Kdtree` and `Approx`).
    packed: Vec<Lanes>,
    /// ‖x‖² × scale² in f32 per point, padded with +∞ to whole groups (empty for `Kdtree`
    /// and `Approx`).
    packed_sq_norms: Vec<f32>,
    /// The same over the first [`PRUNE_COORDS`] coordinates (empty unless the scan prunes:
    /// `dim` > [`PRUNE_COORDS`]).
    packed_head_sq_norms: Vec<f32>,
    /// FLANN's index (none for `Scan`).
    flann: Option<cxx::UniquePtr<ffi::NdIndex>>,
}

impl NdIndex {
    /// `rows`: packed row-major points, `rows.len() = n·dim`, n ≥ 1. `seed` seeds the
    /// randomized trees of `NnSearch::Approx` (ignored otherwise).
    pub fn new(rows: &[f64], dim: usize, search: NnSearch, seed: u32) -> Result<NdIndex> {
        if dim == 0 || rows.is_empty() || rows.len() % dim != 0 {
            bail!(
                "nearest-neighbour index over {} numbers in dimension {dim}: not a positive number of points",
                rows.len()
            );
        }
        let flann = match search {
            NnSearch::Scan => None,
            NnSearch::Exact | NnSearch::Kdtree => Some(0),
            NnSearch::Approx => Some(1),
        }
        .map(|kind| ffi::nd_index_new(rows, dim, kind, seed).context("FLANN index"))
        .transpose()?;
        let (rows, sq_norms) = if search == NnSearch::Approx {
            (Vec::new(), Vec::new())
        } else {
            let sq_norms = rows
                .chunks_exact(dim)
                .map(|x| x.iter().map(|v| v * v).sum())
                .collect();
            (rows.to_vec(), sq_norms)
        };
        let radius = sq_norms.iter().fold(0.0f64, |m, &v| m.max(v)).sqrt();
        let mut scale = if radius > 0.0 && radius.is_finite() {
            2f64.powi(-(radius.log2().ceil() as i32))
        } else {
            1.0
        };
        if radius * scale > 1.0 {
            scale /= 2.0;
        }
        let scans = matches!(search, NnSearch::Exact | NnSearch::Scan);
        let (packed, packed_sq_norms) = if scans {
            pack_points(&rows, &sq_norms, dim, scale)
        } else {
            (Vec::new(), Vec::new())
        };
        let packed_head_sq_norms = if scans && dim > PRUNE_COORDS {
            let head: Vec<f64> = rows
                .chunks_exact(dim)
                .map(|x| x[..PRUNE_COORDS].iter().map(|v| v * v).sum())
                .collect();
            scaled_sq_norms(&head, scale, packed_sq_norms.len())
        } else {
            Vec::new()
        };
        Ok(NdIndex {
            search,
            dim,
            rows,
            sq_norms,
            radius,
            scale,
            packed,
            packed_sq_norms,
            packed_head_sq_norms,
            flann,
        })
    }

    /// The 0-based index of the nearest data point of every query row (packed row-major,
    /// same dimension), in parallel over blocks of queries.
    pub fn nearest(&self, queries: &[f64]) -> Result<Vec<u32>> {
        self.nearest_hinted(queries, None)
    }

    /// [`Self::nearest`] given a guess per query (`hints[i]`: a 0-based point, e.g. the
    /// previous map of an iteration): the scan starts from the guess's distance as its
    /// bound, which lets it skip far points early. The answers do not depend on the hints.
    pub fn nearest_hinted(&self, queries: &[f64], hints: Option<&[u32]>) -> Result<Vec<u32>> {
        if queries.len() % self.dim != 0 {
            bail!(
                "{} query numbers are not whole points of dimension {}",
                queries.len(),
                self.dim
            );
        }
        if let Some(h) = hints {
            if h.len() * self.dim != queries.len() {
                bail!("{} hints for {} queries", h.len(), queries.len() / self.dim);
            }
            // Only the scan reads them (`Approx` keeps no points to check against).
            let n = self.sq_norms.len();
            if let Some(&j) = h.iter().find(|&&j| n > 0 && j as usize >= n) {
                bail!("hint {j} beyond the {n} points");
            }
        }
        let started = std::time::Instant::now();
        let engine = self.engine(queries, hints.is_some())?;
        let answers = self.answer(engine, queries, hints)?;
        tracing::trace!(
            ?engine,
            queries = answers.len(),
            dim = self.dim,
            seconds = started.elapsed().as_secs_f64(),
            "nearest neighbours"
        );
        Ok(answers)
    }

    fn answer(&self, engine: NnSearch, queries: &[f64], hints: Option<&[u32]>) -> Result<Vec<u32>> {
        match engine {
            NnSearch::Approx => Ok(self
                .flann_search(queries)?
                .into_iter()
                .flat_map(|r| r.first)
                .collect()),
            NnSearch::Scan => Ok(queries
                .par_chunks(self.dim * SCAN_QUERIES)
                .enumerate()
                .flat_map_iter(|(b, block)| {
                    self.scan(
                        block,
                        hints.map(|h| &h[b * SCAN_QUERIES..][..block.len() / self.dim]),
                    )
                })
                .collect()),
            _ => {
                let parts = self.flann_search(queries)?;
                Ok(parts
                    .par_iter()
                    .zip(queries.par_chunks(self.dim * TREE_CHUNK))
                    .flat_map_iter(|(r, block)| {
                        (0..r.first.len()).map(move |i| {
                            self.resolve_tree(&block[i * self.dim..][..self.dim], r, i)
                        })
                    })
                    .collect())
            }
        }
    }

    /// The engine that answers `queries`: `Kdtree` or `Scan` for `Exact` (the cheaper by
    /// the tree's distance evaluations on a probe of evenly spaced queries, and for the
    /// scan by its dimension: with hints it sums about [`PRUNE_COORDS`] and
    /// [`HINTED_SHARE_SUMMED`] of the rest), otherwise the index's own kind.
    pub fn engine(&self, queries: &[f64], hinted: bool) -> Result<NnSearch> {
        if self.search != NnSearch::Exact {
            return Ok(self.search);
        }
        let n_queries = queries.len() / self.dim;
        if n_queries == 0 {
            return Ok(NnSearch::Kdtree);
        }
        let probes = n_queries.min(PROBE);
        let probe: Vec<f64> = (0..probes)
            .flat_map(|i| &queries[(i * n_queries / probes) * self.dim..][..self.dim])
            .copied()
            .collect();
        let evaluations = self
            .flann_index()
            .and_then(|f| Ok(ffi::nd_index_nearest(f, &probe)?))?
            .evaluations;
        let dim = self.dim as f64;
        let tree =
            evaluations as f64 / probes as f64 * (TREE_NS_PER_EVALUATION + dim * TREE_NS_PER_COORD);
        let summed = if hinted && self.dim > PRUNE_COORDS {
            PRUNE_COORDS as f64 + HINTED_SHARE_SUMMED * (dim - PRUNE_COORDS as f64)
        } else {
            dim
        };
        let scan = self.sq_norms.len() as f64 * (summed * SCAN_NS_PER_COORD + SCAN_NS_PER_PAIR);
        Ok(if tree > scan {
            NnSearch::Scan
        } else {
            NnSearch::Kdtree
        })
    }

    fn flann_index(&self) -> Result<&ffi::NdIndex> {
        self.flann
            .as_deref()
            .context("this index has no FLANN tree")
    }

    fn flann_search(&self, queries: &[f64]) -> Result<Vec<ffi::NdNearestOut>> {
        let index = self.flann_index()?;
        queries
            .par_chunks(self.dim * TREE_CHUNK)
            .map(|c| ffi::nd_index_nearest(index, c))
            .collect::<Result<_, _>>()
            .context("FLANN search")
    }

    /// Squared-distance gap under which two points count as tied for query `q`.
    fn near_tie(&self, q_sq: f64) -> f64 {
        NEAR_TIE * (q_sq.sqrt() + self.radius).powi(2)
    }

    /// The exact answer from the tree's two nearest points of query `i` of `r`: the first
    /// unless the second is a near-tie, then the least exact distance over all points.
    fn resolve_tree(&self, q: &[f64], r: &ffi::NdNearestOut, i: usize) -> u32 {
        if r.second[i] == r.first[i]
            || r.second_sq_dist[i] - r.first_sq_dist[i]
                > self.near_tie(q.iter().map(|v| v * v).sum())
        {
            return r.first[i];
        }
        self.least_exact(q, 0..self.sq_norms.len() as u32)
    }

    /// The candidate of least exact squared distance to `q`, ties to the lowest index
    /// (`candidates` in increasing order).
    fn least_exact(&self, q: &[f64], candidates: impl Iterator<Item = u32>) -> u32 {
        let mut best = (f64::INFINITY, u32::MAX);
        for j in candidates {
            let d = sq_dist(q, &self.rows[j as usize * self.dim..][..self.dim]);
            if d < best.0 {
                best = (d, j);
            }
        }
        best.1
    }

    /// Nearest points of a block of queries by scanning every point in single precision:
    /// s_j = ‖x_j‖² − 2 q·x_j (the squared distance less ‖q‖², which does not change the
    /// order) on copies scaled by [`Self::scale`], a tile of [`TILE`] queries against a
    /// group of [`LANES`] points at a time in registers, every point within
    /// [`Self::scan_tie`] of the running minimum kept, then the kept points rechecked
    /// exactly in f64. A query whose scaled norm f32 cannot hold is scanned in f64. With
    /// `hints` (one point per query) the minimum starts at the hint's value.
    fn scan(&self, block: &[f64], hints: Option<&[u32]>) -> Vec<u32> {
        let dim = self.dim;
        let (queries, q_norm) = self.block_queries(block);
        let tiled = self.tiled(block);
        let mut state = self.scan_state(&queries, &q_norm, tiled.len() / dim * TILE, hints);
        let points = self.points();
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the CPU has AVX2 and FMA (checked just above).
            unsafe { scan_fma(&points, &tiled, &mut state) };
        } else {
            scan_portable(&points, &tiled, &mut state);
        }
        #[cfg(not(target_arch = "x86_64"))]
        scan_portable(&points, &tiled, &mut state);
        let all = 0..self.sq_norms.len() as u32;
        queries
            .iter()
            .zip(&state.candidates)
            .zip(&q_norm)
            .map(|((q, c), &a)| {
                if a <= SCAN_MAX_NORM {
                    self.least_exact(q, c.iter().map(|&(j, _)| j))
                } else {
                    self.least_exact(q, all.clone())
                }
            })
            .collect()
    }

    /// The queries of a scan block (rows of `block`) and their norms × scale.
    fn block_queries<'q>(&self, block: &'q [f64]) -> (Vec<&'q [f64]>, Vec<f64>) {
        let queries: Vec<&[f64]> = block.chunks_exact(self.dim).collect();
        let norms = queries
            .iter()
            .map(|q| q.iter().map(|v| v * v).sum::<f64>().sqrt() * self.scale)
            .collect();
        (queries, norms)
    }

    /// The starting state of a scan block's `slots` queries (`queries` and their scaled
    /// norms `q_norm` first, the rest the tile's padding).
    fn scan_state(
        &self,
        queries: &[&[f64]],
        q_norm: &[f64],
        slots: usize,
        hints: Option<&[u32]>,
    ) -> ScanState {
        let dim = self.dim;
        let scaled_sq = self.scale * self.scale;
        ScanState {
            best: (0..slots)
                .map(|i| match (hints, queries.get(i)) {
                    (Some(h), Some(q)) => {
                        let j = h[i] as usize;
                        let x = &self.rows[j * dim..][..dim];
                        let s = self.sq_norms[j]
                            - 2.0 * q.iter().zip(x).map(|(a, b)| a * b).sum::<f64>();
                        round_up(s * scaled_sq)
                    }
                    _ => f32::INFINITY,
                })
                .collect(),
            tie: (0..slots)
                .map(|i| q_norm.get(i).map_or(0.0, |&a| self.scan_tie(a) as f32))
                .collect(),
            tail: (0..slots)
                .map(|i| match queries.get(i) {
                    Some(q) if !self.packed_head_sq_norms.is_empty() => {
                        round_up(q[PRUNE_COORDS..].iter().map(|v| v * v).sum::<f64>() * scaled_sq)
                    }
                    _ => 0.0,
                })
                .collect(),
            candidates: vec![Vec::new(); slots],
        }
    }

    /// The queries of a scan block as its kernel reads them: −2 q × scale per tile of
    /// [`TILE`] queries, coordinate-major (`tiled[t·dim + c][r]` = coordinate c of query
    /// t·TILE + r), rows past the block 0.
    fn tiled(&self, block: &[f64]) -> Vec<[f32; TILE]> {
        let dim = self.dim;
        let tiles = (block.len() / dim).div_ceil(TILE);
        let mut tiled = vec![[0.0f32; TILE]; tiles * dim];
        for (i, q) in block.chunks_exact(dim).enumerate() {
            let tile = &mut tiled[i / TILE * dim..][..dim];
            for (coord, &v) in tile.iter_mut().zip(q) {
                coord[i % TILE] = (-2.0 * v * self.scale) as f32;
            }
        }
        tiled
    }

    fn points(&self) -> Packed<'_> {
        Packed {
            dim: self.dim,
            n: self.sq_norms.len(),
            coords: &self.packed,
            sq_norms: &self.packed_sq_norms,
            head_sq_norms: &self.packed_head_sq_norms,
        }
    }

    /// Bound on how far two single-precision scan values s̃ may be in the wrong order, for a
    /// query of scaled norm `a` (points of scaled norm ≤ 1): each s̃_j is within
    /// E = (γ_{dim+1}(1 + u)² + 3u)(a + 1)² of its exact value (rounding of the copies and of
    /// ‖x_j‖² to f32, u = 2⁻²⁴ each, and the SGEMM's dim + 1 term accumulation, γ_n =
    /// n u / (1 − n u)), so a point is kept within 2E of the running minimum, doubled for
    /// margin, plus the f64 near-tie band.
    fn scan_tie(&self, a: f64) -> f64 {
        let u = f32::EPSILON as f64 / 2.0;
        let n = (self.dim + 1) as f64;
        let gamma = n * u / (1.0 - n * u);
        let e = (gamma * (1.0 + u).powi(2) + 3.0 * u) * (a + 1.0).powi(2);
        4.0 * e + NEAR_TIE * (a + 1.0).powi(2)
    }
}

/// Squared Euclidean distance, summed in coordinate order.
fn sq_dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// The scan's points in groups of [`LANES`] (see [`NdIndex::packed`]).
struct Packed<'a> {
    dim: usize,
    /// Points (the last group's padding excluded).
    n: usize,
    coords: &'a [Lanes],
    sq_norms: &'a [f32],
    /// Over the first [`PRUNE_COORDS`] coordinates; empty: no pruning.
    head_sq_norms: &'a [f32],
}

/// Per query of a scan block: the least scan value so far (or a bound from a hint), its
/// tie band, ‖q‖² beyond the first [`PRUNE_COORDS`] coordinates (× scale², rounded up; 0
/// without pruning), and the points within the band of the minimum (index, value), in
/// increasing index order.
struct ScanState {
    best: Vec<f32>,
    tie: Vec<f32>,
    tail: Vec<f32>,
    candidates: Vec<Vec<(u32, f32)>>,
}

/// The least f32 not below `v`.
fn round_up(v: f64) -> f32 {
    let r = v as f32;
    if (r as f64) < v {
        r + r.abs() * f32::EPSILON + f32::MIN_POSITIVE
    } else {
        r
    }
}

/// `sq_norms` × scale² in f32, padded with +∞ to `len`.
fn scaled_sq_norms(sq_norms: &[f64], scale: f64, len: usize) -> Vec<f32> {
    let mut scaled: Vec<f32> = sq_norms
        .iter()
        .map(|&v| (v * scale * scale) as f32)
        .collect();
    scaled.resize(len, f32::INFINITY);
    scaled
}

/// The packed layout of [`NdIndex::packed`] from row-major `rows` and their ‖x‖².
fn pack_points(rows: &[f64], sq_norms: &[f64], dim: usize, scale: f64) -> (Vec<Lanes>, Vec<f32>) {
    let groups = sq_norms.len().div_ceil(LANES);
    let mut packed = vec![Lanes([0.0; LANES]); groups * dim];
    for (j, x) in rows.chunks_exact(dim).enumerate() {
        let group = &mut packed[j / LANES * dim..][..dim];
        for (lanes, &v) in group.iter_mut().zip(x) {
            lanes.0[j % LANES] = (v * scale) as f32;
        }
    }
    (packed, scaled_sq_norms(sq_norms, scale, groups * LANES))
}

/// [`scan_tiles`] compiled for AVX2 with fused multiply-adds.
///
/// # Safety
/// The CPU must support AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn scan_fma(points: &Packed, tiled: &[[f32; TILE]], state: &mut ScanState) {
    scan_tiles::<true>(points, tiled, state);
}

/// [`scan_tiles`] for any CPU.
fn scan_portable(points: &Packed, tiled: &[[f32; TILE]], state: &mut ScanState) {
    scan_tiles::<false>(points, tiled, state);
}

/// Every query tile of `tiled` against every point group, a cache block of groups at a
/// time, updating `state`. With `FUSED` the sums use fused multiply-adds; the error bound
/// of [`NdIndex::scan_tie`] holds either way.
///
/// Pruning (where `points.head_sq_norms` is given): after the first [`PRUNE_COORDS`]
/// coordinates the partial value p = ‖x_head‖² − 2 q_head·x_head satisfies s ≥ p − ‖q_tail‖²,
/// so a tile × group whose every p exceeds its query's best + tie + ‖q_tail‖² holds no
/// point the full scan would keep as a possible answer, and is skipped. A value is the
/// head's sum plus the rest's, + ‖x‖²: dim + 1 terms in some order, within the bound.
#[inline(always)]
fn scan_tiles<const FUSED: bool>(points: &Packed, tiled: &[[f32; TILE]], state: &mut ScanState) {
    let dim = points.dim;
    let groups = points.sq_norms.len() / LANES;
    let per_block = (SCAN_CACHE_BYTES / (dim * size_of::<Lanes>())).max(1);
    let head = if points.head_sq_norms.is_empty() {
        0
    } else {
        PRUNE_COORDS
    };
    for first in (0..groups).step_by(per_block) {
        for (t, tile) in tiled.chunks_exact(dim).enumerate() {
            for g in first..(first + per_block).min(groups) {
                let group = &points.coords[g * dim..][..dim];
                let mut sums = [[0.0f32; LANES]; TILE];
                if head > 0 {
                    sums = products::<FUSED>(&tile[..head], &group[..head]);
                    let head_sq = &points.head_sq_norms[g * LANES..][..LANES];
                    let far = sums.iter().enumerate().all(|(r, row)| {
                        let i = t * TILE + r;
                        let limit = state.best[i] + state.tie[i] + state.tail[i];
                        row.iter()
                            .zip(head_sq)
                            .fold(true, |far, (&p, &h)| far & (p + h > limit))
                    });
                    if far {
                        continue;
                    }
                }
                let rest = products::<FUSED>(&tile[head..], &group[head..]);
                for (row, rest) in sums.iter_mut().zip(&rest) {
                    for (s, &r) in row.iter_mut().zip(rest) {
                        *s += r;
                    }
                }
                let sq = &points.sq_norms[g * LANES..][..LANES];
                for (r, row) in sums.iter_mut().enumerate() {
                    let i = t * TILE + r;
                    let limit = state.best[i] + state.tie[i];
                    // `fold`, not `any`: no early exit, so that it vectorises.
                    let near = row.iter_mut().zip(sq).fold(false, |near, (s, &x)| {
                        *s += x;
                        near | (*s <= limit)
                    });
                    if near {
                        keep_near(state, i, g * LANES, row, points.n);
                    }
                }
            }
        }
    }
}

/// The sums −2 q·x over the coordinates of a query tile (`tile`: [c][r], −2 q × scale) and
/// a point group (`group`: [c][l]), TILE × LANES, summed in registers (returned by value so
/// that the sums never touch memory inside the loop).
#[inline(always)]
fn products<const FUSED: bool>(tile: &[[f32; TILE]], group: &[Lanes]) -> [[f32; LANES]; TILE] {
    let mut sums = [[0.0f32; LANES]; TILE];
    for (q, Lanes(x)) in tile.iter().zip(group) {
        for r in 0..TILE {
            for l in 0..LANES {
                sums[r][l] = if FUSED {
                    q[r].mul_add(x[l], sums[r][l])
                } else {
                    sums[r][l] + q[r] * x[l]
                };
            }
        }
    }
    sums
}

/// Query `i`'s scan values `values` of the points from `first` on (below `n`): each
/// within the tie band of the running minimum is kept, the minimum lowered as they come.
#[inline(never)]
fn keep_near(state: &mut ScanState, i: usize, first: usize, values: &[f32], n: usize) {
    let tie = state.tie[i];
    for (j, &s) in (first..n).zip(values) {
        if s <= state.best[i] + tie {
            if s < state.best[i] {
                state.best[i] = s;
                state.candidates[i].retain(|&(_, e)| e <= s + tie);
            }
            state.candidates[i].push((j as u32, s));
        }
    }
}

pub fn flann_version() -> String {
    ffi::flann_version()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A point whose nearness lies in the coordinates past the pruning head: the head
    /// alone would call it farther than an earlier point, the whole distance does not.
    #[test]
    fn pruning_keeps_a_point_near_in_the_tail_coordinates() {
        let (n, dim) = (64, PRUNE_COORDS + 20);
        let mut rows = vec![0.0; n * dim];
        for j in 1..n {
            rows[j * dim] = 10.0 + j as f64; // far in the head
        }
        let nearest = 40;
        rows[nearest * dim] = 5.0;
        rows[nearest * dim + 1] = 5.0;
        let mut query = vec![0.0; dim];
        for c in PRUNE_COORDS..dim {
            query[c] = 2.0;
            rows[nearest * dim + c] = 2.0;
        }
        // d² = 50 to point 40, 80 to point 0 (found first), ≥ 121 to the others.
        let queries: Vec<f64> = query.iter().cycle().take(7 * dim).copied().collect();
        let index = NdIndex::new(&rows, dim, NnSearch::Scan, 0).unwrap();
        assert_eq!(index.nearest(&queries).unwrap(), vec![nearest as u32; 7]);
        let from_zero = vec![0u32; 7];
        let got = index.nearest_hinted(&queries, Some(&from_zero)).unwrap();
        assert_eq!(got, vec![nearest as u32; 7]);
    }

    /// Both compilations of the scan kernel (AVX2 with fused multiply-adds where the CPU has
    /// them, and the portable one) keep the true nearest point of every query among their
    /// candidates: the same answers as an exact f64 search over all points.
    #[test]
    fn both_scan_kernels_keep_the_exact_nearest_point() {
        let (n, dim, m) = (203, 37, 13);
        // A fixed pseudo-random cloud (xorshift), on a lattice so that exact ties occur.
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state % 7) as f64 - 3.0
        };
        let rows: Vec<f64> = (0..n * dim).map(|_| next()).collect();
        let queries: Vec<f64> = (0..m * dim).map(|_| next() * 0.5).collect();
        let index = NdIndex::new(&rows, dim, NnSearch::Scan, 0).unwrap();
        let exact: Vec<u32> = queries
            .chunks_exact(dim)
            .map(|q| index.least_exact(q, 0..n as u32))
            .collect();
        assert_eq!(index.nearest(&queries).unwrap(), exact);
        // Hints only move the scan's starting bound: the exact answers themselves (the
        // tightest bound, the most pruning, ties on the lattice) or any points.
        let far: Vec<u32> = (0..m as u32).map(|i| i * 37 % n as u32).collect();
        for hints in [&exact, &far] {
            assert_eq!(index.nearest_hinted(&queries, Some(hints)).unwrap(), exact);
        }
        assert!(index.nearest_hinted(&queries, Some(&far[1..])).is_err());
        assert!(index
            .nearest_hinted(&queries, Some(&vec![n as u32; m]))
            .is_err());
        let tiled = index.tiled(&queries);
        let points = index.points();
        let slots = tiled.len() / dim * TILE;
        let (rows_of, norms) = index.block_queries(&queries);
        let fresh = || index.scan_state(&rows_of, &norms, slots, None);
        let answers = |state: &ScanState| -> Vec<u32> {
            queries
                .chunks_exact(dim)
                .zip(&state.candidates)
                .map(|(q, c)| index.least_exact(q, c.iter().map(|&(j, _)| j)))
                .collect()
        };
        let mut portable = fresh();
        scan_portable(&points, &tiled, &mut portable);
        assert_eq!(answers(&portable), exact);
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            let mut fused = fresh();
            // SAFETY: the CPU has AVX2 and FMA (checked just above).
            unsafe { scan_fma(&points, &tiled, &mut fused) };
            assert_eq!(answers(&fused), exact);
        }
    }
}
