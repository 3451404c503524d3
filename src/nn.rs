//! Exact nearest neighbours through FLANN's single kd-tree (the paper's matching step).
//!
//! `nearest` returns, for each query, the 0-based index of the closest data point and the
//! squared Euclidean distance. Ties (several data points at exactly the same distance)
//! resolve to the lowest index, so results never depend on the tree layout or on the
//! number of threads.

use anyhow::{Context, Result};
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
    /// The true nearest point (FLANN's single kd-tree, unlimited checks; ties to the
    /// lowest index).
    Exact,
    /// The true nearest point by a linear scan (FLANN's `LinearIndex`), same answers as
    /// `exact`.
    Linear,
    /// The authors' MATLAB setting: 4 randomized kd-trees, 32 checks, trees seeded.
    Approx,
}

/// A FLANN index over `n` points of dimension `dim` (rows of a spectral embedding).
pub struct NdIndex {
    inner: cxx::UniquePtr<ffi::NdIndex>,
    dim: usize,
}

impl NdIndex {
    /// `rows`: packed row-major points, `rows.len() = n·dim`, n ≥ 1. `seed` seeds the
    /// randomized trees of `NnSearch::Approx` (ignored otherwise).
    pub fn new(rows: &[f64], dim: usize, search: NnSearch, seed: u32) -> Result<NdIndex> {
        let kind = match search {
            NnSearch::Exact => 0,
            NnSearch::Linear => 1,
            NnSearch::Approx => 2,
        };
        let inner = ffi::nd_index_new(rows, dim, kind, seed).context("FLANN index")?;
        Ok(NdIndex { inner, dim })
    }

    /// The 0-based index of the nearest data point of every query row (packed row-major,
    /// same dimension), in parallel over chunks of queries.
    pub fn nearest(&self, queries: &[f64]) -> Result<Vec<u32>> {
        let index: &ffi::NdIndex = &self.inner;
        let parts: Vec<Vec<u32>> = queries
            .par_chunks(self.dim * 256)
            .map(|c| ffi::nd_index_nearest(index, c))
            .collect::<Result<_, _>>()
            .context("FLANN search")?;
        Ok(parts.concat())
    }
}

pub fn flann_version() -> String {
    ffi::flann_version()
}
