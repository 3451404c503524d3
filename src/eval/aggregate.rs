//! Per-class aggregates of the per-shape measurements.

use std::collections::BTreeMap;

use super::{ShapeQuality, MAX_DEGREE};
use crate::manifest::RatioStats;

/// Per-class aggregates.
#[derive(Clone, Debug)]
pub struct ClassQuality {
    pub name: String,
    pub shapes: usize,
    pub hausdorff_mean: f64,
    pub hausdorff_min: f64,
    pub hausdorff_max: f64,
    pub chamfer_mean: f64,
    pub chamfer_min: f64,
    pub chamfer_max: f64,
    pub hausdorff_rel_diag_mean: f64,
    /// Vertex count after remeshing: min, max, standard deviation.
    pub remesh_vertices: (usize, usize, f64),
    pub remesh_faces: (usize, usize, f64),
    pub original_vertices: usize,
    pub original_faces: usize,
    pub topology_kept: usize,
    /// Shared-edge ratio over ordered pairs (mean, max), from the build.
    pub shared_edge_ratio: Option<RatioStats>,
    /// Degree histograms summed over the class (original, remesh).
    pub degrees: [usize; MAX_DEGREE + 1],
    pub remesh_degrees: [usize; MAX_DEGREE + 1],
}

fn spread(v: &[usize]) -> (usize, usize, f64) {
    let n = v.len().max(1) as f64;
    let mean = v.iter().sum::<usize>() as f64 / n;
    let var = v.iter().map(|&x| (x as f64 - mean).powi(2)).sum::<f64>() / n;
    (
        v.iter().copied().min().unwrap_or(0),
        v.iter().copied().max().unwrap_or(0),
        var.sqrt(),
    )
}

pub fn classes(
    shapes: &[ShapeQuality],
    ratios: &BTreeMap<String, Option<RatioStats>>,
) -> Vec<ClassQuality> {
    let mut by: BTreeMap<&str, Vec<&ShapeQuality>> = BTreeMap::new();
    for s in shapes {
        by.entry(&s.class).or_default().push(s);
    }
    by.into_iter()
        .map(|(name, ss)| {
            let n = ss.len() as f64;
            let stat = |f: fn(&ShapeQuality) -> f64| {
                let v: Vec<f64> = ss.iter().map(|s| f(s)).collect();
                (
                    v.iter().sum::<f64>() / n,
                    v.iter().copied().fold(f64::INFINITY, f64::min),
                    v.iter().copied().fold(0.0, f64::max),
                )
            };
            let (hm, hmin, hmax) = stat(|s| s.hausdorff);
            let (cm, cmin, cmax) = stat(|s| s.chamfer);
            let mut degrees = [0; MAX_DEGREE + 1];
            let mut remesh_degrees = [0; MAX_DEGREE + 1];
            for s in &ss {
                for k in 0..=MAX_DEGREE {
                    degrees[k] += s.degrees[k];
                    remesh_degrees[k] += s.remesh_degrees[k];
                }
            }
            ClassQuality {
                name: name.to_string(),
                shapes: ss.len(),
                hausdorff_mean: hm,
                hausdorff_min: hmin,
                hausdorff_max: hmax,
                chamfer_mean: cm,
                chamfer_min: cmin,
                chamfer_max: cmax,
                hausdorff_rel_diag_mean: stat(|s| s.hausdorff_rel_diag).0,
                remesh_vertices: spread(&ss.iter().map(|s| s.remesh_vertices).collect::<Vec<_>>()),
                remesh_faces: spread(&ss.iter().map(|s| s.remesh_faces).collect::<Vec<_>>()),
                original_vertices: ss[0].vertices,
                original_faces: ss[0].faces,
                topology_kept: ss.iter().filter(|s| s.topology_kept()).count(),
                shared_edge_ratio: ratios.get(name).cloned().flatten(),
                degrees,
                remesh_degrees,
            }
        })
        .collect()
}

/// Per-class means of the spectral-offset differences (Fig. 5).
#[derive(Clone, Debug)]
pub struct ClassSpectral {
    pub name: String,
    pub shapes: usize,
    /// Means of D1…D4 over the shapes of the class.
    pub d: [f64; 4],
    /// Mean of D1's robust variant ([`crate::spectral::OffsetDifferences::d1_floored`]).
    pub d1_floored: f64,
    /// Min and max of D1 over the shapes.
    pub d1_min: f64,
    pub d1_max: f64,
}

pub fn spectral_classes(shapes: &[crate::store::eigen::ShapeSpectral]) -> Vec<ClassSpectral> {
    let mut by: BTreeMap<&str, Vec<&crate::store::eigen::ShapeSpectral>> = BTreeMap::new();
    for s in shapes {
        by.entry(&s.class).or_default().push(s);
    }
    by.into_iter()
        .map(|(name, ss)| {
            let n = ss.len() as f64;
            let mean = |f: fn(&crate::store::eigen::ShapeSpectral) -> f64| {
                ss.iter().map(|s| f(s)).sum::<f64>() / n
            };
            let d1: Vec<f64> = ss.iter().map(|s| s.offsets.d1).collect();
            ClassSpectral {
                name: name.to_string(),
                shapes: ss.len(),
                d: [
                    mean(|s| s.offsets.d1),
                    mean(|s| s.offsets.d2),
                    mean(|s| s.offsets.d3),
                    mean(|s| s.offsets.d4),
                ],
                d1_floored: mean(|s| s.offsets.d1_floored),
                d1_min: d1.iter().copied().fold(f64::INFINITY, f64::min),
                d1_max: d1.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            }
        })
        .collect()
}
