//! The pictures of `OUT/report/pictures/` and the "Pictures" section of `summary.md`, per
//! identity class (drawn by [`crate::render`], labelled with plotters):
//! - `fig2_CLASS.png`, the paper's Fig. 2: a close-up of the class's first shape at its
//!   extremity (the vertex farthest from the surface centroid: a hand, a paw, a tail),
//!   wireframe on — the original, after LS3 Loop, after QECD alone (to half the original's
//!   faces), after LS3 Loop + QECD (the build's remesh); the steps are computed once and
//!   the picture kept in `OUT/cache/pictures/`;
//! - `fig4_CLASS.png`, the paper's Fig. 4: the [`Pattern`] on M and on M̂, and M̂'s pattern
//!   pulled back to M through π_MM̂;
//! - `maps_CLASS.png`: the class's first pair A → B, per dataset (TOSCA, TACO) a row: B
//!   with the pattern, then A coloured by B's pattern pulled back through the ground truth
//!   and through every method's map. Where a map is right the checker follows the surface;
//!   where it is wrong the cells break or the hue jumps (a swapped leg takes the other
//!   leg's hue);
//! - `errors_CLASS.png`: the same pair, A coloured by each method's geodesic error over
//!   diam(B) (viridis from 0 to [`ERROR_SCALE`], saturated above), measured by `taco bench`
//!   at its scored vertices and spread to the others along the edges, with a colour bar.
//!
//! Every pose of a class is seen by one camera (framed from the union of its poses' boxes,
//! z up, TOSCA's convention). A panel whose mesh or map cannot be read is drawn grey with
//! the reason; the other panels and figures are drawn.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use plotters::prelude::*;
use plotters::style::colors::colormaps::{ColorMap, ViridisRGB};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::figures::{encode_png, font_digest, fonts, plot_err};
use crate::bench::{ScoredErrors, VertexErrors};
use crate::io::{read_mesh, write_atomic};
use crate::manifest::ClassRecord;
use crate::mesh::{bbox_of, dist, norm, sub, Aabb, Mesh};
use crate::remesh::{ls3_refined, qecd, RemeshParams, Target};
use crate::render::{
    colour_difference, render, Camera, Colours, Image, Pattern, Style, Wireframe,
    PATTERN_CELL_EDGES, WHITE,
};
use crate::store::cache::{self, Cache};
use crate::store::folder::{numeric_order, BuildFolder, Dataset, Pair};
use crate::store::matches::pair_rel;

/// The folder of the pictures inside `report/`.
pub const PICTURES_DIR: &str = "pictures";
/// Side of a panel, pixels.
const PANEL: u32 = 360;
/// Height of the label strip above a panel, pixels.
const LABEL: u32 = 24;
/// World axis that points up in every picture (TOSCA's z).
const UP_AXIS: usize = 2;
/// The view: degrees turned about the up axis from the side, and raised.
const AZIMUTH: f64 = 25.0;
const ELEVATION: f64 = 15.0;
/// Fig. 2's close-up: half the window's height, as a share of the bbox diagonal.
const CLOSE_UP: f64 = 0.07;
/// Fig. 2's "QECD alone": faces kept, as a share of the original's.
const QECD_ALONE_SHARE: f64 = 0.5;
const SURFACE: [f32; 3] = [0.82, 0.84, 0.88];
const WIRE: Wireframe = Wireframe {
    width: 1.0,
    colour: [0.15, 0.17, 0.22],
};
const MISSING: [f32; 3] = [0.88, 0.88, 0.88];

/// A method's maps to draw: `dir/DATASET/A/B.txt`.
#[derive(Clone, Debug)]
pub struct MapSource {
    pub name: String,
    pub dir: PathBuf,
}

/// One panel of a figure: a label and a picture, or why there is none.
struct Panel {
    label: String,
    image: std::result::Result<Image, String>,
}

impl Panel {
    fn new(label: impl Into<String>, image: Result<Image>) -> Panel {
        Panel {
            label: label.into(),
            image: image.map_err(|e| format!("{e:#}")),
        }
    }
}

/// Rows of panels of `pw` × `ph` pixels, labelled, on a white background.
fn compose(rows: &[Vec<Panel>], (pw, ph): (u32, u32)) -> Result<Image> {
    let cols = rows.iter().map(Vec::len).max().unwrap_or(0) as u32;
    let (w, h) = (cols * pw, rows.len() as u32 * (ph + LABEL));
    let mut img = Image::filled(w, h, WHITE);
    for (r, row) in rows.iter().enumerate() {
        for (c, p) in row.iter().enumerate() {
            let (x, y) = (c as u32 * pw, r as u32 * (ph + LABEL) + LABEL);
            match &p.image {
                Ok(i) => img.blit(i, x, y),
                Err(_) => img.blit(&Image::filled(pw - 8, ph - 8, MISSING), x + 4, y + 4),
            }
        }
    }
    fonts()?;
    {
        let root = BitMapBackend::with_buffer(&mut img.rgb, (w, h)).into_drawing_area();
        let label = ("sans-serif", 16).into_font().color(&BLACK);
        let small = ("sans-serif", 12).into_font().color(&RGBColor(120, 20, 20));
        for (r, row) in rows.iter().enumerate() {
            for (c, p) in row.iter().enumerate() {
                let (x, y) = (c as i32 * pw as i32, r as i32 * (ph + LABEL) as i32);
                root.draw(&Text::new(p.label.clone(), (x + 6, y + 4), label.clone()))
                    .map_err(plot_err)?;
                if let Err(reason) = &p.image {
                    let lines = wrap(&format!("missing: {reason}"), 50);
                    for (i, l) in lines.iter().enumerate() {
                        root.draw(&Text::new(
                            l.clone(),
                            (x + 12, y + LABEL as i32 + 16 + 16 * i as i32),
                            small.clone(),
                        ))
                        .map_err(plot_err)?;
                    }
                }
            }
        }
        root.present().map_err(plot_err)?;
    }
    Ok(img)
}

/// `text` broken into lines of at most `width` characters (at spaces where possible).
fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines = vec![String::new()];
    for word in text.split(' ') {
        let mut word = word.to_string();
        while !word.is_empty() {
            let line = lines.last_mut().expect("one line");
            let room = width.saturating_sub(line.chars().count() + usize::from(!line.is_empty()));
            if word.chars().count() <= room {
                if !line.is_empty() {
                    line.push(' ');
                }
                line.push_str(&word);
                word.clear();
            } else if line.is_empty() {
                let cut: String = word.chars().take(width).collect();
                word = word.chars().skip(width).collect();
                line.push_str(&cut);
                lines.push(String::new());
            } else {
                lines.push(String::new());
            }
        }
    }
    lines.retain(|l| !l.is_empty());
    lines
}

fn smooth() -> Style {
    Style {
        flat: false,
        wireframe: None,
    }
}

fn draw(
    mesh: &Mesh,
    colours: Colours,
    camera: &Camera,
    (w, h): (u32, u32),
    style: &Style,
) -> Image {
    render(mesh, colours, camera, style, w, h)
}

/// The camera of a class, framed from the union of its meshes' boxes, and the panel size
/// that fits the view: [`PANEL`] wide, as tall as the view needs (a lying tube gets a low
/// panel), between 2/5 and 1 of the width.
fn class_camera(boxes: &[Aabb]) -> (Camera, (u32, u32)) {
    let corners: Vec<[f64; 3]> = boxes.iter().flat_map(|b| [b.min, b.max]).collect();
    let bbox = bbox_of(&corners);
    let square = Camera::framing(&bbox, UP_AXIS, AZIMUTH, ELEVATION, 1.0);
    let (w, h) = square.extent_of(&bbox);
    let ratio = if w > 0.0 {
        (h / w).clamp(0.4, 1.0)
    } else {
        1.0
    };
    let size = (PANEL, (PANEL as f64 * ratio).round() as u32);
    let aspect = size.0 as f64 / size.1 as f64;
    (
        Camera::framing(&bbox, UP_AXIS, AZIMUTH, ELEVATION, aspect),
        size,
    )
}

/// Fig. 2's four panels for `mesh` (remeshed by the build's settings into `remesh`).
fn fig2_panels(
    params: &RemeshParams,
    mesh: &Mesh,
    ls3: Result<Mesh>,
    remesh: &Result<Mesh>,
    camera: &Camera,
) -> Vec<Panel> {
    let remesh = remesh
        .as_ref()
        .cloned()
        .map_err(|e| anyhow::anyhow!("{e:#}"));
    let centroid = mesh.surface_centroid();
    let tip = mesh
        .positions
        .iter()
        .copied()
        .fold((f64::NEG_INFINITY, [0.0; 3]), |best, p| {
            let d = dist(p, centroid);
            if d > best.0 {
                (d, p)
            } else {
                best
            }
        })
        .1;
    // The window's centre: from the tip towards the centroid, so the tip sits near an edge.
    let half = CLOSE_UP * mesh.bbox_diagonal();
    let inward = sub(centroid, tip);
    let step = 0.6 * half / norm(inward).max(f64::MIN_POSITIVE);
    let centre = [0, 1, 2].map(|k| tip[k] + step * inward[k]);
    let close = camera.close_up(centre, half);
    let style = Style {
        flat: true,
        wireframe: Some(WIRE),
    };
    let qecd_alone = params
        .decimate
        .clone()
        .map(|mut q| {
            q.target = Target::Fraction(QECD_ALONE_SHARE);
            qecd(mesh, &q, mesh.n_faces()).map(|(m, _)| m)
        })
        .unwrap_or_else(|| {
            Err(anyhow::anyhow!(
                "the build has no QECD step (--no-decimate)"
            ))
        });
    let panel = |label: String, m: Result<Mesh>| {
        Panel::new(
            label,
            m.map(|m| {
                draw(
                    &m,
                    Colours::Uniform(SURFACE),
                    &close,
                    (PANEL, PANEL),
                    &style,
                )
            }),
        )
    };
    let count = |m: &Result<Mesh>| {
        m.as_ref()
            .map_or(String::new(), |m| format!(" ({} v)", m.n_vertices()))
    };
    let (c_ls3, c_qecd, c_remesh) = (count(&ls3), count(&qecd_alone), count(&remesh));
    vec![
        panel(
            format!("original ({} v)", mesh.n_vertices()),
            Ok(mesh.clone()),
        ),
        panel(format!("LS3 Loop{c_ls3}"), ls3),
        panel(format!("QECD alone, ½ faces{c_qecd}"), qecd_alone),
        panel(format!("LS3 Loop + QECD{c_remesh}"), remesh),
    ]
}

/// Fig. 4's three panels and the mean colour difference between the pattern on M and M̂'s
/// pattern pulled back through π_MM̂.
fn fig4_panels(
    m: &Mesh,
    remesh: &Result<Mesh>,
    from_orig: Result<Vec<u32>>,
    camera: &Camera,
    size: (u32, u32),
) -> (Vec<Panel>, Option<f64>) {
    let pattern = Pattern::for_mesh(m);
    let own = pattern.on(m);
    let mut panels = vec![Panel::new(
        "original M: pattern",
        Ok(draw(m, Colours::PerVertex(&own), camera, size, &smooth())),
    )];
    let Ok(hat) = remesh else {
        let why = remesh
            .as_ref()
            .err()
            .map(|e| format!("{e:#}"))
            .unwrap_or_default();
        panels.push(Panel::new(
            "remesh M^: pattern",
            Err(anyhow::anyhow!("{why}")),
        ));
        panels.push(Panel::new(
            "M <- M^ through π",
            Err(anyhow::anyhow!("{why}")),
        ));
        return (panels, None);
    };
    let on_hat = pattern.on(hat);
    panels.push(Panel::new(
        "remesh M^: pattern",
        Ok(draw(
            hat,
            Colours::PerVertex(&on_hat),
            camera,
            size,
            &smooth(),
        )),
    ));
    let pulled = from_orig.and_then(|map| {
        pattern
            .pulled_back(hat, &map)
            .context("π_MM̂ points past the remesh's vertices")
    });
    let difference = pulled.as_ref().ok().map(|p| colour_difference(&own, p));
    panels.push(Panel::new(
        "M <- M^ through π",
        pulled.map(|p| draw(m, Colours::PerVertex(&p), camera, size, &smooth())),
    ));
    (panels, difference)
}

/// A map read from `path` (one image on B per vertex of A) and its bytes. Errors name the file from the
/// build folder `out` when it is inside it (the report moves with the folder).
pub(crate) fn read_map(
    out: &Path,
    path: &Path,
    n_a: usize,
    n_b: usize,
) -> Result<(Vec<u32>, Vec<u8>)> {
    let shown = path.strip_prefix(out).unwrap_or(path).display();
    let bytes = std::fs::read(path).with_context(|| format!("{shown}: cannot read"))?;
    let map = crate::maps::from_text(&bytes, n_a, n_b).with_context(|| shown.to_string())?;
    Ok((map, bytes))
}

/// One dataset's side of a pair's figures, read once for all of them: A, B, and each
/// method's map with its bytes (in the order of `methods`).
struct PairData {
    a: Result<Mesh>,
    b: Result<Mesh>,
    maps: Vec<Result<(Vec<u32>, Vec<u8>)>>,
}

impl PairData {
    fn read(build: &BuildFolder, dataset: Dataset, pair: &Pair, methods: &[MapSource]) -> Self {
        let maps = methods
            .iter()
            .map(|m| {
                let n_a = build.vertices(dataset.source_side(), &pair.source)?;
                let n_b = build.vertices(dataset.target_side(), &pair.target)?;
                read_map(
                    &build.out,
                    &m.dir.join(pair_rel(dataset, pair, "txt")),
                    n_a,
                    n_b,
                )
            })
            .collect();
        PairData {
            a: build.mesh(dataset.source_side(), &pair.source),
            b: build.mesh(dataset.target_side(), &pair.target),
            maps,
        }
    }
}

/// `r`'s value, or its error as a new one (a figure's panels share a failed read).
fn shared<T>(r: &Result<T>) -> Result<&T> {
    r.as_ref().map_err(|e| anyhow::anyhow!("{e:#}"))
}

/// What the panels of one pair's figures share: the pair, the methods drawn (their maps in
/// [`PairData`], in the same order), the class's camera and the panel size.
struct PairFigures<'a> {
    build: &'a BuildFolder,
    pair: &'a Pair,
    methods: &'a [MapSource],
    camera: &'a Camera,
    size: (u32, u32),
}

impl PairFigures<'_> {
    /// One dataset's row of the maps figure.
    fn maps_row(&self, dataset: Dataset, pattern: &Pattern, data: &PairData) -> Vec<Panel> {
        let (build, pair, camera, size) = (self.build, self.pair, self.camera, self.size);
        let name = dataset.name().to_uppercase();
        let (a, b) = (&data.a, &data.b);
        let mut row = vec![Panel::new(
            format!("{name} {}: pattern", pair.target),
            shared(b).map(|b| {
                draw(
                    b,
                    Colours::PerVertex(&pattern.on(b)),
                    camera,
                    size,
                    &smooth(),
                )
            }),
        )];
        let transfer = |map: Result<&[u32]>| -> Result<Image> {
            let (a, b) = (shared(a)?, shared(b)?);
            let colours = pattern
                .pulled_back(b, map?)
                .context("a map points past B's vertices")?;
            Ok(draw(
                a,
                Colours::PerVertex(&colours),
                camera,
                size,
                &smooth(),
            ))
        };
        let truth = build.ground_truth(dataset, pair);
        row.push(Panel::new(
            format!("{}: ground truth", pair.source),
            transfer(shared(&truth).map(|(g, _)| g.as_slice())),
        ));
        for (m, map) in self.methods.iter().zip(&data.maps) {
            row.push(Panel::new(
                format!("{}: {}", pair.source, m.name),
                transfer(shared(map).map(|(map, _)| map.as_slice())),
            ));
        }
        row
    }

    /// One dataset's row of the errors figure: A coloured by each method's error.
    fn errors_row(&self, scored: &ScoredErrors, dataset: Dataset, data: &PairData) -> Vec<Panel> {
        let (pair, camera, size) = (self.pair, self.camera, self.size);
        let name = dataset.name().to_uppercase();
        self.methods
            .iter()
            .zip(&data.maps)
            .map(|(m, map)| {
                let image = (|| {
                    let a = shared(&data.a)?;
                    let (_, bytes) = shared(map)?;
                    let errors = scored
                        .get(&m.name, dataset, pair, bytes)
                        .context("no errors of this map cached: run `taco bench`")?;
                    let mean = errors.errors.iter().map(|&e| e as f64).sum::<f64>()
                        / errors.errors.len().max(1) as f64;
                    let colours: Vec<[f32; 3]> = spread_errors(a, &errors)
                        .into_iter()
                        .map(|e| e.map_or(MISSING, error_colour))
                        .collect();
                    Ok((
                        draw(a, Colours::PerVertex(&colours), camera, size, &smooth()),
                        mean,
                    ))
                })();
                match image {
                    Ok((img, mean)) => Panel {
                        label: format!("{name} {}: AGE {:.2}e-2", m.name, 100.0 * mean),
                        image: Ok(img),
                    },
                    Err(e) => Panel::new(format!("{name} {}", m.name), Err(e)),
                }
            })
            .collect()
    }
}

/// Errors at or above this share of diam(B) get the colour map's last colour.
pub(crate) const ERROR_SCALE: f64 = 0.1;
/// Height of the colour bar's strip under the errors figure, pixels.
const BAR: u32 = 76;

fn error_colour(e: f64) -> [f32; 3] {
    let c = ViridisRGB.get_color((e / ERROR_SCALE).clamp(0.0, 1.0) as f32);
    [c.0, c.1, c.2].map(|v| v as f32 / 255.0)
}

/// Per vertex of `mesh`, the error of the nearest scored vertex along its edges (breadth
/// first from every scored vertex at once, in vertex order); `None` where no scored vertex
/// is connected.
pub(crate) fn spread_errors(mesh: &Mesh, e: &VertexErrors) -> Vec<Option<f64>> {
    let n = mesh.n_vertices();
    let mut neighbours: Vec<Vec<u32>> = vec![Vec::new(); n];
    for (a, b) in mesh.edges() {
        neighbours[a as usize].push(b);
        neighbours[b as usize].push(a);
    }
    let mut value: Vec<Option<f64>> = vec![None; n];
    let mut queue = std::collections::VecDeque::new();
    for (&x, &err) in e.vertices.iter().zip(&e.errors) {
        if (x as usize) < n && value[x as usize].is_none() {
            value[x as usize] = Some(err as f64);
            queue.push_back(x);
        }
    }
    while let Some(v) = queue.pop_front() {
        let here = value[v as usize];
        for &w in &neighbours[v as usize] {
            if value[w as usize].is_none() {
                value[w as usize] = here;
                queue.push_back(w);
            }
        }
    }
    value
}

/// `img` with a strip under it holding the colour bar of [`error_colour`].
fn with_error_bar(img: Image) -> Result<Image> {
    let (w, h) = (img.width, img.height + BAR);
    let mut out = Image::filled(w, h, WHITE);
    out.blit(&img, 0, 0);
    let (x0, len, y0, bar_h) = (
        16u32,
        300u32.min(w.saturating_sub(32)),
        img.height + 8,
        12u32,
    );
    for i in 0..len {
        let c = error_colour(ERROR_SCALE * i as f64 / (len - 1).max(1) as f64)
            .map(|v| (v * 255.0).round() as u8);
        for y in y0..y0 + bar_h {
            let at = ((y * w + x0 + i) * 3) as usize;
            out.rgb[at..at + 3].copy_from_slice(&c);
        }
    }
    fonts()?;
    {
        let root = BitMapBackend::with_buffer(&mut out.rgb, (w, h)).into_drawing_area();
        let font = ("sans-serif", 12).into_font().color(&BLACK);
        let ty = (y0 + bar_h + 4) as i32;
        for (t, label) in [(0.0, "0"), (0.5, "0.05"), (1.0, "≥ 0.1")] {
            let x = x0 as i32 + (t * (len - 1) as f64) as i32 - 6;
            root.draw(&Text::new(label, (x, ty), font.clone()))
                .map_err(plot_err)?;
        }
        let caption = "geodesic error / diam(B) at taco bench's scored vertices; the others take \
                       the nearest scored vertex's error along the edges";
        let chars = ((w.saturating_sub(2 * x0)) / 7).max(20) as usize;
        for (i, line) in wrap(caption, chars).iter().take(3).enumerate() {
            let y = ty + 16 + 15 * i as i32;
            root.draw(&Text::new(line.clone(), (x0 as i32, y), font.clone()))
                .map_err(plot_err)?;
        }
        root.present().map_err(plot_err)?;
    }
    Ok(out)
}

/// Writes every class's pictures into `OUT/report/pictures/` and returns the markdown of
/// the "Pictures" section (figures embedded, Fig. 4's colour differences in a table).
/// `methods`: the maps to draw beside the ground truth.
pub fn write(build: &BuildFolder, methods: &[MapSource]) -> Result<String> {
    let dir = build.out.join(super::REPORT_DIR).join(PICTURES_DIR);
    let mut md = format!(
        "## Pictures\n\nFig. 2: what LS3 Loop and QECD do to the triangles (a close-up of \
         each class's first shape at its extremity). Fig. 4: a pattern of 3-D position (a hue \
         by position, a checker of {PATTERN_CELL_EDGES} mean edge lengths) on the original M, on the remesh M̂, \
         and M̂'s pulled back to M through π_MM̂. Maps: the class's first pair A → B; A \
         coloured by B's pattern pulled back through each map (vertex x of A gets B's colour \
         at T(x)): where the map is right the checker follows the surface, where it fails \
         the cells break or the hue jumps.\n\n\
         | shape | colour difference M vs M ← M̂ (mean RGB distance, 0 … 1.73) |\n|---|---|\n",
    );
    let scored = ScoredErrors::new(build);
    let drawn: Vec<Option<(String, String)>> = build
        .manifest
        .classes
        .par_iter()
        .map(|class| class_pictures(build, &scored, class, methods, &dir))
        .collect::<Result<_>>()?;
    let mut figures = String::new();
    for (row, figs) in drawn.into_iter().flatten() {
        md += &row;
        figures += &figs;
    }
    md.push('\n');
    md += &figures;
    Ok(md)
}

/// Draws one class's pictures into `dir`: its row of the colour-difference table and its
/// figures' markdown (`None` for a class without shapes in the build).
fn class_pictures(
    build: &BuildFolder,
    scored: &ScoredErrors,
    class: &ClassRecord,
    methods: &[MapSource],
    dir: &Path,
) -> Result<Option<(String, String)>> {
    let shapes: Vec<&String> = class
        .shapes
        .iter()
        .filter(|s| build.record(s).is_ok())
        .collect();
    // The first in numeric order (`cat9` before `cat10`), as the class's pairs begin.
    let Some(first) = shapes.iter().copied().min_by_key(|s| numeric_order(s)) else {
        return Ok(None);
    };
    let boxes: Vec<Aabb> = shapes
        .iter()
        .filter_map(|s| build.mesh(Dataset::Tosca, s).ok().map(|m| m.bbox()))
        .collect();
    let (camera, size) = class_camera(&boxes);
    let name = &class.name;
    let original = build.mesh(Dataset::Tosca, first);
    // The clean remesh (a track's data, such as a noisy remesh, is not what the build's
    // steps made), and the steps as this shape's track ran them.
    let remesh_file = build.surface_file(Dataset::Taco, first);
    let remesh = match &remesh_file {
        Ok((path, _)) => read_mesh(path).map_err(anyhow::Error::from),
        Err(e) => Err(anyhow::anyhow!("{e:#}")),
    };
    let mut row = String::new();
    let fig2_file = dir.join(format!("fig2_{name}.png"));
    let fig4 = match &original {
        Ok(m) => {
            let track = &build.manifest.track;
            let params = track.shape_params(&build.manifest.params, first);
            let min_faces = track.min_faces(first, m.n_faces());
            // Fig. 2 draws a close-up: of the class's camera only its axes reach it.
            let fig2_key = cache::key(&[
                "fig2",
                &crate::versions().source,
                &font_digest()?,
                &build.record(first)?.input_sha256,
                remesh_file
                    .as_ref()
                    .map_or("no remesh", |(_, sha)| sha.as_str()),
                &serde_json::to_string(&params)?,
                &min_faces.to_string(),
                &format!("{:?}", [camera.right, camera.up, camera.forward]),
            ]);
            let fig2 = CachedPicture::new(build, &format!("fig2_{name}"), fig2_key);
            let png = match fig2.get() {
                Some(png) => png,
                None => {
                    let ls3 = ls3_refined(m, &params.ls3, min_faces).map(|(mesh, _)| mesh);
                    let panels = fig2_panels(&params, m, ls3, &remesh, &camera);
                    // A panel that failed says why in the picture: not kept, as its
                    // reason may change while the key does not.
                    let complete = panels.iter().all(|p| p.image.is_ok());
                    let png = png_of(&[panels], (PANEL, PANEL))?;
                    if complete {
                        if let Err(e) = fig2.put(&png) {
                            tracing::warn!("{e:#}: Fig. 2 of {name} is drawn, not cached");
                        }
                    }
                    png
                }
            };
            write_atomic(&fig2_file, &png)?;
            let (fig4, diff) = fig4_panels(m, &remesh, build.from_orig(first), &camera, size);
            row = format!(
                "| {first} | {} |\n",
                diff.map_or("—".to_string(), |d| format!("{d:.4}"))
            );
            fig4
        }
        Err(e) => {
            let why = || Panel::new(first.as_str(), Err(anyhow::anyhow!("{e:#}")));
            save(dir, &format!("fig2_{name}"), &[vec![why()]], (PANEL, PANEL))?;
            vec![why()]
        }
    };
    save(dir, &format!("fig4_{name}"), &[fig4], size)?;
    let mut figures = format!(
        "### {name}\n\n![Fig. 2, {first}: original, LS3 Loop, QECD alone, LS3 Loop + QECD]({PICTURES_DIR}/fig2_{name}.png)\n\n\
         ![Fig. 4, {first}: pattern on M, on M̂, M̂'s through π_MM̂]({PICTURES_DIR}/fig4_{name}.png)\n\n"
    );
    if let Some(pair) = build
        .pairs(None, false, None)
        .into_iter()
        .find(|p| p.class == *name)
    {
        let datasets = [Dataset::Tosca, Dataset::Taco];
        let data = datasets.map(|d| PairData::read(build, d, &pair, methods));
        let pair_figures = PairFigures {
            build,
            pair: &pair,
            methods,
            camera: &camera,
            size,
        };
        // The pattern is TOSCA's B's, on both datasets.
        let rows: Vec<Vec<Panel>> = match shared(&data[0].b) {
            Ok(b) => {
                let pattern = Pattern::for_mesh(b);
                datasets
                    .iter()
                    .zip(&data)
                    .map(|(&d, data)| pair_figures.maps_row(d, &pattern, data))
                    .collect()
            }
            Err(e) => vec![vec![Panel::new(pair.path(), Err(e))]],
        };
        save(dir, &format!("maps_{name}"), &rows, size)?;
        figures += &format!(
            "![{}: B's pattern pulled back through each map, TOSCA above, TACO below]({PICTURES_DIR}/maps_{name}.png)\n\n",
            pair.path()
        );
        if !methods.is_empty() {
            let rows: Vec<Vec<Panel>> = datasets
                .iter()
                .zip(&data)
                .map(|(&d, data)| pair_figures.errors_row(scored, d, data))
                .collect();
            let img = with_error_bar(compose(&rows, size)?)?;
            write_atomic(
                &dir.join(format!("errors_{name}.png")),
                &encode_png(&img.rgb, (img.width, img.height))?,
            )?;
            figures += &format!(
                "![{}: each method's geodesic error on A, TOSCA above, TACO below]({PICTURES_DIR}/errors_{name}.png)\n\n",
                pair.path()
            );
        }
    }
    Ok(Some((row, figures)))
}

/// Fig. 2 of one mesh (`taco render-steps`): the four panels of a `fig2_CLASS.png` — the
/// mesh, LS3 Loop, QECD alone, LS3 Loop + QECD under `params` — as PNG bytes.
pub fn render_steps(mesh: &Mesh, params: &RemeshParams) -> Result<Vec<u8>> {
    let camera = Camera::framing(&mesh.bbox(), UP_AXIS, AZIMUTH, ELEVATION, 1.0);
    // One LS3 Loop for both panels that need it.
    let (ls3, both) = match crate::remesh::remesh(mesh, params) {
        Ok(r) => (Ok(r.ls3), Ok(r.mesh)),
        Err(e) => (Err(anyhow::anyhow!("{e:#}")), Err(e)),
    };
    let img = compose(
        &[fig2_panels(params, mesh, ls3, &both, &camera)],
        (PANEL, PANEL),
    )?;
    encode_png(&img.rgb, (img.width, img.height))
}

fn png_of(rows: &[Vec<Panel>], panel: (u32, u32)) -> Result<Vec<u8>> {
    let img = compose(rows, panel)?;
    encode_png(&img.rgb, (img.width, img.height))
}

fn save(dir: &Path, stem: &str, rows: &[Vec<Panel>], panel: (u32, u32)) -> Result<()> {
    write_atomic(&dir.join(format!("{stem}.png")), &png_of(rows, panel)?)
}

/// The folder of the cached pictures inside `OUT/cache/`.
const CACHED_PICTURES_DIR: &str = "pictures";

/// A picture that costs a computation the build's files do not hold (Fig. 2 remeshes its
/// shape in steps), kept in `OUT/cache/pictures/STEM.png` with its record `STEM.json`
/// (the key and the PNG's sha256), so rewriting the report recomputes nothing.
struct CachedPicture {
    cache: Cache,
    stem: String,
    key: String,
}

#[derive(Serialize, Deserialize)]
struct PictureRecord {
    png_sha256: String,
}

impl CachedPicture {
    fn new(build: &BuildFolder, stem: &str, key: String) -> CachedPicture {
        CachedPicture {
            cache: Cache::new(&build.out),
            stem: stem.to_string(),
            key,
        }
    }

    fn rel(&self, ext: &str) -> String {
        format!("{CACHED_PICTURES_DIR}/{}.{ext}", self.stem)
    }

    /// The cached PNG, when its record has this key and its bytes their digest.
    fn get(&self) -> Option<Vec<u8>> {
        let record: PictureRecord = self.cache.get(&self.rel("json"), &self.key)?;
        self.cache
            .read_companion(&self.rel("png"), &record.png_sha256)
            .ok()
    }

    /// Caches `png`: the PNG first, then its record (a crash between the two leaves a
    /// record whose digest fails, so the picture is drawn again).
    fn put(&self, png: &[u8]) -> Result<()> {
        let record = PictureRecord {
            png_sha256: self.cache.write_companion(&self.rel("png"), png)?,
        };
        self.cache.put(&self.rel("json"), &self.key, &record)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unscored_vertices_take_the_error_of_the_nearest_scored_one_along_the_edges() {
        // A strip of 5 vertices in a row (triangles 0-1-5, 1-2-6, … over a second row).
        let positions: Vec<[f64; 3]> = (0..10)
            .map(|i| [(i % 5) as f64, (i / 5) as f64, 0.0])
            .collect();
        let triangles: Vec<[u32; 3]> = (0..4)
            .flat_map(|i| [[i, i + 1, i + 5], [i + 1, i + 6, i + 5]])
            .collect();
        let mesh = Mesh::new(positions, triangles);
        let e = VertexErrors {
            vertices: vec![0, 4],
            errors: vec![0.5, 0.25],
        };
        let spread = spread_errors(&mesh, &e);
        let s = |v: f64| Some(v);
        assert_eq!(&spread[..5], &[s(0.5), s(0.5), s(0.5), s(0.25), s(0.25)]);
        assert_eq!(spread[5], s(0.5));
        assert_eq!(spread[9], s(0.25));
        // A vertex on no edge to a scored one has no error.
        let mut lone = mesh.clone();
        lone.positions.push([9.0, 9.0, 9.0]);
        assert_eq!(spread_errors(&lone, &e)[10], None);
    }

    #[test]
    fn long_words_and_lines_are_wrapped() {
        assert_eq!(wrap("a bb ccc", 4), ["a bb", "ccc"]);
        assert_eq!(wrap("abcdefghij", 4), ["abcd", "efgh", "ij"]);
    }
}
