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
/// Data points per GEMM panel of the scan.
const SCAN_DATA: usize = 512;
/// Queries of scaled norm above this are scanned in f64 (their f32 tie band would not
/// fit in f32); spectral embeddings never come close.
const SCAN_MAX_NORM: f64 = 1e12;
/// Queries of the probe that chooses the engine of `NnSearch::Exact`.
const PROBE: usize = 64;
/// Costs in nanoseconds, fitted on the project's 2-core AMD EPYC (Zen 3, AVX2) over the
/// ZoomOut steps of wolf and centaur (dimensions 20 to 100): FLANN's tree spends ~40 ns per
/// distance it evaluates plus ~0.2 ns per coordinate; the single-precision scan ~0.036 ns
/// per coordinate of every (query, point) pair (SGEMM) plus ~1.1 ns per pair for its
/// minimum and packing. The choice changes the time only, never the answers.
const TREE_NS_PER_EVALUATION: f64 = 40.0;
const TREE_NS_PER_COORD: f64 = 0.2;
const SCAN_NS_PER_COORD: f64 = 0.036;
const SCAN_NS_PER_PAIR: f64 = 1.1;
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
    /// `rows` × `scale` in f32 (empty for `Kdtree` and `Approx`).
    scaled_rows: Vec<f32>,
    /// ‖x‖² × scale² in f32, per point (empty for `Kdtree` and `Approx`).
    scaled_sq_norms: Vec<f32>,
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
        let (scaled_rows, scaled_sq_norms) = if matches!(search, NnSearch::Exact | NnSearch::Scan) {
            (
                rows.iter().map(|&v| (v * scale) as f32).collect(),
                sq_norms
                    .iter()
                    .map(|&v| (v * scale * scale) as f32)
                    .collect(),
            )
        } else {
            (Vec::new(), Vec::new())
        };
        Ok(NdIndex {
            search,
            dim,
            rows,
            sq_norms,
            radius,
            scale,
            scaled_rows,
            scaled_sq_norms,
            flann,
        })
    }

    /// The 0-based index of the nearest data point of every query row (packed row-major,
    /// same dimension), in parallel over blocks of queries.
    pub fn nearest(&self, queries: &[f64]) -> Result<Vec<u32>> {
        if queries.len() % self.dim != 0 {
            bail!(
                "{} query numbers are not whole points of dimension {}",
                queries.len(),
                self.dim
            );
        }
        match self.engine(queries)? {
            NnSearch::Approx => Ok(self
                .flann_search(queries)?
                .into_iter()
                .flat_map(|r| r.first)
                .collect()),
            NnSearch::Scan => Ok(queries
                .par_chunks(self.dim * SCAN_QUERIES)
                .flat_map_iter(|block| self.scan(block))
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
    /// the tree's distance evaluations on a probe of evenly spaced queries), otherwise the
    /// index's own kind.
    pub fn engine(&self, queries: &[f64]) -> Result<NnSearch> {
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
        let scan = self.sq_norms.len() as f64 * (dim * SCAN_NS_PER_COORD + SCAN_NS_PER_PAIR);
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
    /// order) through SGEMM per panel of points on copies scaled by [`Self::scale`], every
    /// point within [`Self::scan_tie`] of the running minimum kept, then the kept points
    /// rechecked exactly in f64. A query whose scaled norm f32 cannot hold is scanned in f64.
    fn scan(&self, block: &[f64]) -> Vec<u32> {
        let dim = self.dim;
        let queries: Vec<&[f64]> = block.chunks_exact(dim).collect();
        let m = queries.len();
        let q_norm: Vec<f64> = queries
            .iter()
            .map(|q| q.iter().map(|v| v * v).sum::<f64>().sqrt() * self.scale)
            .collect();
        let scaled: Vec<f32> = block.iter().map(|&v| (v * self.scale) as f32).collect();
        let tie: Vec<f32> = q_norm.iter().map(|&a| self.scan_tie(a) as f32).collect();
        let mut best = vec![f32::INFINITY; m];
        let mut candidates: Vec<Vec<(u32, f32)>> = vec![Vec::new(); m];
        let mut panel = vec![0.0f32; m * SCAN_DATA];
        for start in (0..self.sq_norms.len()).step_by(SCAN_DATA) {
            let width = SCAN_DATA.min(self.sq_norms.len() - start);
            let panel = &mut panel[..m * width];
            for row in panel.chunks_exact_mut(width) {
                row.copy_from_slice(&self.scaled_sq_norms[start..start + width]);
            }
            let points = &self.scaled_rows[start * dim..(start + width) * dim];
            // SAFETY: `scaled` is m × dim (row stride dim), `points` read as its transpose
            // dim × width (row stride 1, column stride dim), `panel` m × width row-major:
            // every index the strides reach lies inside the three slices.
            unsafe {
                matrixmultiply::sgemm(
                    m,
                    dim,
                    width,
                    -2.0,
                    scaled.as_ptr(),
                    dim as isize,
                    1,
                    points.as_ptr(),
                    1,
                    dim as isize,
                    1.0,
                    panel.as_mut_ptr(),
                    width as isize,
                    1,
                );
            }
            for (r, row) in panel.chunks_exact(width).enumerate() {
                if minimum(row) > best[r] + tie[r] {
                    continue;
                }
                for (j, &s) in row.iter().enumerate() {
                    if s <= best[r] + tie[r] {
                        if s < best[r] {
                            best[r] = s;
                            let limit = s + tie[r];
                            candidates[r].retain(|&(_, e)| e <= limit);
                        }
                        candidates[r].push(((start + j) as u32, s));
                    }
                }
            }
        }
        let all = 0..self.sq_norms.len() as u32;
        queries
            .iter()
            .zip(&candidates)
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

/// The least value of a row (eight lanes, so that it vectorises).
fn minimum(row: &[f32]) -> f32 {
    let mut lanes = [f32::INFINITY; 8];
    let chunks = row.chunks_exact(8);
    let rest = chunks.remainder();
    for c in chunks {
        for (l, &v) in lanes.iter_mut().zip(c) {
            *l = l.min(v);
        }
    }
    rest.iter()
        .chain(&lanes)
        .fold(f32::INFINITY, |m, &v| m.min(v))
}

pub fn flann_version() -> String {
    ffi::flann_version()
}
