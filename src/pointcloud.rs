//! The Laplacian of a point cloud (Sharp & Crane, "A Laplacian for Nonmanifold Triangle
//! Meshes", SGP 2020, §5; `docs/pointcloud.md`): each point's k nearest neighbours are
//! projected to its tangent plane (normal by PCA), the triangles of their 2-D Delaunay
//! triangulation that touch the point are kept, and the union of all those local triangles
//! — a soup that covers the surface about three times — gets the cotangent Laplacian of its
//! tufted cover, made intrinsically Delaunay, divided by 3 (the soup's threefold overlap)
//! and by 2 (the cover's two sheets).
//!
//! Conventions: points are 0-based, in their own units; the stiffness is PSD (positive
//! diagonal), the mass lumped (diagonal), and `area_scale` multiplies the mass as in
//! [`Laplacian::new`]: pass 1 / the surface area for the unit-area spectra of
//! `docs/metrics.md`.

use anyhow::{bail, Context, Result};
use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;
use spade::{DelaunayTriangulation, Point2, Triangulation};

use crate::geodesics::IntrinsicMesh;
use crate::mesh::{dot, sub, tangent_basis};
use crate::nn::KdTree;
use crate::spectral::{Laplacian, MassKind, SparseSym};

/// How the local triangulations are made.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointCloudOptions {
    /// Neighbours of each point (itself not counted); robust_laplacian's default is 30.
    pub neighbours: usize,
    /// Intrinsic mollification, relative to the mean edge length of the soup (1e-5 as
    /// robust_laplacian): every triangle then satisfies the triangle inequality strictly.
    pub mollify: f64,
    /// How each point's tangent plane is fitted.
    pub normals: Normals,
}

/// The plane a neighbourhood is projected to: the least-variance direction (PCA) of the
/// points about a centre.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Normals {
    /// About the mean of the point and its neighbours: the same Laplacian wherever the
    /// cloud sits.
    #[default]
    Neighbourhood,
    /// robust_laplacian 1.1.0's fit, to reproduce its matrices: the k neighbours about
    /// their sum divided by k + 1, a centre pulled towards the coordinate origin, so the
    /// result changes when the cloud is moved (by up to 14 % on wolf0's λ₁…λ₁₀ moved by
    /// 5 units, `docs/pointcloud.md`).
    RobustLaplacian,
}

impl Default for PointCloudOptions {
    fn default() -> Self {
        PointCloudOptions {
            neighbours: 30,
            mollify: 1e-5,
            normals: Normals::Neighbourhood,
        }
    }
}

/// The union of the local Delaunay triangles of every point: triangle (i, a, b) for each
/// triangle of point i's neighbourhood that has i as a corner, listed point by point
/// (a triangle found from several of its corners appears once for each).
///
/// Errors when there are not more points than `options.neighbours`, when a position is not
/// finite, and when a point gets no triangle (all its neighbours on one line through it,
/// or at its position).
pub fn local_triangles(points: &[[f64; 3]], options: &PointCloudOptions) -> Result<Vec<[u32; 3]>> {
    let neighbours = options.neighbours;
    if neighbours < 2 || points.len() <= neighbours {
        bail!(
            "a point-cloud Laplacian with {neighbours} neighbours needs more than {neighbours} \
             points and at least 2 neighbours ({} points given)",
            points.len()
        );
    }
    if let Some(i) = points.iter().position(|p| p.iter().any(|x| !x.is_finite())) {
        bail!("point {i} has a coordinate that is not a finite number");
    }
    let tree = KdTree::new(points)?;
    let near = tree.k_nearest(points, neighbours + 1)?;
    let per_point: Vec<Vec<[u32; 3]>> = near
        .par_chunks(neighbours + 1)
        .enumerate()
        .map(|(i, row)| {
            // The point itself is among its k + 1 nearest unless k + 1 others coincide
            // with it; then the farthest is dropped.
            let mut ring: Vec<u32> = row.iter().copied().filter(|&j| j as usize != i).collect();
            ring.truncate(neighbours);
            let fan = fan_of(points, i, &ring, options.normals)
                .with_context(|| format!("point {i}: its local Delaunay triangulation"))?;
            if fan.is_empty() {
                bail!(
                    "point {i} gets no triangle: its {neighbours} neighbours are on one line \
                     through it or at its position"
                );
            }
            Ok(fan)
        })
        .collect::<Result<_>>()?;
    Ok(per_point.concat())
}

/// Point `i`'s triangles: the Delaunay triangles touching it in the projection of its
/// `ring` of neighbours to its PCA tangent plane, as (i, a, b) with global indices.
fn fan_of(points: &[[f64; 3]], i: usize, ring: &[u32], normals: Normals) -> Result<Vec<[u32; 3]>> {
    let centre = points[i];
    let neighbours = ring.iter().map(|&j| points[j as usize]);
    let sum = |from: [f64; 3]| {
        neighbours
            .clone()
            .fold(from, |m, p| [m[0] + p[0], m[1] + p[1], m[2] + p[2]])
    };
    let count = (ring.len() + 1) as f64;
    let (mean, spread): ([f64; 3], Vec<[f64; 3]>) = match normals {
        Normals::Neighbourhood => (
            sum(centre).map(|x| x / count),
            std::iter::once(centre).chain(neighbours.clone()).collect(),
        ),
        Normals::RobustLaplacian => (sum([0.0; 3]).map(|x| x / count), neighbours.collect()),
    };
    let mut covariance = Matrix3::<f64>::zeros();
    for p in spread {
        let d = Vector3::from(sub(p, mean));
        covariance += d * d.transpose();
    }
    let eigen = covariance.symmetric_eigen();
    let smallest = eigen.eigenvalues.imin();
    let normal: [f64; 3] = eigen.eigenvectors.column(smallest).into_owned().into();
    let (bx, by) = tangent_basis(normal);

    let mut delaunay: DelaunayTriangulation<Point2<f64>> = DelaunayTriangulation::new();
    // Global index of each triangulation vertex, in insertion order (a point at the
    // position of an earlier one is merged into it).
    let mut global = Vec::with_capacity(ring.len() + 1);
    for (g, p) in std::iter::once(i as u32)
        .chain(ring.iter().copied())
        .map(|g| (g, points[g as usize]))
    {
        let d = sub(p, centre);
        let handle = delaunay.insert(Point2::new(dot(bx, d), dot(by, d)))?;
        if handle.index() == global.len() {
            global.push(g);
        }
    }
    let centre_vertex = delaunay
        .vertices()
        .next()
        .expect("the centre was inserted first");
    Ok(centre_vertex
        .out_edges()
        .filter(|e| e.face().as_inner().is_some())
        .map(|e| {
            [
                i as u32,
                global[e.to().fix().index()],
                global[e.next().to().fix().index()],
            ]
        })
        .collect())
}

/// Stiffness and lumped mass of the point cloud `points` (see the module doc), every area
/// multiplied by `area_scale`.
pub fn laplacian(
    points: &[[f64; 3]],
    options: &PointCloudOptions,
    area_scale: f64,
) -> Result<Laplacian> {
    let soup = local_triangles(points, options)?;
    let mut cover = IntrinsicMesh::tufted_cover(points, &soup, options.mollify)?;
    cover.flip_to_delaunay();
    let ops = cover.operators();
    // Each local triangle appears about three times, and the cover has two sheets.
    let scale = 1.0 / 6.0;
    let mass: Vec<f64> = ops.mass.iter().map(|m| m * scale * area_scale).collect();
    Ok(Laplacian {
        stiffness: ops
            .stiffness
            .scaled_plus_diagonal(scale, &vec![0.0; points.len()]),
        mass: SparseSym::diagonal_matrix(&mass),
        mass_kind: MassKind::Lumped,
        degenerate_faces: 0,
    })
}
