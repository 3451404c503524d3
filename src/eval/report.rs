//! Tables of the evaluation: `quality.csv`, `classes.csv`, `summary.md` (which embeds the
//! figures of [`super::figures`]).

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Result;

use super::aggregate::ClassQuality;
use super::figures::FIGURES;
use super::ShapeQuality;
use crate::io::write_atomic;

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
    for (file, caption) in FIGURES {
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
