//! Exact nearest neighbours through FLANN's single kd-tree (the paper's matching step).
//!
//! `nearest` returns, for each query, the 0-based index of the closest data point and the
//! squared Euclidean distance. Ties (several data points at exactly the same distance)
//! resolve to the lowest index, so results never depend on the tree layout or on the
//! number of threads.

use anyhow::{Context, Result};
use rayon::prelude::*;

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

pub fn flann_version() -> String {
    ffi::flann_version()
}
