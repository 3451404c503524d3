//! The tracks table (`taco report OUT --tracks DIR…`, `docs/tracks.md`): the Table 1 of
//! the build in OUT beside those of other builds of the same dataset (the challenge
//! tracks) and of OUT's MIXED, each compared with OUT's TOSCA and TACO on the pairs they
//! all scored, so that a pair subset's bias shows, and the evidence for each build's
//! ground truth (its manifest and `taco eval` cache). Written as `tracks.csv`,
//! `tracks.md` (also the "Tracks" section of `summary.md`) and Fig. 8
//! (`tracks_curves.svg`/`.png`, one panel per compared column).

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::Path;

use anyhow::Result;
use plotters::prelude::*;

use super::bench::{draw_curves, mean_on, methods_in_table_order, pairs_of, Mean, MethodPair};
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

fn cell(x: Option<&Mean>) -> String {
    x.map(|v| format!("{:.2} / {:.2}", 100.0 * v.age, v.auc))
        .unwrap_or("—".into())
}

/// AGE of `a` over `b`'s (— without `b`, or where it is 0).
fn ratio(a: &Mean, b: Option<&Mean>) -> String {
    match b {
        Some(b) if b.age > 0.0 => format!("{:.3}", a.age / b.age),
        _ => "—".into(),
    }
}

/// One method on one compared column (a track, the base build's TACO or its MIXED): the
/// column's means and TOSCA's and the base build's TACO means, all three on the same
/// pairs: those the column, TOSCA and the base's TACO all scored (`this.pairs` of them;
/// the column's own when TOSCA scored none of them, then without TOSCA), so that no ratio
/// divides means over different pairs.
struct Row {
    method: String,
    /// The column's name: a track's, the base's, or [`MIXED`].
    track: String,
    tosca: Option<Mean>,
    base: Option<Mean>,
    this: Mean,
    /// Pairs the column scored, more than `this.pairs` where the others scored only some
    /// of them (a base matched on a sample, the track on all pairs).
    scored: usize,
}

impl Row {
    /// Whether the row is on fewer pairs than its column scored.
    fn on_subset(&self) -> bool {
        self.this.pairs < self.scored
    }

    /// The pair count: `61`, or `61 of 414` on a subset.
    fn pairs_cell(&self) -> String {
        if self.on_subset() {
            format!("{} of {}", self.this.pairs, self.scored)
        } else {
            self.this.pairs.to_string()
        }
    }
}

/// The column name of the base build's MIXED pairs (original A → remesh B̂); no track may
/// take it.
pub const MIXED: &str = "MIXED";

/// A column compared with TOSCA: its name, the scores it is in, and its dataset there.
struct Column<'a> {
    name: &'a str,
    scores: &'a [PairScore],
    dataset: Dataset,
}

/// The compared columns, in table order: the base build's TACO, its MIXED (when it scored
/// any), each track's dataset.
fn columns<'a>(base: &'a TrackScores, tracks: &'a [TrackScores]) -> Vec<Column<'a>> {
    let column = |t: &'a TrackScores| Column {
        name: &t.name,
        scores: &t.scores,
        dataset: t.dataset,
    };
    let mut out = vec![column(base)];
    if base.scores.iter().any(|r| r.dataset == Dataset::Mixed) {
        out.push(Column {
            name: MIXED,
            scores: &base.scores,
            dataset: Dataset::Mixed,
        });
    }
    out.extend(tracks.iter().map(column));
    out
}

fn rows(base: &TrackScores, tracks: &[TrackScores]) -> Vec<Row> {
    let names: BTreeSet<&str> = std::iter::once(base)
        .chain(tracks)
        .flat_map(|t| t.scores.iter().map(|r| r.method.as_str()))
        .collect();
    let columns = columns(base, tracks);
    let mut out = Vec::new();
    for method in methods_in_table_order(names) {
        let tosca_pairs = pairs_of(&base.scores, Dataset::Tosca, method, None);
        let base_pairs = pairs_of(&base.scores, Dataset::Taco, method, None);
        for c in &columns {
            let own = pairs_of(c.scores, c.dataset, method, None);
            let mut common: BTreeSet<MethodPair> =
                own.intersection(&tosca_pairs).cloned().collect();
            if !base_pairs.is_empty() {
                common.retain(|p| base_pairs.contains(p));
            }
            let on = if common.is_empty() { &own } else { &common };
            let Some(this) = mean_on(c.scores, c.dataset, method, Some(on)) else {
                continue;
            };
            out.push(Row {
                method: method.to_string(),
                track: c.name.to_string(),
                tosca: mean_on(&base.scores, Dataset::Tosca, method, Some(on)),
                base: mean_on(&base.scores, Dataset::Taco, method, Some(on)),
                this,
                scored: own.len(),
            });
        }
    }
    out
}

/// The first words of `tracks.md`'s long table, where `taco report` stops printing.
pub const LONG_TABLE_INTRO: &str = "On each track's compared pairs";

/// `tracks.md`: the wide table (rows methods; columns TOSCA, the base, MIXED, each track,
/// cells AGE ×10⁻² / AUC and the ratio to TOSCA on the same pairs), the ground truth per
/// build, and the long table.
fn markdown(base: &TrackScores, tracks: &[TrackScores], rows: &[Row]) -> String {
    let mut s = String::new();
    writeln!(s, "## Tracks\n").expect("write");
    writeln!(
        s,
        "AGE ×10⁻² / AUC per method and track (taco's docs/tracks.md), \
         in brackets the track's AGE over TOSCA's. TOSCA, `{}` and MIXED are the base \
         build's. Each cell is on the pairs that its track, TOSCA and `{}` all scored: a \
         track scored on a pair subset is compared with TOSCA on that subset, and one scored \
         on more pairs than TOSCA is compared on TOSCA's, its cell saying so (\"on N of M \
         pairs\"; its own Table 1 has all of them).\n",
        base.name, base.name
    )
    .expect("write");
    let columns = columns(base, tracks);
    let mut head = "| method | TOSCA".to_string();
    for c in &columns {
        head += &format!(" | {}", c.name);
    }
    writeln!(s, "{head} |").expect("write");
    writeln!(s, "|{}", "---|".repeat(2 + columns.len())).expect("write");
    let methods: Vec<&String> = {
        let mut m: Vec<&String> = rows.iter().map(|r| &r.method).collect();
        m.dedup();
        m
    };
    for method in methods {
        let tosca_all = mean_on(&base.scores, Dataset::Tosca, method, None);
        let mut line = format!("| {method} | {}", cell(tosca_all.as_ref()));
        for c in &columns {
            let row = rows
                .iter()
                .find(|r| &r.method == method && r.track == c.name);
            let shown = match row {
                None => "—".to_string(),
                Some(r) => {
                    let value = format!(
                        "{} ({})",
                        cell(Some(&r.this)),
                        ratio(&r.this, r.tosca.as_ref())
                    );
                    if r.on_subset() {
                        format!("{value}, on {} pairs", r.pairs_cell())
                    } else {
                        value
                    }
                }
            };
            line += &format!(" | {shown}");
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
        "\n{LONG_TABLE_INTRO} (the subset's bias: compare the TOSCA column with Table 1's):\n"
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
            r.pairs_cell(),
            cell(r.tosca.as_ref()),
            cell(r.base.as_ref()),
            cell(Some(&r.this)),
            ratio(&r.this, r.tosca.as_ref()),
            ratio(&r.this, r.base.as_ref()),
        )
        .expect("write");
    }
    writeln!(
        s,
        "\n![Fig. 8 per track](tracks_curves.svg)\n\nFig. 8 per track: mean accuracy curves on \
         the pairs of each row above, TOSCA (solid) vs the track (dashed), per method."
    )
    .expect("write");
    s
}

fn csv(rows: &[Row]) -> String {
    let mut t = Table::new(
        "method,track,pairs,scored,tosca_age,tosca_auc,base_age,base_auc,track_age,track_auc",
    );
    let pair = |x: Option<&Mean>| {
        x.map(|v| format!("{:.6e},{:.4}", v.age, v.auc))
            .unwrap_or(",".into())
    };
    for r in rows {
        let numbers = format!(
            "{},{},{},{},{}",
            r.this.pairs,
            r.scored,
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

/// One Fig. 8 panel per compared column (`panels`: their names), three in a row.
fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    panels: &[String],
    rows: &[Row],
) -> Result<()> {
    root.fill(&WHITE).map_err(plot_err)?;
    let (rows_of_panels, columns) = grid(panels.len());
    let areas = root.split_evenly((rows_of_panels, columns));
    for (panel, track) in areas.iter().zip(panels) {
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
    // A panel per column with scores (a track not yet scored has none).
    let panels: Vec<String> = columns(base, tracks)
        .into_iter()
        .map(|c| c.name.to_string())
        .filter(|n| rows.iter().any(|r| &r.track == n))
        .collect();
    if panels.is_empty() {
        // Nothing to draw: no stale figure of an earlier run either.
        remove_figure(dir, "tracks_curves")?;
    } else {
        fonts()?;
        let (panel_rows, columns) = grid(panels.len());
        save_sized(
            dir,
            "tracks_curves",
            (640 * columns as u32, 480 * panel_rows as u32),
            |r| draw(r, &panels, &rows),
            |r| draw(r, &panels, &rows),
        )?;
    }
    let md = markdown(base, tracks, &rows);
    write_atomic(&dir.join("tracks.md"), md.as_bytes())?;
    TRACKS.write(dir, &md)?;
    Ok(md)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::bench::test_score as score;

    fn build(name: &str, dataset: Dataset, scores: Vec<PairScore>) -> TrackScores {
        TrackScores {
            name: name.into(),
            dataset,
            scores,
            truth: TrackTruth::default(),
        }
    }

    /// A base scored on 2 pairs (TOSCA AGE 1 and 3, TACO 2 and 4, MIXED on all 4 pairs),
    /// a track on 4 (AGE 10, 20, 30, 40) and one on 2 pairs TOSCA lacks: every ratio is
    /// over the pairs shared with TOSCA, and the last track has its own means, no ratio.
    #[test]
    fn a_track_on_more_pairs_than_tosca_is_compared_on_the_shared_ones() {
        let mut base_scores = vec![
            score("fmaps", Dataset::Tosca, 0, 1.0),
            score("fmaps", Dataset::Tosca, 1, 3.0),
            score("fmaps", Dataset::Taco, 0, 2.0),
            score("fmaps", Dataset::Taco, 1, 4.0),
        ];
        base_scores.extend((0..4).map(|p| score("fmaps", Dataset::Mixed, p, 5.0 + p as f64)));
        let base = build("paper", Dataset::Taco, base_scores);
        let tracks = [
            build(
                "strong",
                Dataset::Taco,
                (0..4)
                    .map(|p| score("fmaps", Dataset::Taco, p, 10.0 * (p + 1) as f64))
                    .collect(),
            ),
            build(
                "noise",
                Dataset::Taco,
                vec![
                    score("fmaps", Dataset::Taco, 5, 6.0),
                    score("fmaps", Dataset::Taco, 6, 8.0),
                ],
            ),
        ];
        let rows = rows(&base, &tracks);
        let got: Vec<(&str, usize, usize, f64, Option<f64>)> = rows
            .iter()
            .map(|r| {
                let tosca = r.tosca.as_ref().map(|m| m.age);
                (r.track.as_str(), r.this.pairs, r.scored, r.this.age, tosca)
            })
            .collect();
        assert_eq!(
            got,
            [
                ("paper", 2, 2, 3.0, Some(2.0)),
                ("MIXED", 2, 4, 5.5, Some(2.0)),
                ("strong", 2, 4, 15.0, Some(2.0)),
                ("noise", 2, 2, 7.0, None),
            ]
        );
        let md = markdown(&base, &tracks, &rows);
        let wide = "| fmaps | 200.00 / 48.00 | 300.00 / 47.00 (1.500) \
                    | 550.00 / 44.50 (2.750), on 2 of 4 pairs \
                    | 1500.00 / 35.00 (7.500), on 2 of 4 pairs | 700.00 / 43.00 (—) |";
        assert!(md.contains(wide), "{md}");
        assert!(
            md.contains("| fmaps | strong | 2 of 4 | 200.00 / 48.00 |"),
            "{md}"
        );
        let csv = csv(&rows);
        assert!(
            csv.contains(
                "fmaps,strong,2,4,2.000000e0,48.0000,3.000000e0,47.0000,1.500000e1,35.0000\n"
            ),
            "{csv}"
        );
        assert!(
            csv.contains("fmaps,noise,2,2,,,,,7.000000e0,43.0000\n"),
            "{csv}"
        );
    }
}
