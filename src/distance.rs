//! Exact point-to-surface distances through CGAL's AABB tree over a mesh's triangles.

use anyhow::{Context, Result};
use rayon::prelude::*;

use crate::ffi::cgal as ffi;
use crate::mesh::Mesh;

const CHUNK: usize = 2048;

/// AABB tree over the triangles of one mesh.
pub struct TriangleTree {
    inner: cxx::UniquePtr<ffi::TriangleTree>,
}

/// Closest point on the surface for every query.
#[derive(Clone, Debug, PartialEq)]
pub struct Closest {
    /// Squared distance to the closest point.
    pub sq_dist: Vec<f64>,
    pub point: Vec<[f64; 3]>,
    /// 0-based index of the triangle holding the closest point.
    pub triangle: Vec<u32>,
}

impl TriangleTree {
    pub fn new(mesh: &Mesh) -> Result<TriangleTree> {
        let inner = ffi::triangle_tree_new(mesh.flat_positions(), mesh.flat_triangles())
            .context("CGAL AABB tree")?;
        Ok(TriangleTree { inner })
    }

    pub fn closest(&self, queries: &[[f64; 3]]) -> Result<Closest> {
        let tree: &ffi::TriangleTree = &self.inner;
        let parts: Vec<ffi::ClosestOut> = queries
            .par_chunks(CHUNK)
            .map(|c| ffi::triangle_tree_closest(tree, c.as_flattened()))
            .collect::<Result<_, _>>()
            .context("CGAL closest-point query")?;
        let mut out = Closest {
            sq_dist: Vec::with_capacity(queries.len()),
            point: Vec::with_capacity(queries.len()),
            triangle: Vec::with_capacity(queries.len()),
        };
        for p in parts {
            out.sq_dist.extend_from_slice(&p.sq_dist);
            out.point
                .extend(p.closest.chunks_exact(3).map(|c| [c[0], c[1], c[2]]));
            out.triangle.extend_from_slice(&p.triangle);
        }
        Ok(out)
    }

    /// Squared distances only.
    pub fn sq_distances(&self, queries: &[[f64; 3]]) -> Result<Vec<f64>> {
        Ok(self.closest(queries)?.sq_dist)
    }
}
