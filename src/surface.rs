//! Surface checks through CGAL's Polygon Mesh Processing.
//!
//! The triangle soup is first oriented by CGAL (`orient_polygon_soup`), which reports the
//! non-manifold edges and vertices it finds and splits the soup there; components
//! (edge-connected), boundary cycles and the Euler characteristic are those of the split
//! surface. A bow-tie (two triangles sharing one vertex) is therefore 1 non-manifold vertex,
//! 2 components and 2 boundary cycles.

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};

use crate::ffi::cgal as ffi;
use crate::mesh::Mesh;

#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct SurfaceReport {
    /// The soup was already a consistently oriented 2-manifold polygon mesh.
    pub polygon_mesh: bool,
    /// Edges with more than two incident faces.
    pub non_manifold_edges: usize,
    /// Vertices whose incident faces form more than one fan.
    pub non_manifold_vertices: usize,
    /// Vertices that no (non-degenerate) triangle uses.
    pub isolated_vertices: usize,
    /// Triangles that repeat a vertex; left out of every other check.
    pub degenerate_faces: usize,
    pub components: usize,
    pub boundary_cycles: usize,
    /// V − E + F of the (split) surface.
    pub euler: i64,
    /// Total genus, from χ = Σ (2 − 2gᵢ − bᵢ); `None` when the surface is not manifold.
    pub genus: Option<i64>,
}

impl SurfaceReport {
    /// 2-manifold: no non-manifold edge or vertex and no degenerate triangle (isolated
    /// vertices aside).
    pub fn manifold(&self) -> bool {
        self.non_manifold_edges == 0
            && self.non_manifold_vertices == 0
            && self.degenerate_faces == 0
    }
}

/// Runs CGAL's checks on a mesh.
pub fn check(mesh: &Mesh) -> Result<SurfaceReport> {
    let r = ffi::surface_report(mesh.flat_positions(), mesh.flat_triangles())
        .context("CGAL surface check")?;
    let manifold =
        r.non_manifold_edges == 0 && r.non_manifold_vertices == 0 && r.degenerate_faces == 0;
    let twice_genus = 2 * r.components as i64 - r.boundary_cycles as i64 - r.euler;
    Ok(SurfaceReport {
        polygon_mesh: r.polygon_mesh,
        non_manifold_edges: r.non_manifold_edges,
        non_manifold_vertices: r.non_manifold_vertices,
        isolated_vertices: r.isolated_vertices,
        degenerate_faces: r.degenerate_faces,
        components: r.components,
        boundary_cycles: r.boundary_cycles,
        euler: r.euler,
        genus: (manifold && twice_genus % 2 == 0).then_some(twice_genus / 2),
    })
}

pub fn cgal_version() -> String {
    ffi::cgal_version()
}
