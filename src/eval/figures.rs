//! Figures of the evaluation, as SVG and PNG (plotters): the paper's Fig. 3 (per-class
//! Hausdorff, per-class Chamfer on a log scale), vertex-degree histograms, shared-edge
//! ratio per class.

use std::path::Path;
use std::sync::OnceLock;

use anyhow::{anyhow, Context, Result};
use plotters::coord::Shift;
use plotters::prelude::*;

use super::aggregate::ClassQuality;
use super::MAX_DEGREE;
use crate::io::{write_atomic, TEMP_PREFIX};

/// (file stem, caption) of every figure, in the order the summary shows them.
pub const FIGURES: [(&str, &str); 4] = [
    (
        "hausdorff",
        "Hausdorff distance per class (normalised shapes; bar = mean, whiskers = min–max)",
    ),
    (
        "chamfer",
        "Chamfer distance per class (normalised shapes, log scale; bar = mean, whiskers = min–max)",
    ),
    (
        "degrees",
        "Vertex-degree histograms per class: original vs remesh",
    ),
    (
        "shared_edges",
        "Shared-edge ratio per class over ordered pairs (bar = mean, whisker = max)",
    ),
];

const FONT: &str = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
const SIZE: (u32, u32) = (900, 520);
const ORIGINAL: RGBColor = RGBColor(70, 110, 180);
const REMESH: RGBColor = RGBColor(230, 130, 40);

fn fonts() -> Result<()> {
    static DONE: OnceLock<Result<(), String>> = OnceLock::new();
    DONE.get_or_init(|| {
        let bytes = std::fs::read(FONT)
            .map_err(|e| format!("cannot read {FONT} ({e}): install Debian's fonts-dejavu-core"))?;
        plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            Box::leak(bytes.into_boxed_slice()),
        )
        .map_err(|_| format!("{FONT} is not a usable font"))
    })
    .clone()
    .map_err(|e| anyhow!(e))
}

/// Plain decimals for ranges near 1, scientific notation for small ones.
fn axis_number(y: f64, top: f64) -> String {
    if top >= 0.1 {
        format!("{y:.2}")
    } else {
        format!("{y:.1e}")
    }
}

fn plot_err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("plotting failed: {e:?}")
}

struct Bars<'a> {
    title: &'a str,
    y_label: &'a str,
    labels: Vec<String>,
    /// (bar height, whisker low, whisker high) per label.
    values: Vec<(f64, f64, f64)>,
    log: bool,
}

fn draw_bars<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, b: &Bars) -> Result<()> {
    root.fill(&WHITE).map_err(plot_err)?;
    let n = b.labels.len();
    let hi = b
        .values
        .iter()
        .map(|v| v.2.max(v.0))
        .fold(0.0f64, f64::max)
        .max(1e-300)
        * 1.15;
    let lo = b
        .values
        .iter()
        .map(|v| v.1.min(v.0))
        .filter(|x| *x > 0.0)
        .fold(f64::INFINITY, f64::min);
    let labels = b.labels.clone();
    let mut builder = ChartBuilder::on(root);
    builder
        .caption(b.title, ("sans-serif", 22))
        .margin(16)
        .x_label_area_size(40)
        .y_label_area_size(80);
    macro_rules! finish {
        ($chart:expr, $base:expr) => {{
            let mut chart = $chart;
            chart
                .configure_mesh()
                .disable_x_mesh()
                .x_labels(n)
                .x_label_formatter(&|x: &SegmentValue<usize>| match x {
                    SegmentValue::CenterOf(i) => labels.get(*i).cloned().unwrap_or_default(),
                    _ => String::new(),
                })
                .y_desc(b.y_label)
                .y_label_formatter(&|y: &f64| axis_number(*y, hi))
                .label_style(("sans-serif", 15))
                .draw()
                .map_err(plot_err)?;
            chart
                .draw_series(b.values.iter().enumerate().map(|(i, v)| {
                    let mut r = Rectangle::new(
                        [
                            (SegmentValue::Exact(i), $base),
                            (SegmentValue::Exact(i + 1), v.0),
                        ],
                        ORIGINAL.mix(0.85).filled(),
                    );
                    r.set_margin(0, 0, 12, 12);
                    r
                }))
                .map_err(plot_err)?;
            chart
                .draw_series(b.values.iter().enumerate().map(|(i, v)| {
                    ErrorBar::new_vertical(
                        SegmentValue::CenterOf(i),
                        v.1,
                        v.0,
                        v.2,
                        BLACK.stroke_width(2),
                        12,
                    )
                }))
                .map_err(plot_err)?;
        }};
    }
    if b.log {
        let lo = if lo.is_finite() { lo / 2.0 } else { 1e-12 };
        finish!(
            builder
                .build_cartesian_2d(
                    (0..n.saturating_sub(1)).into_segmented(),
                    (lo..hi).log_scale()
                )
                .map_err(plot_err)?,
            lo
        )
    } else {
        finish!(
            builder
                .build_cartesian_2d((0..n.saturating_sub(1)).into_segmented(), 0.0..hi)
                .map_err(plot_err)?,
            0.0
        )
    }
    root.present().map_err(plot_err)?;
    Ok(())
}

fn draw_degrees<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    classes: &[ClassQuality],
) -> Result<()> {
    root.fill(&WHITE).map_err(plot_err)?;
    let (title, body) = root.split_vertically(40);
    title
        .draw_text(
            "Vertex degree: share of vertices (blue original, orange remesh)",
            &("sans-serif", 20).into(),
            (16, 10),
        )
        .map_err(plot_err)?;
    let cols = 4usize.min(classes.len().max(1));
    let rows = classes.len().div_ceil(cols).max(1);
    let panels = body.split_evenly((rows, cols));
    for (c, area) in classes.iter().zip(panels.iter()) {
        let share = |h: &[usize; MAX_DEGREE + 1]| {
            let total = h.iter().sum::<usize>().max(1) as f64;
            h.iter().map(|&x| x as f64 / total).collect::<Vec<f64>>()
        };
        let (o, r) = (share(&c.degrees), share(&c.remesh_degrees));
        let top = o.iter().chain(&r).copied().fold(0.0, f64::max) * 1.1;
        let mut chart = ChartBuilder::on(area)
            .caption(&c.name, ("sans-serif", 16))
            .margin(8)
            .x_label_area_size(24)
            .y_label_area_size(40)
            .build_cartesian_2d(2.5f64..(MAX_DEGREE as f64 + 0.5), 0.0..top.max(1e-9))
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(6)
            .x_label_formatter(&|x| {
                if *x as usize == MAX_DEGREE {
                    format!("{MAX_DEGREE}+")
                } else {
                    format!("{x:.0}")
                }
            })
            .y_labels(4)
            .y_label_formatter(&|y| format!("{y:.2}"))
            .label_style(("sans-serif", 12))
            .draw()
            .map_err(plot_err)?;
        for (series, colour, offset) in [(&o, ORIGINAL, -0.2), (&r, REMESH, 0.2)] {
            chart
                .draw_series((3..=MAX_DEGREE).map(|d| {
                    let x = d as f64 + offset;
                    Rectangle::new([(x - 0.18, 0.0), (x + 0.18, series[d])], colour.filled())
                }))
                .map_err(plot_err)?;
        }
    }
    root.present().map_err(plot_err)?;
    Ok(())
}

/// Writes every figure of [`FIGURES`] into `dir` as SVG and PNG.
pub fn write_all(dir: &Path, classes: &[ClassQuality]) -> Result<()> {
    fonts()?;
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let labels: Vec<String> = classes.iter().map(|c| c.name.clone()).collect();
    let hausdorff = Bars {
        title: "Hausdorff distance per class",
        y_label: "Hausdorff (normalised)",
        labels: labels.clone(),
        values: classes
            .iter()
            .map(|c| (c.hausdorff_mean, c.hausdorff_min, c.hausdorff_max))
            .collect(),
        log: false,
    };
    let chamfer = Bars {
        title: "Chamfer distance per class (log scale)",
        y_label: "Chamfer (normalised)",
        labels: labels.clone(),
        values: classes
            .iter()
            .map(|c| (c.chamfer_mean, c.chamfer_min, c.chamfer_max))
            .collect(),
        log: true,
    };
    let shared = Bars {
        title: "Shared-edge ratio per class",
        y_label: "share of edges kept",
        labels,
        values: classes
            .iter()
            .map(|c| {
                c.shared_edge_ratio
                    .as_ref()
                    .map_or((0.0, 0.0, 0.0), |r| (r.mean, r.min, r.max))
            })
            .collect(),
        log: false,
    };
    for (name, bars) in [
        ("hausdorff", &hausdorff),
        ("chamfer", &chamfer),
        ("shared_edges", &shared),
    ] {
        save(
            dir,
            name,
            |svg| draw_bars(svg, bars),
            |png| draw_bars(png, bars),
        )?;
    }
    save(
        dir,
        "degrees",
        |svg| draw_degrees(svg, classes),
        |png| draw_degrees(png, classes),
    )?;
    Ok(())
}

fn save(
    dir: &Path,
    name: &str,
    svg: impl Fn(&DrawingArea<SVGBackend, Shift>) -> Result<()>,
    png: impl Fn(&DrawingArea<BitMapBackend, Shift>) -> Result<()>,
) -> Result<()> {
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, SIZE).into_drawing_area();
        svg(&root)?;
    }
    write_atomic(&dir.join(format!("{name}.svg")), text.as_bytes())?;
    // The bitmap backend picks its encoder from the extension: render next to the target
    // under a temporary name, then rename.
    let tmp = dir.join(format!("{TEMP_PREFIX}{name}.png"));
    {
        let root = BitMapBackend::new(&tmp, SIZE).into_drawing_area();
        png(&root)?;
    }
    std::fs::rename(&tmp, dir.join(format!("{name}.png")))
        .with_context(|| format!("cannot write {name}.png"))?;
    Ok(())
}
