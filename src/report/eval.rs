//! Tables of the evaluation: `quality.csv`, `classes.csv`, `summary.md` (which embeds the
//! figures of [`super::figures`]).

use crate::eval::geodesic::PAPER_DISTORTION_BOUND;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use anyhow::Result;

use super::csv::Table;
use super::figures::Figure;
use super::{MATCHING, PICTURES, TRACKS};
use crate::eval::aggregate::{ClassQuality, ClassSpectral};
use crate::eval::geodesic::ShapeGeodesic;
use crate::eval::spectral::{FmapRow, FMAP_KS};
use crate::eval::{Evaluation, ShapeQuality};
use crate::io::write_atomic;
use crate::spectral::{EigenSettings, MassKind};
use crate::store::eigen::ShapeSpectral;

/// Columns of the distances stage in `quality.csv`, after `name,class`.
const QUALITY_COLUMNS: &str = "V,F,V_remesh,F_remesh,manifold,components,boundaries,genus,\
    remesh_manifold,remesh_components,remesh_boundaries,remesh_genus,hausdorff,chamfer,\
    hausdorff_rel_diag,remesh_to_orig_rel_diag,orig_to_remesh_rel_diag";
/// Columns of the distances stage in `classes.csv`, after `class,shapes`.
const CLASS_QUALITY_COLUMNS: &str = "V,F,V_remesh_min,V_remesh_max,V_remesh_std,F_remesh_min,\
    F_remesh_max,F_remesh_std,hausdorff_mean,hausdorff_max,chamfer_mean,chamfer_max,\
    hausdorff_rel_diag_mean,topology_kept,shared_edge_ratio_mean,shared_edge_ratio_min,\
    shared_edge_ratio_max";
/// Columns of the spectral stage in `classes.csv`.
const CLASS_SPECTRAL_COLUMNS: &str = "offsets_d1_mean,offsets_d1_floored_mean,offsets_d2_mean,\
    offsets_d3_mean,offsets_d4_mean";
/// Columns of the spectral stage in `quality.csv`.
const SPECTRAL_COLUMNS: &str =
    "offsets_d1,offsets_d1_floored,offsets_d2,offsets_d3,offsets_d4,offsets_repeated,area_ratio";
/// Columns of the geodesic stage in `quality.csv`.
const GEODESIC_COLUMNS: &str = "geodesic_distortion,geodesic_diameter,geodesic_unique_images";

fn geodesic_cells(g: Option<&ShapeGeodesic>) -> String {
    g.map_or(empty_cells(GEODESIC_COLUMNS), |g| {
        format!(
            "{:.9e},{:.9e},{}",
            g.distortion, g.diameter, g.unique_images
        )
    })
}

/// Per class: (shapes, mean, min, max) of the geodesic distortion.
fn geodesic_classes(e: &Evaluation) -> BTreeMap<&str, (usize, f64, f64, f64)> {
    let mut by: BTreeMap<&str, Vec<f64>> = BTreeMap::new();
    for g in &e.geodesic {
        by.entry(&g.class).or_default().push(g.distortion);
    }
    by.into_iter()
        .map(|(c, v)| {
            let n = v.len();
            let mean = v.iter().sum::<f64>() / n as f64;
            let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            (c, (n, mean, lo, hi))
        })
        .collect()
}

/// `n` empty CSV cells (a stage without results for this row).
fn empty_cells(columns: &str) -> String {
    ",".repeat(columns.split(',').count() - 1)
}

fn spectral_cells(s: Option<&ShapeSpectral>) -> String {
    s.map_or(empty_cells(SPECTRAL_COLUMNS), |s| {
        let o = &s.offsets;
        format!(
            "{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{},{:.9e}",
            o.d1, o.d1_floored, o.d2, o.d3, o.d4, o.repeated, s.area_ratio
        )
    })
}

fn quality_cells(q: &ShapeQuality) -> String {
    let g = |x: Option<i64>| x.map_or(String::new(), |v| v.to_string());
    format!(
        "{},{},{},{},{},{},{},{},{},{},{},{},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e}",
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
    )
}

/// One row per shape with any result: distances, then spectral offsets.
fn quality_csv(e: &Evaluation) -> String {
    let mut t = Table::new(&format!(
        "name,class,{QUALITY_COLUMNS},{SPECTRAL_COLUMNS},{GEODESIC_COLUMNS}"
    ));
    type Row<'a> = (
        &'a str,
        Option<&'a ShapeQuality>,
        Option<&'a ShapeSpectral>,
        Option<&'a ShapeGeodesic>,
    );
    let mut rows: BTreeMap<&str, Row> = BTreeMap::new();
    for q in &e.shapes {
        rows.entry(&q.name)
            .or_insert((&q.class, None, None, None))
            .1 = Some(q);
    }
    for sp in &e.spectral {
        rows.entry(&sp.name)
            .or_insert((&sp.class, None, None, None))
            .2 = Some(sp);
    }
    for g in &e.geodesic {
        rows.entry(&g.name)
            .or_insert((&g.class, None, None, None))
            .3 = Some(g);
    }
    for (name, (class, q, sp, g)) in rows {
        let quality = q.map_or(empty_cells(QUALITY_COLUMNS), quality_cells);
        t.row(
            &[name, class],
            &[&quality, &spectral_cells(sp), &geodesic_cells(g)],
        );
    }
    t.into_string()
}

fn classes_csv(classes: &[ClassQuality], spectral: &[ClassSpectral]) -> String {
    let mut t = Table::new(&format!(
        "class,shapes,{CLASS_QUALITY_COLUMNS},{CLASS_SPECTRAL_COLUMNS}"
    ));
    let offsets: BTreeMap<&str, &ClassSpectral> =
        spectral.iter().map(|c| (c.name.as_str(), c)).collect();
    let offsets_cells = |name: &str| {
        offsets
            .get(name)
            .map_or(empty_cells(CLASS_SPECTRAL_COLUMNS), |c| {
                format!(
                    "{:.9e},{:.9e},{:.9e},{:.9e},{:.9e}",
                    c.d[0], c.d1_floored, c.d[1], c.d[2], c.d[3]
                )
            })
    };
    for c in classes {
        let ratio = c.shared_edge_ratio.as_ref().map_or(",,".to_string(), |r| {
            format!("{:.6},{:.6},{:.6}", r.mean, r.min, r.max)
        });
        let numbers = format!(
            "{},{},{},{},{},{:.3},{},{},{:.3},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{},{ratio},{}",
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
            c.topology_kept,
            offsets_cells(&c.name)
        );
        t.row(&[&c.name], &[&numbers]);
    }
    // Classes with spectral results only.
    let empty = empty_cells(CLASS_QUALITY_COLUMNS);
    for c in spectral
        .iter()
        .filter(|c| !classes.iter().any(|d| d.name == c.name))
    {
        let numbers = format!("{},{empty},{}", c.shapes, offsets_cells(&c.name));
        t.row(&[&c.name], &[&numbers]);
    }
    t.into_string()
}

fn fmaps_csv(rows: &[FmapRow]) -> String {
    let mut t = Table::new("dataset,m1,m2,k,comm,orth");
    for r in rows {
        let numbers = format!("{},{:.9e},{:.9e}", r.k, r.comm, r.orth);
        t.row(&[&r.dataset, &r.m1, &r.m2], &[&numbers]);
    }
    t.into_string()
}

/// (min, median, max) of a sample.
fn spread(mut v: Vec<f64>) -> Option<(f64, f64, f64)> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let median = if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    };
    Some((v[0], median, v[n - 1]))
}

fn summary_md(e: &Evaluation, figures: &[Figure], eigen: &EigenSettings) -> String {
    let (shapes, classes, failures) = (&e.shapes, &e.classes, &e.failures);
    let mut s = String::new();
    let kept = shapes.iter().filter(|q| q.topology_kept()).count();
    let _ = writeln!(s, "# Mesh quality of the remeshed dataset\n");
    if !e.track.is_paper() {
        let _ = writeln!(
            s,
            "Built on the challenge track `{}` (docs/tracks.md).\n",
            e.track
        );
    }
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
        // The per-pose sizes of a track that changes them, as factors of the original's.
        let factors = if e.track.is_paper() || c.original_vertices == 0 {
            String::new()
        } else {
            let f = |v: usize| v as f64 / c.original_vertices as f64;
            format!(
                " (×{:.2}–×{:.2})",
                f(c.remesh_vertices.0),
                f(c.remesh_vertices.1)
            )
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} / {} | {}–{}{factors} | {}–{} | {:.2e} ({:.2e}) | {:.2e} | {:.2e} | {ratio} | {}/{} |",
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
    spectral_md(&mut s, e, eigen);
    geodesic_md(&mut s, e);
    let _ = writeln!(s, "\n## Figures\n");
    for (file, caption) in figures {
        let _ = writeln!(
            s,
            "**{caption}** ([SVG]({file}.svg))\n\n![{caption}]({file}.png)\n"
        );
    }
    let _ = writeln!(
        s,
        "## Files\n\n- `quality.csv`: one row per shape (all columns above, one-sided distances, \
         spectral offsets D1–D4 and the area ratio too).\n- `classes.csv`: per-class aggregates.\n\
         - `fmaps.csv`: per ordered pair (m1, m2), dataset (tosca, taco) and k: the ground-truth \
         functional map's commutativity `comm` and orthogonality `orth`.\n"
    );
    if !failures.is_empty() {
        let _ = writeln!(s, "## Failures\n");
        for (n, e) in failures {
            let _ = writeln!(s, "- {n}: {e}");
        }
    }
    s
}

/// The spectral sections of the summary (Fig. 5 and Fig. 7 tables), when there are results.
fn spectral_md(s: &mut String, e: &Evaluation, eigen: &EigenSettings) {
    if e.spectral_classes.is_empty() && e.fmaps.is_empty() {
        return;
    }
    let mass = match eigen.mass {
        MassKind::Lumped => "lumped (barycentric)",
        MassKind::Consistent => "consistent (linear FEM)",
    };
    let _ = writeln!(
        s,
        "\n## Spectra\n\nCotangent stiffness, {mass} mass, natural boundary conditions; the {} \
         smallest eigenpairs of W φ = λ M φ, original and remesh both in units of the original's \
         total area. Offsets f_i = λ_i − λ_{{i−1}}, i = 1…{}: D1 = mean |f̂_i − f_i|/f_i (Fig. 5), \
         D2 = ‖f̂ − f‖₂/‖f‖₂, D3 = ‖f̂ − f‖₁/‖f‖₁, D4 = mean |f̂_i − f_i|/((f_i + f̂_i)/2).\n",
        eigen.k,
        eigen.k - 1
    );
    let records: Vec<_> = e
        .spectral
        .iter()
        .flat_map(|sp| [&sp.original, &sp.remesh])
        .collect();
    if !records.is_empty() {
        let worst = |f: fn(&crate::spectral::EigenChecks) -> f64| {
            records.iter().map(|r| f(&r.checks)).fold(0.0, f64::max)
        };
        let degenerate: usize = records.iter().map(|r| r.checks.degenerate_faces).sum();
        let _ = writeln!(
            s,
            "Solver checks over the {} eigenbases: max |ΦᵀMΦ − I| = {:.1e}, max relative residual \
             {:.1e}, no eigenvalue missed (Sylvester inertia), {degenerate} degenerate faces.\n",
            records.len(),
            worst(|c| c.orthonormality_error),
            worst(|c| c.relative_residual)
        );
    }
    let repeated: usize = e.spectral.iter().map(|sp| sp.offsets.repeated).sum();
    if repeated > 0 || e.spectral.iter().any(|sp| sp.offsets.d1 > 1.0) {
        let _ = writeln!(
            s,
            "**Note:** D1 divides by each offset, so near-repeated eigenvalues of a symmetric \
             original (tiny f_i) dominate it; its robust variant, D1 floored, divides by at \
             least a tenth of the mean offset, and D2 and D3 do not divide by single offsets. \
             {repeated} offsets of exactly repeated eigenvalues (f_i ≤ 1e-6 × mean f) are left \
             out of D1 and D4 (`offsets_repeated` in quality.csv).\n"
        );
    }
    if !e.spectral_classes.is_empty() {
        let _ = writeln!(
            s,
            "| class | shapes | D1 mean [min, max] | D1 floored | D2 | D3 | D4 |"
        );
        let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|---:|");
        for c in &e.spectral_classes {
            let _ = writeln!(
                s,
                "| {} | {} | {:.3} [{:.3}, {:.3}] | {:.3} | {:.3} | {:.3} | {:.3} |",
                c.name, c.shapes, c.d[0], c.d1_min, c.d1_max, c.d1_floored, c.d[1], c.d[2], c.d[3]
            );
        }
    }
    if !e.fmaps.is_empty() {
        let _ = writeln!(
            s,
            "\n### Ground-truth functional maps (Fig. 7)\n\nC = Φ₂ᵀ M₂ Φ₁[T] for every ordered \
             same-class pair (M1, M2): TOSCA with T = identity between the originals, TACO with \
             T = π_M̂2M̂1 (`pairs/M2/M1.txt`); Frobenius norms. Median [min, max] over the ordered \
             pairs:\n"
        );
        let _ = writeln!(
            s,
            "| k | pairs | comm TOSCA | comm TACO | orth TOSCA | orth TACO |"
        );
        let _ = writeln!(s, "|---:|---:|---:|---:|---:|---:|");
        let cell = |dataset: &str, k: usize, f: fn(&FmapRow) -> f64| {
            spread(
                e.fmaps
                    .iter()
                    .filter(|r| r.dataset == dataset && r.k == k)
                    .map(f)
                    .collect(),
            )
            .map_or("–".to_string(), |(lo, med, hi)| {
                format!("{} [{}, {}]", sig(med), sig(lo), sig(hi))
            })
        };
        for k in FMAP_KS {
            let pairs = e
                .fmaps
                .iter()
                .filter(|r| r.dataset == "taco" && r.k == k)
                .count();
            let _ = writeln!(
                s,
                "| {k} | {pairs} | {} | {} | {} | {} |",
                cell("tosca", k, |r| r.comm),
                cell("taco", k, |r| r.comm),
                cell("tosca", k, |r| r.orth),
                cell("taco", k, |r| r.orth)
            );
        }
    }
}

/// The geodesic section of the summary (Fig. 6), when there are results.
fn geodesic_md(s: &mut String, e: &Evaluation) {
    if e.geodesic.is_empty() {
        return;
    }
    let worst = e
        .geodesic
        .iter()
        .max_by(|a, b| a.distortion.total_cmp(&b.distortion))
        .expect("non-empty");
    let below = e
        .geodesic
        .iter()
        .filter(|g| g.distortion < PAPER_DISTORTION_BOUND)
        .count();
    let _ = writeln!(
        s,
        "\n## Geodesic distortion (Fig. 6)\n\nEq. 4: the mean over all ordered pairs of FPS \
         samples (s_i, s_j) of M of |d_M(s_i, s_j) − d_M̂(π(s_i), π(s_j))| / δ_M, π = π_MM̂, \
         δ_M the largest sample distance; heat-method distances on the intrinsic Delaunay \
         triangulation with t = (2·h_rms)²; samples: min(5000, |V|) unless `--geodesic-samples`. \
         {below} of {} shapes are below the paper's 2.2 %; the largest is {} ({:.3} %).\n",
        e.geodesic.len(),
        worst.name,
        100.0 * worst.distortion
    );
    let _ = writeln!(s, "| class | shapes | distortion mean [min, max] (%) |");
    let _ = writeln!(s, "|---|---:|---:|");
    for (c, (n, mean, lo, hi)) in geodesic_classes(e) {
        let _ = writeln!(
            s,
            "| {c} | {n} | {:.3} [{:.3}, {:.3}] |",
            100.0 * mean,
            100.0 * lo,
            100.0 * hi
        );
    }
}

/// Three significant digits (no exponent).
fn sig(x: f64) -> String {
    let magnitude = if x == 0.0 {
        0
    } else {
        x.abs().log10().floor() as i32
    };
    let decimals = (2 - magnitude).max(0) as usize;
    format!("{x:.decimals$}")
}

/// Writes `quality.csv`, `classes.csv`, `fmaps.csv` and `summary.md` into `dir`.
pub fn write(dir: &Path, e: &Evaluation, figures: &[Figure], eigen: &EigenSettings) -> Result<()> {
    write_atomic(&dir.join("quality.csv"), quality_csv(e).as_bytes())?;
    write_atomic(
        &dir.join("classes.csv"),
        classes_csv(&e.classes, &e.spectral_classes).as_bytes(),
    )?;
    write_atomic(&dir.join("fmaps.csv"), fmaps_csv(&e.fmaps).as_bytes())?;
    // Keep the sections `taco bench` and the pictures wrote.
    let path = dir.join("summary.md");
    let old = std::fs::read_to_string(&path).unwrap_or_default();
    let mut text = summary_md(e, figures, eigen);
    for section in [MATCHING, TRACKS, PICTURES] {
        if let Some(kept) = section.of(&old) {
            text = section.splice(&text, kept);
        }
    }
    write_atomic(&path, text.as_bytes())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A class with spectral results only (`taco eval --metrics spectral`) gets a row as
    /// wide as the header, its distance cells empty.
    #[test]
    fn a_spectral_only_class_fills_the_distance_cells_with_empties() {
        let spectral = ClassSpectral {
            name: "wolf".into(),
            shapes: 3,
            d: [0.5, 0.25, 0.125, 0.0625],
            d1_floored: 0.375,
            d1_min: 0.1,
            d1_max: 0.9,
        };
        let text = classes_csv(&[], &[spectral]);
        let lines: Vec<Vec<&str>> = text.lines().map(|l| l.split(',').collect()).collect();
        assert_eq!(lines.len(), 2, "{text}");
        assert_eq!(lines[0].len(), lines[1].len(), "{text}");
        let cell = |name: &str| lines[1][lines[0].iter().position(|h| *h == name).unwrap()];
        assert_eq!(
            (
                cell("class"),
                cell("shapes"),
                cell("V"),
                cell("shared_edge_ratio_max")
            ),
            ("wolf", "3", "", "")
        );
        assert_eq!(cell("offsets_d1_mean"), "5.000000000e-1");
        assert_eq!(cell("offsets_d1_floored_mean"), "3.750000000e-1");
        assert_eq!(cell("offsets_d4_mean"), "6.250000000e-2");
    }
}
