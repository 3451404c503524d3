//! Tables of the evaluation: `quality.csv`, `classes.csv`, `summary.md`.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use anyhow::Result;

use super::{ShapeQuality, MAX_DEGREE};
use crate::build::RatioStats;
use crate::io::write_atomic;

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

fn quality_csv(shapes: &[ShapeQuality]) -> String {
    let mut s = String::from(
        "name,class,V,F,V_remesh,F_remesh,manifold,components,boundaries,genus,remesh_manifold,\
         remesh_components,remesh_boundaries,remesh_genus,hausdorff,chamfer,hausdorff_rel_diag,\
         remesh_to_orig_rel_diag,orig_to_remesh_rel_diag\n",
    );
    let g = |x: Option<i64>| x.map_or(String::new(), |v| v.to_string());
    for q in shapes {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e}",
            q.name,
            q.class,
            q.vertices,
            q.faces,
            q.remesh_vertices,
            q.remesh_faces,
            q.original.manifold(),
            q.original.components,
            q.original.boundary_cycles,
            g(q.original.genus),
            q.remesh.manifold(),
            q.remesh.components,
            q.remesh.boundary_cycles,
            g(q.remesh.genus),
            q.hausdorff,
            q.chamfer,
            q.hausdorff_rel_diag,
            q.remesh_to_orig_rel_diag,
            q.orig_to_remesh_rel_diag
        );
    }
    s
}

fn classes_csv(classes: &[ClassQuality]) -> String {
    let mut s = String::from(
        "class,shapes,V,F,V_remesh_min,V_remesh_max,V_remesh_std,F_remesh_min,F_remesh_max,F_remesh_std,\
         hausdorff_mean,hausdorff_max,chamfer_mean,chamfer_max,hausdorff_rel_diag_mean,topology_kept,\
         shared_edge_ratio_mean,shared_edge_ratio_min,shared_edge_ratio_max\n",
    );
    for c in classes {
        let ratio = c.shared_edge_ratio.as_ref().map_or(",,".to_string(), |r| {
            format!("{:.6},{:.6},{:.6}", r.mean, r.min, r.max)
        });
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{:.3},{},{},{:.3},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{},{ratio}",
            c.name,
            c.shapes,
            c.original_vertices,
            c.original_faces,
            c.remesh_vertices.0,
            c.remesh_vertices.1,
            c.remesh_vertices.2,
            c.remesh_faces.0,
            c.remesh_faces.1,
            c.remesh_faces.2,
            c.hausdorff_mean,
            c.hausdorff_max,
            c.chamfer_mean,
            c.chamfer_max,
            c.hausdorff_rel_diag_mean,
            c.topology_kept
        );
    }
    s
}

fn summary_md(
    shapes: &[ShapeQuality],
    classes: &[ClassQuality],
    failures: &[(String, String)],
) -> String {
    let mut s = String::new();
    let kept = shapes.iter().filter(|q| q.topology_kept()).count();
    let _ = writeln!(s, "# Mesh quality of the remeshed dataset\n");
    let _ = writeln!(
        s,
        "{} shapes in {} classes. Distances use exact point–triangle distances from every vertex, both \
         directions, after the paper's normalisation: the original's area-weighted surface centroid at \
         the origin and a uniform scale fitting the original in [−1, 1]³, applied to both meshes. \
         `hausdorff_rel_diag` is the raw Hausdorff distance over the original's bbox diagonal (MeshLab's \
         convention). Chamfer is the sum of both mean squared distances.\n",
        shapes.len(),
        classes.len()
    );
    if kept == shapes.len() {
        let _ = writeln!(
            s,
            "**Topology:** every remesh is manifold, with as many components, boundary loops and the same genus as its original.\n"
        );
    } else {
        let _ = writeln!(
            s,
            "**Topology:** {kept} of {} remeshes keep the original's topology; these do not:\n",
            shapes.len()
        );
        for q in shapes.iter().filter(|q| !q.topology_kept()) {
            let _ = writeln!(
                s,
                "- {}: manifold {}, components {} (original {}), boundary loops {} (original {}), genus {:?} (original {:?})",
                q.name,
                q.remesh.manifold(),
                q.remesh.components,
                q.original.components,
                q.remesh.boundary_cycles,
                q.original.boundary_cycles,
                q.remesh.genus,
                q.original.genus
            );
        }
        s.push('\n');
    }
    let _ = writeln!(s, "## Per class\n");
    let _ = writeln!(s, "| class | shapes | V / F original | V remesh [min, max] | F remesh [min, max] | Hausdorff mean (max) | Chamfer mean | Hausdorff / diag | shared-edge ratio mean [min, max] | topology kept |");
    let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for c in classes {
        let ratio = c.shared_edge_ratio.as_ref().map_or("–".to_string(), |r| {
            format!("{:.3} [{:.3}, {:.3}]", r.mean, r.min, r.max)
        });
        let _ = writeln!(
            s,
            "| {} | {} | {} / {} | {}–{} | {}–{} | {:.2e} ({:.2e}) | {:.2e} | {:.2e} | {ratio} | {}/{} |",
            c.name,
            c.shapes,
            c.original_vertices,
            c.original_faces,
            c.remesh_vertices.0,
            c.remesh_vertices.1,
            c.remesh_faces.0,
            c.remesh_faces.1,
            c.hausdorff_mean,
            c.hausdorff_max,
            c.chamfer_mean,
            c.hausdorff_rel_diag_mean,
            c.topology_kept,
            c.shapes
        );
    }
    let _ = writeln!(s, "\n## Figures\n");
    for (file, caption) in super::figures::FIGURES {
        let _ = writeln!(
            s,
            "**{caption}** ([SVG]({file}.svg))\n\n![{caption}]({file}.png)\n"
        );
    }
    let _ = writeln!(s, "## Files\n\n- `quality.csv`: one row per shape (all columns above, one-sided distances too).\n- `classes.csv`: per-class aggregates.\n");
    if !failures.is_empty() {
        let _ = writeln!(s, "## Failures\n");
        for (n, e) in failures {
            let _ = writeln!(s, "- {n}: {e}");
        }
    }
    s
}

pub fn write(
    dir: &Path,
    shapes: &[ShapeQuality],
    classes: &[ClassQuality],
    failures: &[(String, String)],
) -> Result<()> {
    write_atomic(&dir.join("quality.csv"), quality_csv(shapes).as_bytes())?;
    write_atomic(&dir.join("classes.csv"), classes_csv(classes).as_bytes())?;
    write_atomic(
        &dir.join("summary.md"),
        summary_md(shapes, classes, failures).as_bytes(),
    )?;
    Ok(())
}
