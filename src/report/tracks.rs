//! The tracks table (`taco report OUT --tracks DIR…`, `docs/tracks.md`): the Table 1 of
//! the build in OUT beside those of other builds of the same dataset (the challenge
//! tracks), each track on the pairs it scored with TOSCA's and OUT's TACO on the same
//! pairs beside it, so that a pair subset's bias shows, and the evidence for each build's
//! ground truth (its manifest and `taco eval` cache). Written as `tracks.csv`,
//! `tracks.md` (also the "Tracks" section of `summary.md`) and Fig. 8 per track
//! (`tracks_curves.svg`/`.png`, one panel per track).

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::Path;

use anyhow::Result;
use plotters::prelude::*;

use super::bench::{draw_curves, mean, methods_in_table_order, Mean};
use super::csv::Table;
use super::figures::{fonts, plot_err, remove_figure, save_sized};
use super::TRACKS;
use crate::bench::PairScore;
use crate::eval::geodesic::PAPER_DISTORTION_BOUND;
use crate::eval::Evaluation;
use crate::io::write_atomic;
use crate::manifest::Manifest;
use crate::store::folder::Dataset;

/// One build's scores, as `taco bench` cached them, and what it says of its ground truth.
pub struct TrackScores {
    /// The build's track (`paper`, `strong`, …), or the name the caller gives it.
    pub name: String,
    /// The dataset whose scores are the track's: TACO, or PARTIAL on the `partial` track,
    /// POINTS on `pointcloud` (the base build's own column is its TACO's).
    pub dataset: Dataset,
    /// Empty for a track not yet scored (its columns show —, its ground truth is shown).
    pub scores: Vec<PairScore>,
    pub truth: TrackTruth,
}

/// The evidence for a build's ground truth: its manifest's counts, and what its
/// `taco eval` cached (each `None` when that stage was not run).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TrackTruth {
    /// Shapes built, and the build's failures (shapes, classes or pairs).
    pub built: usize,
    pub failures: usize,
    /// Vertices of what the methods get (the remesh, or the part or cloud of `partial` and
    /// `pointcloud`) over the original's, least and greatest over the shapes.
    pub size_factor: Option<(f64, f64)>,
    /// Hausdorff distance to the original surface over its bbox diagonal, mean and max over
    /// the shapes (the distances stage: the remesh's, or the noisy mesh's on `noise`).
    pub hausdorff: Option<(f64, f64)>,
    /// Eq. 4 of π_MM̂ (the geodesic stage).
    pub distortion: Option<Distortion>,
}

/// Eq. 4 over the shapes the geodesic stage evaluated: mean and max as fractions of δ_M,
/// how many are below [`PAPER_DISTORTION_BOUND`], and how many were evaluated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Distortion {
    pub mean: f64,
    pub max: f64,
    pub within_bound: usize,
    pub shapes: usize,
}

/// Mean and max of `values` (`None` when empty).
fn mean_max(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (n, sum, max) = values.fold((0usize, 0.0, f64::NEG_INFINITY), |(n, s, m), v| {
        (n + 1, s + v, m.max(v))
    });
    (n > 0).then(|| (sum / n as f64, max))
}

impl TrackTruth {
    /// From a build's manifest and, where it has one, its cached evaluation.
    pub fn new(manifest: &Manifest, evaluation: Option<&Evaluation>) -> TrackTruth {
        let factors: Vec<f64> = manifest
            .shapes
            .iter()
            .filter(|s| s.vertices > 0)
            .map(|s| s.data_vertices.unwrap_or(s.remesh_vertices) as f64 / s.vertices as f64)
            .collect();
        let size_factor = (!factors.is_empty()).then(|| {
            factors
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &f| {
                    (lo.min(f), hi.max(f))
                })
        });
        let hausdorff =
            evaluation.and_then(|e| mean_max(e.shapes.iter().map(|q| q.hausdorff_rel_diag)));
        let distortion = evaluation.and_then(|e| {
            let (mean, max) = mean_max(e.geodesic.iter().map(|g| g.distortion))?;
            Some(Distortion {
                mean,
                max,
                within_bound: e
                    .geodesic
                    .iter()
                    .filter(|g| g.distortion < PAPER_DISTORTION_BOUND)
                    .count(),
                shapes: e.geodesic.len(),
            })
        });
        TrackTruth {
            built: manifest.shapes.len(),
            failures: manifest.failures.len(),
            size_factor,
            hausdorff,
            distortion,
        }
    }
}

/// The ground-truth table of `tracks.md`: a row per build.
fn truth_markdown(builds: &[&TrackScores]) -> String {
    let mut s = String::new();
    writeln!(
        s,
        "\nGround truth per track (each build's manifest and `taco eval` cache; — where that \
         stage was not run): vertices of what the methods get over the original's, Hausdorff \
         distance to the original surface over its bbox diagonal, and eq. 4's distortion of \
         π_MM̂ over δ_M against the paper's bound, with the shapes below it of those evaluated.\n"
    )
    .expect("write");
    let bound = 100.0 * PAPER_DISTORTION_BOUND;
    writeln!(
        s,
        "| track | shapes built | failures | vertices / original's | Hausdorff / diag mean (max) | distortion mean (max) | below {bound:.1} % / evaluated |"
    )
    .expect("write");
    writeln!(s, "|---|---|---|---|---|---|---|").expect("write");
    for b in builds {
        let t = &b.truth;
        let sizes = t
            .size_factor
            .map_or("—".into(), |(lo, hi)| format!("×{lo:.2}–×{hi:.2}"));
        let hausdorff = t.hausdorff.map_or("—".into(), |(mean, max)| {
            format!("{mean:.2e} ({max:.2e})")
        });
        let (distortion, within) = t.distortion.map_or(("—".into(), "—".into()), |d| {
            (
                format!("{:.3} % ({:.3} %)", 100.0 * d.mean, 100.0 * d.max),
                format!("{}/{}", d.within_bound, d.shapes),
            )
        });
        writeln!(
            s,
            "| {} | {} | {} | {sizes} | {hausdorff} | {distortion} | {within} |",
            b.name, t.built, t.failures
        )
        .expect("write");
    }
    s
}

/// A pair of one method: (method, source, target).
type MethodPair = (String, String, String);

fn key(r: &PairScore) -> MethodPair {
    (r.method.clone(), r.source.clone(), r.target.clone())
}

/// The pairs `method` scored on `dataset`.
fn pairs_of(scores: &[PairScore], dataset: Dataset, method: &str) -> BTreeSet<MethodPair> {
    scores
        .iter()
        .filter(|r| r.dataset == dataset && r.method == method)
        .map(key)
        .collect()
}

/// The mean of `dataset`'s rows of `scores` for `method`, over the pairs in `only`
/// (all of them when `None`); `None` when there is no such row.
fn mean_on(
    scores: &[PairScore],
    dataset: Dataset,
    method: &str,
    only: Option<&BTreeSet<MethodPair>>,
) -> Option<Mean> {
    let rows: Vec<&PairScore> = scores
        .iter()
        .filter(|r| r.dataset == dataset && r.method == method)
        .filter(|r| only.map_or(true, |o| o.contains(&key(r))))
        .collect();
    (!rows.is_empty()).then(|| mean(rows.into_iter()))
}

fn cell(x: Option<&Mean>) -> String {
    x.map(|v| format!("{:.2} / {:.2}", 100.0 * v.age, v.auc))
        .unwrap_or("—".into())
}

fn ratio(a: Option<&Mean>, b: Option<&Mean>) -> String {
    match (a, b) {
        (Some(a), Some(b)) if b.age > 0.0 => format!("{:.3}", a.age / b.age),
        _ => "—".into(),
    }
}

/// Per method and track: TOSCA's, the base build's and the track's TACO means, the first
/// two on the track's pairs (their count is `this.pairs`).
struct Row {
    method: String,
    track: String,
    tosca: Option<Mean>,
    base: Option<Mean>,
    this: Mean,
}

fn rows(base: &TrackScores, tracks: &[TrackScores]) -> Vec<Row> {
    let names: BTreeSet<&str> = std::iter::once(base)
        .chain(tracks)
        .flat_map(|t| t.scores.iter().map(|r| r.method.as_str()))
        .collect();
    let mut out = Vec::new();
    for method in methods_in_table_order(names) {
        for t in std::iter::once(base).chain(tracks) {
            let Some(this) = mean_on(&t.scores, t.dataset, method, None) else {
                continue;
            };
            let pairs = pairs_of(&t.scores, t.dataset, method);
            out.push(Row {
                method: method.to_string(),
                track: t.name.clone(),
                tosca: mean_on(&base.scores, Dataset::Tosca, method, Some(&pairs)),
                base: mean_on(&base.scores, Dataset::Taco, method, Some(&pairs)),
                this,
            });
        }
    }
    out
}

/// `tracks.md`: the wide table (rows methods; columns TOSCA, the base, MIXED, each track,
/// cells AGE ×10⁻² / AUC and the ratio to TOSCA on the same pairs), the ground truth per
/// build, and the long table.
fn markdown(base: &TrackScores, tracks: &[TrackScores], rows: &[Row]) -> String {
    let mut s = String::new();
    writeln!(s, "## Tracks\n").expect("write");
    writeln!(
        s,
        "AGE ×10⁻² / AUC per method and track (taco's docs/tracks.md), \
         in brackets the track's AGE over TOSCA's on the same pairs. TOSCA, `{}` and MIXED are \
         the base build's; a track scored on a pair subset is compared with TOSCA on that subset.\n",
        base.name
    )
    .expect("write");
    let mixed = base.scores.iter().any(|r| r.dataset == Dataset::Mixed);
    let mut head = format!("| method | TOSCA | {}", base.name);
    if mixed {
        head += " | MIXED";
    }
    for t in tracks {
        head += &format!(" | {}", t.name);
    }
    writeln!(s, "{head} |").expect("write");
    let columns = 3 + usize::from(mixed) + tracks.len();
    writeln!(s, "|{}", "---|".repeat(columns)).expect("write");
    let methods: Vec<&String> = {
        let mut m: Vec<&String> = rows.iter().map(|r| &r.method).collect();
        m.dedup();
        m
    };
    for method in methods {
        let find = |track: &str| {
            rows.iter()
                .find(|r| &r.method == method && r.track == track)
        };
        let tosca_all = mean_on(&base.scores, Dataset::Tosca, method, None);
        let with_ratio = |x: Option<&Mean>, tosca: Option<&Mean>| match x {
            Some(_) => format!("{} ({})", cell(x), ratio(x, tosca)),
            None => "—".into(),
        };
        let own = find(&base.name);
        let mut line = format!(
            "| {method} | {} | {}",
            cell(tosca_all.as_ref()),
            with_ratio(own.map(|r| &r.this), own.and_then(|r| r.tosca.as_ref()))
        );
        if mixed {
            let x = mean_on(&base.scores, Dataset::Mixed, method, None);
            let pairs = pairs_of(&base.scores, Dataset::Mixed, method);
            let tosca = mean_on(&base.scores, Dataset::Tosca, method, Some(&pairs));
            line += &format!(" | {}", with_ratio(x.as_ref(), tosca.as_ref()));
        }
        for t in tracks {
            let r = find(&t.name);
            line += &format!(
                " | {}",
                with_ratio(r.map(|r| &r.this), r.and_then(|r| r.tosca.as_ref()))
            );
        }
        writeln!(s, "{line} |").expect("write");
    }
    let builds: Vec<&TrackScores> = std::iter::once(base).chain(tracks).collect();
    s += &truth_markdown(&builds);
    if rows.is_empty() {
        writeln!(
            s,
            "\nNo build is scored yet: `taco bench` on a build gives its column, the long table \
             and its Fig. 8 panel."
        )
        .expect("write");
        return s;
    }
    writeln!(
        s,
        "\nOn each track's pairs (the subset's bias: compare the TOSCA column with Table 1's):\n"
    )
    .expect("write");
    writeln!(
        s,
        "| method | track | pairs | TOSCA | {0} | track | track / TOSCA | track / {0} |",
        base.name
    )
    .expect("write");
    writeln!(s, "|---|---|---|---|---|---|---|---|").expect("write");
    for r in rows {
        writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            r.method,
            r.track,
            r.this.pairs,
            cell(r.tosca.as_ref()),
            cell(r.base.as_ref()),
            cell(Some(&r.this)),
            ratio(Some(&r.this), r.tosca.as_ref()),
            ratio(Some(&r.this), r.base.as_ref()),
        )
        .expect("write");
    }
    writeln!(
        s,
        "\n![Fig. 8 per track](tracks_curves.svg)\n\nFig. 8 per track: mean accuracy curves on \
         each track's pairs, TOSCA (solid) vs the track (dashed), per method."
    )
    .expect("write");
    s
}

fn csv(rows: &[Row]) -> String {
    let mut t =
        Table::new("method,track,pairs,tosca_age,tosca_auc,base_age,base_auc,track_age,track_auc");
    let pair = |x: Option<&Mean>| {
        x.map(|v| format!("{:.6e},{:.4}", v.age, v.auc))
            .unwrap_or(",".into())
    };
    for r in rows {
        let numbers = format!(
            "{},{},{},{}",
            r.this.pairs,
            pair(r.tosca.as_ref()),
            pair(r.base.as_ref()),
            pair(Some(&r.this))
        );
        t.row(&[&r.method, &r.track], &[&numbers]);
    }
    t.into_string()
}

/// Rows and columns of `n` panels: at most three in a row.
fn grid(n: usize) -> (usize, usize) {
    let columns = n.clamp(1, 3);
    (n.max(1).div_ceil(columns), columns)
}

/// One Fig. 8 panel per track, three in a row.
fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    tracks: &[String],
    rows: &[Row],
) -> Result<()> {
    root.fill(&WHITE).map_err(plot_err)?;
    let (rows_of_panels, columns) = grid(tracks.len());
    let panels = root.split_evenly((rows_of_panels, columns));
    for (panel, track) in panels.iter().zip(tracks) {
        let mut m = BTreeMap::new();
        for r in rows.iter().filter(|r| &r.track == track) {
            if let Some(t) = &r.tosca {
                m.insert((r.method.clone(), Dataset::Tosca, "all".into()), t.clone());
            }
            m.insert(
                (r.method.clone(), Dataset::Taco, "all".into()),
                r.this.clone(),
            );
        }
        let caption = if m.keys().any(|(_, d, _)| *d == Dataset::Tosca) {
            format!("Fig. 8, {track}: TOSCA (solid) vs {track} (dashed)")
        } else {
            format!("Fig. 8, {track} (dashed; TOSCA not scored)")
        };
        draw_curves(
            panel,
            &m,
            &caption,
            &[(Dataset::Tosca, "TOSCA"), (Dataset::Taco, track)],
        )?;
    }
    root.present().map_err(plot_err)?;
    Ok(())
}

/// Writes the tracks table and figure into `dir` and the "Tracks" section of its
/// `summary.md`; returns the Markdown.
pub fn write(dir: &Path, base: &TrackScores, tracks: &[TrackScores]) -> Result<String> {
    let rows = rows(base, tracks);
    write_atomic(&dir.join("tracks.csv"), csv(&rows).as_bytes())?;
    // A panel per build with scores (a track not yet scored has none).
    let names: Vec<String> = std::iter::once(base)
        .chain(tracks)
        .map(|t| t.name.clone())
        .filter(|n| rows.iter().any(|r| &r.track == n))
        .collect();
    if names.is_empty() {
        // Nothing to draw: no stale figure of an earlier run either.
        remove_figure(dir, "tracks_curves")?;
    } else {
        fonts()?;
        let (panel_rows, columns) = grid(names.len());
        save_sized(
            dir,
            "tracks_curves",
            (640 * columns as u32, 480 * panel_rows as u32),
            |r| draw(r, &names, &rows),
            |r| draw(r, &names, &rows),
        )?;
    }
    let md = markdown(base, tracks, &rows);
    write_atomic(&dir.join("tracks.md"), md.as_bytes())?;
    TRACKS.write(dir, &md)?;
    Ok(md)
}
