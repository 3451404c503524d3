//! Figures of the evaluation, as SVG and PNG (plotters): the paper's Fig. 3 (per-class
//! Hausdorff, per-class Chamfer on a log scale), vertex-degree histograms, shared-edge
//! ratio per class.

use std::path::Path;
use std::sync::OnceLock;

use anyhow::{anyhow, Context, Result};
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::eval::aggregate::ClassQuality;
use crate::eval::spectral::FmapRow;
use crate::eval::{Evaluation, MAX_DEGREE};
use crate::io::write_atomic;

/// A figure written: file stem (SVG and PNG) and caption, in the order the summary shows them.
pub type Figure = (&'static str, &'static str);

const HAUSDORFF: Figure = (
    "hausdorff",
    "Hausdorff distance per class (normalised shapes; bar = mean, whiskers = min–max)",
);
const CHAMFER: Figure = (
    "chamfer",
    "Chamfer distance per class (normalised shapes, log scale; bar = mean, whiskers = min–max)",
);
const DEGREES: Figure = (
    "degrees",
    "Vertex-degree histograms per class: original vs remesh",
);
const SHARED_EDGES: Figure = (
    "shared_edges",
    "Shared-edge ratio per class over ordered pairs (bar = mean, whiskers = min–max)",
);
const OFFSETS: Figure = (
    "offsets",
    "Fig. 5: mean relative difference D1 of the first 100 spectral offsets, original vs remesh, per class (bar = mean, whiskers = min–max)",
);
const GEODESIC: Figure = (
    "geodesic",
    "Fig. 6: geodesic distortion of π_MM̂ (eq. 4, % of δ_M) per class (bar = mean, whiskers = min–max)",
);
const GEODESIC_HIST: Figure = (
    "geodesic_hist",
    "Fig. 6: geodesic distortion of π_MM̂ (eq. 4, % of δ_M), histogram over the shapes",
);
const FMAPS_COMM: Figure = (
    "fmaps_comm",
    "Fig. 7: Laplacian commutativity ‖CΛ₁ − Λ₂C‖/‖C‖ of the ground-truth functional maps, TOSCA vs TACO (k = 100, all ordered pairs)",
);
const FMAPS_ORTH: Figure = (
    "fmaps_orth",
    "Fig. 7: orthogonality ‖CᵀC − I‖/√k of the ground-truth functional maps, TOSCA vs TACO (k = 100, all ordered pairs)",
);

const FONT: &str = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
const SIZE: (u32, u32) = (900, 520);
const ORIGINAL: RGBColor = RGBColor(70, 110, 180);
const REMESH: RGBColor = RGBColor(230, 130, 40);
/// Histogram bins of Fig. 7.
const BINS: usize = 30;

pub(crate) fn fonts() -> Result<()> {
    font_digest().map(|_| ())
}

/// Registers the labels' font (once) and returns its file's sha256: pictures cached with
/// labels depend on it, and the source fingerprint does not cover a system file.
pub(crate) fn font_digest() -> Result<String> {
    static DONE: OnceLock<Result<String, String>> = OnceLock::new();
    DONE.get_or_init(|| {
        let bytes = std::fs::read(FONT)
            .map_err(|e| format!("cannot read {FONT} ({e}): install Debian's fonts-dejavu-core"))?;
        let digest = crate::io::sha256_hex(&bytes);
        plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            Box::leak(bytes.into_boxed_slice()),
        )
        .map_err(|_| format!("{FONT} is not a usable font"))?;
        Ok(digest)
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

pub(crate) fn plot_err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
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

/// Half the width of a bar, in class slots.
const BAR_HALF_WIDTH: f64 = 0.35;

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
    // One slot of width 1 per class, centred on 0 … n − 1.
    let slots = -0.5..(n.max(1) as f64 - 0.5);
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
                .x_label_formatter(&|x: &f64| {
                    // Ticks fall on the bars' centres, the integers 0 … n − 1.
                    let i = x.round();
                    if (x - i).abs() < 1e-9 && i >= 0.0 {
                        labels.get(i as usize).cloned().unwrap_or_default()
                    } else {
                        String::new()
                    }
                })
                .y_desc(b.y_label)
                .y_label_formatter(&|y: &f64| axis_number(*y, hi))
                .label_style(("sans-serif", 15))
                .draw()
                .map_err(plot_err)?;
            chart
                .draw_series(b.values.iter().enumerate().map(|(i, v)| {
                    let x = i as f64;
                    Rectangle::new(
                        [(x - BAR_HALF_WIDTH, $base), (x + BAR_HALF_WIDTH, v.0)],
                        ORIGINAL.mix(0.85).filled(),
                    )
                }))
                .map_err(plot_err)?;
            chart
                .draw_series(b.values.iter().enumerate().map(|(i, v)| {
                    ErrorBar::new_vertical(i as f64, v.1, v.0, v.2, BLACK.stroke_width(2), 12)
                }))
                .map_err(plot_err)?;
        }};
    }
    if b.log {
        let lo = if lo.is_finite() { lo / 2.0 } else { 1e-12 };
        finish!(
            builder
                .build_cartesian_2d(slots.clone(), (lo..hi).log_scale())
                .map_err(plot_err)?,
            lo
        )
    } else {
        finish!(
            builder
                .build_cartesian_2d(slots, 0.0..hi)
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

/// Writes the figures of what `e` holds into `dir` (SVG and PNG); returns them in order.
pub fn write_all(dir: &Path, e: &Evaluation) -> Result<Vec<Figure>> {
    fonts()?;
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let mut written = Vec::new();
    let classes = &e.classes;
    if !classes.is_empty() {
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
        for (fig, bars) in [
            (HAUSDORFF, &hausdorff),
            (CHAMFER, &chamfer),
            (SHARED_EDGES, &shared),
        ] {
            save(
                dir,
                fig.0,
                |svg| draw_bars(svg, bars),
                |png| draw_bars(png, bars),
            )?;
            written.push(fig);
        }
        save(
            dir,
            DEGREES.0,
            |svg| draw_degrees(svg, classes),
            |png| draw_degrees(png, classes),
        )?;
        written.insert(2, DEGREES);
    }
    if !e.spectral_classes.is_empty() {
        let offsets = Bars {
            title: "Relative difference of spectral offsets (D1) per class",
            y_label: "D1 (mean over 100 offsets)",
            labels: e.spectral_classes.iter().map(|c| c.name.clone()).collect(),
            values: e
                .spectral_classes
                .iter()
                .map(|c| (c.d[0], c.d1_min, c.d1_max))
                .collect(),
            log: false,
        };
        save(
            dir,
            OFFSETS.0,
            |svg| draw_bars(svg, &offsets),
            |png| draw_bars(png, &offsets),
        )?;
        written.push(OFFSETS);
    }
    if !e.fmaps.is_empty() {
        let at = |dataset: &str, f: fn(&FmapRow) -> f64| -> Vec<f64> {
            e.fmaps
                .iter()
                .filter(|r| r.dataset == dataset && r.k == 100)
                .map(f)
                .collect()
        };
        for (fig, title, f) in [
            (
                FMAPS_COMM,
                "Laplacian commutativity (k = 100)",
                (|r: &FmapRow| r.comm) as fn(&FmapRow) -> f64,
            ),
            (FMAPS_ORTH, "Orthogonality (k = 100)", |r: &FmapRow| r.orth),
        ] {
            let h = Histograms {
                title,
                y_label: "ordered pairs",
                series: vec![
                    ("TOSCA", ORIGINAL, at("tosca", f)),
                    ("TACO", REMESH, at("taco", f)),
                ],
            };
            save(
                dir,
                fig.0,
                |svg| draw_histograms(svg, &h),
                |png| draw_histograms(png, &h),
            )?;
            written.push(fig);
        }
    }
    if !e.geodesic.is_empty() {
        let mut by: std::collections::BTreeMap<&str, Vec<f64>> = Default::default();
        for g in &e.geodesic {
            by.entry(&g.class).or_default().push(100.0 * g.distortion);
        }
        let bars = Bars {
            title: "Geodesic distortion of the ground truth per class",
            y_label: "distortion (% of the diameter)",
            labels: by.keys().map(|c| c.to_string()).collect(),
            values: by
                .values()
                .map(|v| {
                    let mean = v.iter().sum::<f64>() / v.len() as f64;
                    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
                    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                    (mean, lo, hi)
                })
                .collect(),
            log: false,
        };
        save(
            dir,
            GEODESIC.0,
            |svg| draw_bars(svg, &bars),
            |png| draw_bars(png, &bars),
        )?;
        written.push(GEODESIC);
        let h = Histograms {
            title: "Geodesic distortion (% of the diameter)",
            y_label: "shapes",
            series: vec![(
                "shapes",
                ORIGINAL,
                e.geodesic.iter().map(|g| 100.0 * g.distortion).collect(),
            )],
        };
        save(
            dir,
            GEODESIC_HIST.0,
            |svg| draw_histograms(svg, &h),
            |png| draw_histograms(png, &h),
        )?;
        written.push(GEODESIC_HIST);
    }
    Ok(written)
}

/// Overlaid histograms of samples on shared bins.
struct Histograms<'a> {
    title: &'a str,
    y_label: &'a str,
    series: Vec<(&'a str, RGBColor, Vec<f64>)>,
}

fn draw_histograms<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    h: &Histograms,
) -> Result<()> {
    root.fill(&WHITE).map_err(plot_err)?;
    let all = h.series.iter().flat_map(|s| s.2.iter().copied());
    let (lo, hi) = all.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    });
    let (lo, hi) = if lo < hi {
        (lo, hi)
    } else {
        (lo - 0.5, lo + 0.5)
    };
    let width = (hi - lo) / BINS as f64;
    let counts: Vec<Vec<usize>> = h
        .series
        .iter()
        .map(|s| {
            let mut c = vec![0usize; BINS];
            for x in &s.2 {
                c[(((x - lo) / width) as usize).min(BINS - 1)] += 1;
            }
            c
        })
        .collect();
    // Counts on an integer axis (integer ticks only), 25 % headroom (the legend's, top
    // right, above the bars), at least 1.
    let most = counts.iter().flatten().copied().max().unwrap_or(0) as u32;
    let top = (most + most.div_ceil(4)).max(1);
    let mut chart = ChartBuilder::on(root)
        .caption(h.title, ("sans-serif", 22))
        .margin(16)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(lo..hi, 0..top)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_label_formatter(&|x: &f64| {
            let span = hi - lo;
            if span >= 20.0 {
                format!("{x:.0}")
            } else if span >= 2.0 {
                format!("{x:.1}")
            } else {
                format!("{x:.3}")
            }
        })
        .y_labels((top as usize + 1).min(10))
        .y_desc(h.y_label)
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(plot_err)?;
    for ((label, color, _), c) in h.series.iter().zip(&counts) {
        let color = *color;
        chart
            .draw_series(c.iter().enumerate().map(|(i, &n)| {
                let x0 = lo + i as f64 * width;
                Rectangle::new([(x0, 0), (x0 + width, n as u32)], color.mix(0.45).filled())
            }))
            .map_err(plot_err)?
            .label(*label)
            .legend(move |(x, y)| {
                Rectangle::new([(x, y - 6), (x + 14, y + 6)], color.mix(0.6).filled())
            });
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font(("sans-serif", 15))
        .draw()
        .map_err(plot_err)?;
    root.present().map_err(plot_err)?;
    Ok(())
}

/// A PNG of 8-bit RGB pixels, row by row from the top (adaptive filtering, fast
/// compression: the settings of the encoder plotters used before, so the bytes stay).
pub(crate) fn encode_png(rgb: &[u8], (width, height): (u32, u32)) -> Result<Vec<u8>> {
    let mut bytes = Vec::new();
    let mut encoder = ::png::Encoder::new(&mut bytes, width, height);
    encoder.set_color(::png::ColorType::Rgb);
    encoder.set_depth(::png::BitDepth::Eight);
    encoder.set_compression(::png::Compression::Fast);
    encoder.set_filter(::png::FilterType::Sub);
    encoder.set_adaptive_filter(::png::AdaptiveFilterType::Adaptive);
    let mut writer = encoder.write_header().context("cannot encode a PNG")?;
    writer
        .write_image_data(rgb)
        .context("cannot encode a PNG")?;
    writer.finish().context("cannot encode a PNG")?;
    Ok(bytes)
}

pub(crate) fn save(
    dir: &Path,
    name: &str,
    svg: impl Fn(&DrawingArea<SVGBackend, Shift>) -> Result<()>,
    png: impl Fn(&DrawingArea<BitMapBackend, Shift>) -> Result<()>,
) -> Result<()> {
    save_sized(dir, name, SIZE, svg, png)
}

/// The files [`save`] writes for figure `name`.
const FIGURE_EXTENSIONS: [&str; 2] = ["svg", "png"];

/// Removes the files of figure `name` that an earlier [`save`] wrote, if any.
pub(crate) fn remove_figure(dir: &Path, name: &str) -> Result<()> {
    for ext in FIGURE_EXTENSIONS {
        let path = dir.join(format!("{name}.{ext}"));
        match std::fs::remove_file(&path) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                return Err(e).with_context(|| format!("{}: cannot remove", path.display()))
            }
            _ => {}
        }
    }
    Ok(())
}

/// [`save`] at `size` pixels (width, height).
pub(crate) fn save_sized(
    dir: &Path,
    name: &str,
    size: (u32, u32),
    svg: impl Fn(&DrawingArea<SVGBackend, Shift>) -> Result<()>,
    png: impl Fn(&DrawingArea<BitMapBackend, Shift>) -> Result<()>,
) -> Result<()> {
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
        svg(&root)?;
    }
    let [svg_ext, png_ext] = FIGURE_EXTENSIONS;
    write_atomic(&dir.join(format!("{name}.{svg_ext}")), text.as_bytes())?;
    let mut pixels = vec![0u8; (size.0 * size.1 * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut pixels, size).into_drawing_area();
        png(&root)?;
    }
    write_atomic(
        &dir.join(format!("{name}.{png_ext}")),
        &encode_png(&pixels, size)?,
    )?;
    Ok(())
}
