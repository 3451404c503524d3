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
    /// The true nearest point by a blocked scan alone (distances through GEMM, candidates
    /// rechecked exactly).
    Scan,
    /// The authors' MATLAB setting: 4 randomized kd-trees, 32 checks, trees seeded.
    Approx,
}

/// Queries of a FLANN search call, and of one scan block.
const TREE_CHUNK: usize = 256;
const SCAN_QUERIES: usize = 512;
/// Data points per GEMM panel of the scan.
const SCAN_DATA: usize = 512;
/// Queries of the probe that chooses the engine of `NnSearch::Exact`.
const PROBE: usize = 64;
/// Costs in nanoseconds, measured on the project's 2-core Xeon (AVX-512) with centaur
/// embeddings in 50 and 100 dimensions: FLANN's tree spends ~0.45 ns per coordinate of
/// every distance it evaluates; the scan ~0.04 ns per coordinate of every (query, point)
/// pair (GEMM at ~40 GFlop/s) plus ~1.1 ns per pair for its minimum and packing.
const TREE_NS_PER_COORD: f64 = 0.45;
const SCAN_NS_PER_COORD: f64 = 0.04;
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
        Ok(NdIndex {
            search,
            dim,
            rows,
            sq_norms,
            radius,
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
        let tree = evaluations as f64 / probes as f64 * dim * TREE_NS_PER_COORD;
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

    /// Nearest points of a block of queries by scanning every point: squared distances
    /// ‖q‖² + ‖x‖² − 2 q·x through GEMM per panel of points, the points within `near_tie`
    /// of the running minimum kept, then rechecked exactly.
    fn scan(&self, block: &[f64]) -> Vec<u32> {
        let dim = self.dim;
        let m = block.len() / dim;
        let q_sq: Vec<f64> = block
            .chunks_exact(dim)
            .map(|q| q.iter().map(|v| v * v).sum())
            .collect();
        let tie: Vec<f64> = q_sq.iter().map(|&s| self.near_tie(s)).collect();
        let mut best = vec![f64::INFINITY; m];
        let mut candidates: Vec<Vec<(u32, f64)>> = vec![Vec::new(); m];
        let mut panel = vec![0.0; m * SCAN_DATA];
        for start in (0..self.sq_norms.len()).step_by(SCAN_DATA) {
            let width = SCAN_DATA.min(self.sq_norms.len() - start);
            let panel = &mut panel[..m * width];
            for row in panel.chunks_exact_mut(width) {
                row.copy_from_slice(&self.sq_norms[start..start + width]);
            }
            let points = &self.rows[start * dim..(start + width) * dim];
            // SAFETY: `block` is m × dim (row stride dim), `points` read as its transpose
            // dim × width (row stride 1, column stride dim), `panel` m × width row-major:
            // every index the strides reach lies inside the three slices.
            unsafe {
                matrixmultiply::dgemm(
                    m,
                    dim,
                    width,
                    -2.0,
                    block.as_ptr(),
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
                if minimum(row) + q_sq[r] > best[r] + tie[r] {
                    continue;
                }
                for (j, &v) in row.iter().enumerate() {
                    let d = v + q_sq[r];
                    if d <= best[r] + tie[r] {
                        if d < best[r] {
                            best[r] = d;
                            let limit = d + tie[r];
                            candidates[r].retain(|&(_, e)| e <= limit);
                        }
                        candidates[r].push(((start + j) as u32, d));
                    }
                }
            }
        }
        block
            .chunks_exact(dim)
            .zip(&candidates)
            .map(|(q, c)| self.least_exact(q, c.iter().map(|&(j, _)| j)))
            .collect()
    }
}

/// Squared Euclidean distance, summed in coordinate order.
fn sq_dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// The least value of a row (four lanes, so that it vectorises).
fn minimum(row: &[f64]) -> f64 {
    let mut lanes = [f64::INFINITY; 4];
    let chunks = row.chunks_exact(4);
    let rest = chunks.remainder();
    for c in chunks {
        for (l, &v) in lanes.iter_mut().zip(c) {
            *l = l.min(v);
        }
    }
    rest.iter()
        .chain(&lanes)
        .fold(f64::INFINITY, |m, &v| m.min(v))
}

pub fn flann_version() -> String {
    ffi::flann_version()
}
