//! `taco bench`'s report in `OUT/report/`: `matching.csv` (one row per method, dataset and
//! pair), `matching_curves.csv` (mean accuracy curves per method, dataset and class),
//! `matching.md` (Table 1 layout, TACO/TOSCA AGE ratios per method and class; also spliced
//! into `summary.md` as its "Matching" section) and Fig. 8 (`matching_curves.svg`/`.png`).

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::Path;

use anyhow::Result;
use plotters::prelude::*;

use super::csv::Table;
use super::figures::{fonts, plot_err, save};
use super::MATCHING;
use crate::bench::score::{threshold, THRESHOLDS};
use crate::bench::{Bench, PairScore};
use crate::io::write_atomic;
use crate::matching::run::Method;
use crate::store::folder::Dataset;

/// The x range of Fig. 8 (errors over the diameter).
const FIG8_MAX_ERROR: f64 = 0.1;

fn opt(x: Option<f64>) -> String {
    x.map(|s| format!("{s:.3}")).unwrap_or_default()
}

pub fn matching_csv(scores: &[PairScore]) -> String {
    let mut t = Table::new(
        "method,dataset,class,source,target,age,auc,auc_trapz,age_sqrt_area,auc_sqrt_area,\
         auc_trapz_sqrt_area,acc0,frac_above_0p5,n_source,n_evaluated,n_target,diam,sqrt_area,seconds",
    );
    for r in scores {
        let (d, a) = (&r.diameter, &r.sqrt_area);
        let numbers = format!(
            "{:.6e},{:.4},{:.4},{:.6e},{:.4},{:.4},{:.3},{:.6},{},{},{},{:.6},{:.6},{}",
            d.age,
            d.auc,
            d.auc_trapz,
            a.age,
            a.auc,
            a.auc_trapz,
            d.acc0,
            d.above_half,
            r.n_source,
            r.n_evaluated,
            r.n_target,
            r.diam,
            r.sqrt_area_value,
            opt(r.seconds)
        );
        t.row(
            &[&r.method, r.dataset.name(), &r.class, &r.source, &r.target],
            &[&numbers],
        );
    }
    t.into_string()
}

/// Means over a group of rows.
#[derive(Clone, Debug, Default)]
pub struct Mean {
    pub pairs: usize,
    pub age: f64,
    pub auc: f64,
    pub auc_trapz: f64,
    pub age_sqrt_area: f64,
    pub curve: Vec<f64>,
    pub seconds_median: Option<f64>,
}

pub(crate) fn mean<'a>(rows: impl Iterator<Item = &'a PairScore>) -> Mean {
    let rows: Vec<&PairScore> = rows.collect();
    let n = rows.len().max(1) as f64;
    let mut curve = vec![0.0; THRESHOLDS];
    for r in &rows {
        for (c, v) in curve.iter_mut().zip(&r.diameter.curve) {
            *c += v / n;
        }
    }
    let mut secs: Vec<f64> = rows.iter().filter_map(|r| r.seconds).collect();
    secs.sort_by(f64::total_cmp);
    Mean {
        pairs: rows.len(),
        age: rows.iter().map(|r| r.diameter.age).sum::<f64>() / n,
        auc: rows.iter().map(|r| r.diameter.auc).sum::<f64>() / n,
        auc_trapz: rows.iter().map(|r| r.diameter.auc_trapz).sum::<f64>() / n,
        age_sqrt_area: rows.iter().map(|r| r.sqrt_area.age).sum::<f64>() / n,
        curve,
        seconds_median: secs.get(secs.len() / 2).copied(),
    }
}

/// (method, dataset, class or `all`) → mean.
pub fn means(scores: &[PairScore]) -> BTreeMap<(String, Dataset, String), Mean> {
    let mut groups: BTreeMap<(String, Dataset, String), Vec<&PairScore>> = BTreeMap::new();
    for r in scores {
        groups
            .entry((r.method.clone(), r.dataset, r.class.clone()))
            .or_default()
            .push(r);
        groups
            .entry((r.method.clone(), r.dataset, "all".into()))
            .or_default()
            .push(r);
    }
    groups
        .into_iter()
        .map(|(k, v)| (k, mean(v.into_iter())))
        .collect()
}

fn curves_csv(m: &BTreeMap<(String, Dataset, String), Mean>) -> String {
    let mut t = Table::new("method,dataset,class,threshold,accuracy");
    for ((method, dataset, class), v) in m {
        for (i, a) in v.curve.iter().enumerate() {
            let numbers = format!("{:.3},{a:.4}", threshold(i));
            t.row(&[method, dataset.name(), class], &[&numbers]);
        }
    }
    t.into_string()
}

/// Pairs of a method and class on which TACO's AGE is above TOSCA's, and the number of
/// pairs scored on both.
fn worse_on(scores: &[PairScore], method: &str, class: Option<&str>) -> (usize, usize) {
    let key = |r: &PairScore| (r.source.clone(), r.target.clone());
    let pick = |d: Dataset| -> BTreeMap<(String, String), f64> {
        scores
            .iter()
            .filter(|r| {
                r.method == method && r.dataset == d && class.map_or(true, |c| r.class == c)
            })
            .map(|r| (key(r), r.diameter.age))
            .collect()
    };
    let (tosca, taco) = (pick(Dataset::Tosca), pick(Dataset::Taco));
    let both: Vec<_> = tosca.keys().filter(|k| taco.contains_key(*k)).collect();
    let worse = both.iter().filter(|k| taco[**k] > tosca[**k]).count();
    (worse, both.len())
}

/// A pair of one method: (method, source, target).
pub(crate) type MethodPair = (String, String, String);

fn method_pair(r: &PairScore) -> MethodPair {
    (r.method.clone(), r.source.clone(), r.target.clone())
}

/// The pairs `method` scored on `dataset` (in `class`, or all classes).
pub(crate) fn pairs_of(
    scores: &[PairScore],
    dataset: Dataset,
    method: &str,
    class: Option<&str>,
) -> BTreeSet<MethodPair> {
    scores
        .iter()
        .filter(|r| r.dataset == dataset && r.method == method)
        .filter(|r| class.map_or(true, |c| r.class == c))
        .map(method_pair)
        .collect()
}

/// The mean of `dataset`'s rows of `scores` for `method`, over the pairs in `only`
/// (all of them when `None`); `None` when there is no such row.
pub(crate) fn mean_on(
    scores: &[PairScore],
    dataset: Dataset,
    method: &str,
    only: Option<&BTreeSet<MethodPair>>,
) -> Option<Mean> {
    let rows: Vec<&PairScore> = scores
        .iter()
        .filter(|r| r.dataset == dataset && r.method == method)
        .filter(|r| only.map_or(true, |o| o.contains(&method_pair(r))))
        .collect();
    (!rows.is_empty()).then(|| mean(rows.into_iter()))
}

/// `dataset`'s AGE over TOSCA's for `method` (in `class`, or all classes), both on the
/// pairs both scored; with the count of those pairs when it is fewer than `dataset`'s own
/// ("1.164 on 61 pairs"); — when they share none.
fn ratio_to_tosca(
    scores: &[PairScore],
    dataset: Dataset,
    method: &str,
    class: Option<&str>,
) -> String {
    let own = pairs_of(scores, dataset, method, class);
    let shared: BTreeSet<MethodPair> = own
        .intersection(&pairs_of(scores, Dataset::Tosca, method, class))
        .cloned()
        .collect();
    let on = |d| mean_on(scores, d, method, Some(&shared));
    match (on(dataset), on(Dataset::Tosca)) {
        (Some(a), Some(o)) if o.age > 0.0 && shared.len() < own.len() => {
            format!("{:.3} on {} pairs", a.age / o.age, shared.len())
        }
        (Some(a), Some(o)) if o.age > 0.0 => format!("{:.3}", a.age / o.age),
        _ => "—".into(),
    }
}

/// Method names in Table 1's order ([`Method::table_order`]), each once.
pub(crate) fn methods_in_table_order<'a>(names: impl IntoIterator<Item = &'a str>) -> Vec<&'a str> {
    let mut v: Vec<&str> = names.into_iter().collect();
    v.sort_by(|a, b| Method::table_order(a).cmp(&Method::table_order(b)));
    v.dedup();
    v
}

/// The methods of `m`'s keys, in Table 1's order.
fn methods_of(m: &BTreeMap<(String, Dataset, String), Mean>) -> Vec<&str> {
    methods_in_table_order(m.keys().map(|k| k.0.as_str()))
}

pub fn matching_md(b: &Bench, m: &BTreeMap<(String, Dataset, String), Mean>) -> String {
    let mut s = String::new();
    let methods = methods_of(m);
    let sample = if b.eval_sample == 0 {
        "every source vertex".to_string()
    } else {
        format!(
            "target-side sample of {} vertices per target",
            b.eval_sample
        )
    };
    writeln!(s, "## Matching (Table 1, Fig. 8)\n").expect("write");
    writeln!(
        s,
        "AGE ×10⁻² (geodesic error over the target's geodesic diameter, mean over pairs) / AUC \
         (rectangle sum of the accuracy curve on 0:0.001:0.5, in percent; maximum 50.1); {sample}; \
         one direction per pair.\n"
    )
    .expect("write");
    if let Some(p) = b.pairs_sample {
        writeln!(
            s,
            "Pairs: the deterministic sample `--pairs-sample {} --pairs-seed {}` (per class its \
             share, at least one; the same pairs on every build of this dataset).\n",
            p.pairs, p.seed
        )
        .expect("write");
    }
    // MIXED (original A → remesh B̂), PARTIAL (part Ã → remesh B̂) and POINTS (cloud →
    // cloud) get their columns
    // when they were matched; their ratio is to TOSCA on the same pairs.
    let extra: Vec<Dataset> = curve_lines(m)[2..].iter().map(|&(d, _)| d).collect();
    let (mut extra_head, mut extra_rule) = (String::new(), String::new());
    for d in &extra {
        let name = d.name().to_uppercase();
        extra_head.push_str(&format!(" {name} | {name} / TOSCA AGE |"));
        extra_rule.push_str("---|---|");
    }
    writeln!(
        s,
        "| method | TACO | TOSCA | TACO / TOSCA AGE | TACO worse on | pairs |{extra_head}"
    )
    .expect("write");
    writeln!(s, "|---|---|---|---|---|---|{extra_rule}").expect("write");
    let cell =
        |method: &str, d: Dataset, class: &str| m.get(&(method.to_string(), d, class.to_string()));
    for method in &methods {
        let (taco, tosca) = (
            cell(method, Dataset::Taco, "all"),
            cell(method, Dataset::Tosca, "all"),
        );
        let fmt = |x: Option<&Mean>| {
            x.map(|v| format!("{:.2} / {:.2}", 100.0 * v.age, v.auc))
                .unwrap_or("—".into())
        };
        let ratio = ratio_to_tosca(&b.scores, Dataset::Taco, method, None);
        let (w, n) = worse_on(&b.scores, method, None);
        let pairs = [Dataset::Taco, Dataset::Tosca]
            .iter()
            .chain(&extra)
            .find_map(|&d| cell(method, d, "all"))
            .map_or(0, |v| v.pairs);
        let mut extra_cells = String::new();
        for &d in &extra {
            let ratio = ratio_to_tosca(&b.scores, d, method, None);
            extra_cells.push_str(&format!(" {} | {ratio} |", fmt(cell(method, d, "all"))));
        }
        writeln!(
            s,
            "| {method} | {} | {} | {ratio} | {w}/{n} | {pairs} |{extra_cells}",
            fmt(taco),
            fmt(tosca)
        )
        .expect("write");
    }
    writeln!(
        s,
        "\nPer class (AGE ×10⁻², √area-normalised AGE in brackets, median seconds per pair):\n"
    )
    .expect("write");
    writeln!(s, "| class | method | pairs | TOSCA AGE | TACO AGE | TACO / TOSCA | TACO worse on | s TOSCA / TACO |").expect("write");
    writeln!(s, "|---|---|---|---|---|---|---|---|").expect("write");
    let classes: Vec<&String> = {
        let mut v: Vec<&String> = m.keys().map(|k| &k.2).filter(|c| *c != "all").collect();
        v.sort();
        v.dedup();
        v
    };
    for class in classes {
        for method in &methods {
            let (tosca, taco) = (
                cell(method, Dataset::Tosca, class),
                cell(method, Dataset::Taco, class),
            );
            if tosca.is_none() && taco.is_none() {
                continue;
            }
            let f = |x: Option<&Mean>| {
                x.map(|v| format!("{:.3} ({:.3})", 100.0 * v.age, 100.0 * v.age_sqrt_area))
                    .unwrap_or("—".into())
            };
            let ratio = ratio_to_tosca(&b.scores, Dataset::Taco, method, Some(class));
            let (w, n) = worse_on(&b.scores, method, Some(class));
            let secs = |x: Option<&Mean>| opt(x.and_then(|v| v.seconds_median));
            writeln!(
                s,
                "| {class} | {method} | {} | {} | {} | {ratio} | {w}/{n} | {} / {} |",
                taco.or(tosca).map_or(0, |v| v.pairs),
                f(tosca),
                f(taco),
                secs(tosca),
                secs(taco)
            )
            .expect("write");
        }
    }
    writeln!(
        s,
        "\n![Fig. 8](matching_curves.svg)\n\nFig. 8: mean accuracy curves (percent of source vertices with error ≤ t, t = error over the target's geodesic diameter, shown up to {FIG8_MAX_ERROR}), {}, per method.",
        curves_described(m)
    )
    .expect("write");
    if !b.failures.is_empty() {
        writeln!(s, "\nFailed ({}):\n", b.failures.len()).expect("write");
        for (n, e) in &b.failures {
            writeln!(s, "- {n}: {e}").expect("write");
        }
    }
    s
}

const PALETTE: [RGBColor; 6] = [
    RGBColor(70, 110, 180),
    RGBColor(230, 130, 40),
    RGBColor(60, 160, 90),
    RGBColor(200, 60, 70),
    RGBColor(140, 100, 180),
    RGBColor(120, 120, 120),
];

/// Fig. 8 of `m`'s curves over all classes: per method a colour, per entry of `lines`
/// (dataset, label) a stroke (solid, dashed, dotted, sparse dots).
pub(crate) fn draw_curves<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    m: &BTreeMap<(String, Dataset, String), Mean>,
    caption: &str,
    lines: &[(Dataset, &str)],
) -> Result<()> {
    root.fill(&WHITE).map_err(plot_err)?;
    let mut chart = ChartBuilder::on(root)
        .caption(caption, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..FIG8_MAX_ERROR, 0.0..100.0)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_desc("geodesic error / diameter")
        .y_desc("% of source vertices")
        .draw()
        .map_err(plot_err)?;
    let last = (FIG8_MAX_ERROR * 1000.0).round() as usize;
    let methods = methods_of(m);
    for (i, method) in methods.iter().enumerate() {
        let color = PALETTE[i % PALETTE.len()];
        for (stroke, &(d, name)) in lines.iter().enumerate() {
            let Some(v) = m.get(&(method.to_string(), d, "all".into())) else {
                continue;
            };
            let pts: Vec<(f64, f64)> = (0..=last).map(|j| (threshold(j), v.curve[j])).collect();
            let label = format!("{method} {name} (AGE {:.2}e-2)", 100.0 * v.age);
            let style = color.stroke_width(2);
            let series = if stroke == 0 {
                chart
                    .draw_series(LineSeries::new(pts, style))
                    .map_err(plot_err)?
            } else {
                // Dashes: every other segment of the curve; dots: every fourth.
                let segs: Vec<Vec<(f64, f64)>> = pts
                    .windows(2)
                    .step_by(2 * stroke)
                    .map(|w| w.to_vec())
                    .collect();
                chart
                    .draw_series(segs.into_iter().map(|s| PathElement::new(s, style)))
                    .map_err(plot_err)?
            };
            // The legend's sample: solid, two dashes, two dots, or two sparse dots.
            let gap = [(20, 0), (8, 12), (3, 17), (2, 18)][stroke.min(3)];
            series.label(label).legend(move |(x, y)| {
                let style = color.stroke_width(2);
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (gap.0, 0)], style)
                    + PathElement::new(vec![(gap.1, 0), (20, 0)], style)
            });
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .draw()
        .map_err(plot_err)?;
    root.present().map_err(plot_err)?;
    Ok(())
}

/// Whether any mean of `m` is of dataset `d`.
fn scored(m: &BTreeMap<(String, Dataset, String), Mean>, d: Dataset) -> bool {
    m.keys().any(|k| k.1 == d)
}

/// The curves of Fig. 8 in stroke order (solid, dashed, dotted, sparse dots): TOSCA,
/// TACO, then MIXED, PARTIAL and POINTS where scored.
fn curve_lines(m: &BTreeMap<(String, Dataset, String), Mean>) -> Vec<(Dataset, &'static str)> {
    let mut lines = vec![(Dataset::Tosca, "TOSCA"), (Dataset::Taco, "TACO")];
    for (d, name) in [
        (Dataset::Mixed, "MIXED"),
        (Dataset::Partial, "PARTIAL"),
        (Dataset::Points, "POINTS"),
    ] {
        if scored(m, d) {
            lines.push((d, name));
        }
    }
    lines
}

/// What Fig. 8 draws, for its captions: each scored dataset with its stroke, e.g. "TOSCA
/// (solid) vs TACO (dashed) and MIXED (dotted)", or "TACO (dashed)" alone.
fn curves_described(m: &BTreeMap<(String, Dataset, String), Mean>) -> String {
    let strokes = ["solid", "dashed", "dotted", "sparse dots"];
    let drawn: Vec<String> = curve_lines(m)
        .into_iter()
        .zip(strokes)
        .filter(|((d, _), _)| scored(m, *d))
        .map(|((_, name), stroke)| format!("{name} ({stroke})"))
        .collect();
    // TOSCA against TACO first when both are there, the rest listed.
    let versus = scored(m, Dataset::Tosca) && scored(m, Dataset::Taco);
    let mut s = String::new();
    for (i, x) in drawn.iter().enumerate() {
        s += match i {
            0 => "",
            1 if versus => " vs ",
            _ if i + 1 == drawn.len() => " and ",
            _ => ", ",
        };
        s += x;
    }
    if s.is_empty() {
        s = "nothing scored".into();
    }
    s
}

/// Writes the report files into `dir`.
pub fn write(dir: &Path, b: &Bench) -> Result<String> {
    let m = means(&b.scores);
    write_atomic(
        &dir.join("matching.csv"),
        matching_csv(&b.scores).as_bytes(),
    )?;
    write_atomic(&dir.join("matching_curves.csv"), curves_csv(&m).as_bytes())?;
    fonts()?;
    let lines = curve_lines(&m);
    let caption = format!("Fig. 8: mean accuracy curves, {}", curves_described(&m));
    let caption = caption.as_str();
    save(
        dir,
        "matching_curves",
        |r| draw_curves(r, &m, caption, &lines),
        |r| draw_curves(r, &m, caption, &lines),
    )?;
    let md = matching_md(b, &m);
    write_atomic(&dir.join("matching.md"), md.as_bytes())?;
    MATCHING.write(dir, &md)?;
    Ok(md)
}

/// A pair score of AGE `age` (AUC 50 − age) on pair `pair` of class `c` (c`pair` →
/// c`pair+1`), for tests of the tables.
#[cfg(test)]
pub(crate) fn test_score(method: &str, dataset: Dataset, pair: usize, age: f64) -> PairScore {
    let scores = crate::bench::score::Scores {
        age,
        auc: 50.0 - age,
        auc_trapz: 50.0 - age,
        acc0: 0.0,
        above_half: 0.0,
        curve: vec![1.0],
    };
    PairScore {
        method: method.into(),
        dataset,
        class: "c".into(),
        source: format!("c{pair}"),
        target: format!("c{}", pair + 1),
        diameter: scores.clone(),
        sqrt_area: scores,
        n_source: 1,
        n_evaluated: 1,
        n_target: 1,
        diam: 1.0,
        sqrt_area_value: 1.0,
        seconds: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// TOSCA on 2 pairs (AGE 1, 3), TACO on 4 (2, 4, 6, 8): the ratio is over the 2 shared
    /// pairs and says so; none shared: —.
    #[test]
    fn table_1_ratios_are_over_the_pairs_both_scored() {
        let mut scores = vec![
            test_score("fmaps", Dataset::Tosca, 0, 1.0),
            test_score("fmaps", Dataset::Tosca, 1, 3.0),
        ];
        scores.extend((0..4).map(|p| test_score("fmaps", Dataset::Taco, p, 2.0 * (p + 1) as f64)));
        scores.push(test_score("fmaps", Dataset::Mixed, 7, 1.0));
        let ratio = |d| ratio_to_tosca(&scores, d, "fmaps", None);
        assert_eq!(ratio(Dataset::Taco), "1.500 on 2 pairs");
        assert_eq!(
            ratio_to_tosca(&scores, Dataset::Taco, "fmaps", Some("c")),
            "1.500 on 2 pairs"
        );
        assert_eq!(
            ratio_to_tosca(&scores, Dataset::Taco, "fmaps", Some("d")),
            "—"
        );
        assert_eq!(ratio(Dataset::Mixed), "—");
        assert_eq!(ratio(Dataset::Tosca), "1.000");
    }

    #[test]
    fn fig8_captions_name_what_is_drawn() {
        let of = |datasets: &[Dataset]| {
            let m: BTreeMap<(String, Dataset, String), Mean> = datasets
                .iter()
                .map(|&d| (("fmaps".to_string(), d, "all".to_string()), Mean::default()))
                .collect();
            curves_described(&m)
        };
        use Dataset::*;
        assert_eq!(of(&[Taco]), "TACO (dashed)");
        assert_eq!(of(&[Tosca, Taco]), "TOSCA (solid) vs TACO (dashed)");
        assert_eq!(
            of(&[Tosca, Taco, Mixed]),
            "TOSCA (solid) vs TACO (dashed) and MIXED (dotted)"
        );
        assert_eq!(
            of(&[Tosca, Taco, Mixed, Partial]),
            "TOSCA (solid) vs TACO (dashed), MIXED (dotted) and PARTIAL (sparse dots)"
        );
        assert_eq!(of(&[Mixed]), "MIXED (dotted)");
        assert_eq!(of(&[Taco, Mixed]), "TACO (dashed) and MIXED (dotted)");
    }

    #[test]
    fn methods_follow_table_1_then_the_alphabet() {
        let mean = Mean::default();
        let m: BTreeMap<(String, Dataset, String), Mean> = [
            "zoomout",
            "mine",
            "rematching",
            "fmaps",
            "scalable",
            "a-method",
        ]
        .into_iter()
        .map(|n| {
            (
                (n.to_string(), Dataset::Taco, "all".to_string()),
                mean.clone(),
            )
        })
        .collect();
        let order: Vec<&str> = methods_of(&m);
        assert_eq!(
            order,
            [
                "fmaps",
                "zoomout",
                "scalable",
                "rematching",
                "a-method",
                "mine"
            ]
        );
    }
}
