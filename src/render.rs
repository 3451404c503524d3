//! Still pictures of meshes without a display: an orthographic camera framed from a
//! bounding box, per-vertex colours interpolated over each triangle, two-sided Lambert
//! shading under a light fixed to the camera, an optional wireframe, 2 × 2 supersampling.
//! One thread and a fixed order of f64 operations: the same bytes for any thread count
//! and run (across machines as far as their libm's `sin`, `cos` and `hypot` agree).
//!
//! Colours are RGB in [0, 1] (`[f32; 3]`, written as 8-bit sRGB values without a gamma
//! conversion); an [`Image`] holds 8-bit RGB rows from the top. Also here: the procedural [`Pattern`] of the paper's Fig. 4 (a 3-D checker over
//! a position-dependent hue) and its transfer through a vertex map.

use crate::mesh::{cross, dot, norm, sub, Aabb, Mesh};

/// Samples per pixel along each axis.
const SUPERSAMPLING: usize = 2;
/// The brightness of a surface seen edge-on to the light (the ambient floor; lighting is
/// two-sided).
const AMBIENT: f32 = 0.35;
/// Background colour.
pub const WHITE: [f32; 3] = [1.0, 1.0, 1.0];

/// An orthographic camera: the image centre, its axes and its height in world units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// World point at the image centre.
    pub center: [f64; 3],
    /// Unit vectors: image right, image up, and the view direction (into the scene).
    pub right: [f64; 3],
    pub up: [f64; 3],
    pub forward: [f64; 3],
    /// World units from the image centre to its top edge.
    pub half_height: f64,
}

fn scaled(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn unit(a: [f64; 3]) -> [f64; 3] {
    let l = norm(a);
    if l > 0.0 {
        scaled(a, 1.0 / l)
    } else {
        a
    }
}

impl Camera {
    /// A view of `bbox` whose image up is world axis `up_axis` (0 = x, 1 = y, 2 = z): from
    /// the side of the thinner horizontal axis (a quadruped from its flank, a standing
    /// human from the front), turned by `azimuth` degrees about the up axis and raised by
    /// `elevation` degrees, framed so that the whole box fits an image of width/height
    /// `aspect` with a 4 % margin. Poses of one class framed from one box share the view.
    pub fn framing(
        bbox: &Aabb,
        up_axis: usize,
        azimuth: f64,
        elevation: f64,
        aspect: f64,
    ) -> Camera {
        let extent = sub(bbox.max, bbox.min);
        let (a, b) = ((up_axis + 1) % 3, (up_axis + 2) % 3);
        let (thin, wide) = if extent[a] <= extent[b] {
            (a, b)
        } else {
            (b, a)
        };
        let mut world_up = [0.0; 3];
        world_up[up_axis] = 1.0;
        let mut towards_viewer = [0.0; 3];
        towards_viewer[thin] = -1.0;
        let mut side = [0.0; 3];
        side[wide] = 1.0;
        let (az, el) = (azimuth.to_radians(), elevation.to_radians());
        // Turn about the up axis, then raise towards it.
        let horizontal = add(scaled(towards_viewer, az.cos()), scaled(side, az.sin()));
        let back = unit(add(
            scaled(horizontal, el.cos()),
            scaled(world_up, el.sin()),
        ));
        let forward = scaled(back, -1.0);
        let right = unit(cross(forward, world_up));
        let up = cross(right, forward);
        let center = scaled(add(bbox.min, bbox.max), 0.5);
        let mut camera = Camera {
            center,
            right,
            up,
            forward,
            half_height: 1.0,
        };
        let (half_w, half_h) = camera.extent_of(bbox);
        camera.half_height = 1.04 * half_h.max(half_w / aspect).max(f64::MIN_POSITIVE);
        camera
    }

    /// Half the width and half the height of `bbox` as this camera sees it (world units).
    pub fn extent_of(&self, bbox: &Aabb) -> (f64, f64) {
        let (mut half_w, mut half_h): (f64, f64) = (0.0, 0.0);
        for corner in 0..8 {
            let p = [0, 1, 2].map(|k| {
                if corner >> k & 1 == 1 {
                    bbox.max[k]
                } else {
                    bbox.min[k]
                }
            });
            let d = sub(p, self.center);
            half_w = half_w.max(dot(d, self.right).abs());
            half_h = half_h.max(dot(d, self.up).abs());
        }
        (half_w, half_h)
    }

    /// The same orientation, centred at `center`, `half_height` world units to the top.
    pub fn close_up(&self, center: [f64; 3], half_height: f64) -> Camera {
        Camera {
            center,
            half_height,
            ..*self
        }
    }
}

/// How triangles are drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Style {
    /// Face normals (facets visible) instead of area-weighted vertex normals.
    pub flat: bool,
    /// Edges drawn `width` pixels wide in `colour`.
    pub wireframe: Option<Wireframe>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wireframe {
    pub width: f64,
    pub colour: [f32; 3],
}

/// The colour of every vertex, or one for all.
#[derive(Clone, Copy, Debug)]
pub enum Colours<'a> {
    Uniform([f32; 3]),
    PerVertex(&'a [[f32; 3]]),
}

/// 8-bit RGB pixels, rows from the top.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    pub rgb: Vec<u8>,
}

impl Image {
    pub fn filled(width: u32, height: u32, colour: [f32; 3]) -> Image {
        let px = to_u8(colour);
        Image {
            width,
            height,
            rgb: px.repeat((width * height) as usize),
        }
    }

    /// Copies `other` with its top-left corner at (`x`, `y`), clipped to this image.
    pub fn blit(&mut self, other: &Image, x: u32, y: u32) {
        let w = other.width.min(self.width.saturating_sub(x)) as usize;
        if w == 0 {
            return;
        }
        for row in 0..other.height.min(self.height.saturating_sub(y)) {
            let src = (row * other.width) as usize * 3;
            let dst = ((y + row) * self.width + x) as usize * 3;
            self.rgb[dst..dst + 3 * w].copy_from_slice(&other.rgb[src..src + 3 * w]);
        }
    }

    /// Pixels that differ from `background` by more than 8 levels in some channel.
    pub fn covered(&self, background: [f32; 3]) -> usize {
        let bg = to_u8(background);
        self.rgb
            .chunks_exact(3)
            .filter(|p| (0..3).any(|k| p[k].abs_diff(bg[k]) > 8))
            .count()
    }
}

fn to_u8(c: [f32; 3]) -> [u8; 3] {
    c.map(|x| (x.clamp(0.0, 1.0) * 255.0).round() as u8)
}

/// What the nearest triangle leaves at one sample: its index and the barycentric weights
/// of its first two corners.
#[derive(Clone, Copy)]
struct Fragment {
    depth: f32,
    triangle: u32,
    w0: f32,
    w1: f32,
}

/// Renders `mesh` into a `width` × `height` image on a white background. Triangle indices
/// must be below the vertex count (as every mesh taco reads has them) and
/// `Colours::PerVertex` must hold one colour a vertex (asserted: a caller's bug).
pub fn render(
    mesh: &Mesh,
    colours: Colours,
    camera: &Camera,
    style: &Style,
    width: u32,
    height: u32,
) -> Image {
    if let Colours::PerVertex(c) = colours {
        assert_eq!(c.len(), mesh.n_vertices(), "one colour per vertex");
    }
    let (sw, sh) = (
        width as usize * SUPERSAMPLING,
        height as usize * SUPERSAMPLING,
    );
    let scale = sh as f64 / (2.0 * camera.half_height);
    let screen: Vec<[f64; 3]> = mesh
        .positions
        .iter()
        .map(|&p| {
            let d = sub(p, camera.center);
            [
                sw as f64 / 2.0 + dot(d, camera.right) * scale,
                sh as f64 / 2.0 - dot(d, camera.up) * scale,
                dot(d, camera.forward),
            ]
        })
        .collect();
    let empty = Fragment {
        depth: f32::INFINITY,
        triangle: u32::MAX,
        w0: 0.0,
        w1: 0.0,
    };
    let mut frags = vec![empty; sw * sh];
    for (ti, t) in mesh.triangles.iter().enumerate() {
        let [a, b, c] = t.map(|i| screen[i as usize]);
        let area = edge(a, b, c);
        if area.abs() < 1e-12 {
            continue;
        }
        let x0 = a[0].min(b[0]).min(c[0]).floor().max(0.0) as usize;
        let x1 = (a[0].max(b[0]).max(c[0]).ceil().max(0.0) as usize).min(sw);
        let y0 = a[1].min(b[1]).min(c[1]).floor().max(0.0) as usize;
        let y1 = (a[1].max(b[1]).max(c[1]).ceil().max(0.0) as usize).min(sh);
        for y in y0..y1 {
            for x in x0..x1 {
                let p = [x as f64 + 0.5, y as f64 + 0.5, 0.0];
                let (w0, w1, w2) = (
                    edge(b, c, p) / area,
                    edge(c, a, p) / area,
                    edge(a, b, p) / area,
                );
                if w0 < 0.0 || w1 < 0.0 || w2 < 0.0 {
                    continue;
                }
                let depth = (w0 * a[2] + w1 * b[2] + w2 * c[2]) as f32;
                let f = &mut frags[y * sw + x];
                if depth < f.depth {
                    *f = Fragment {
                        depth,
                        triangle: ti as u32,
                        w0: w0 as f32,
                        w1: w1 as f32,
                    };
                }
            }
        }
    }
    let normals = (!style.flat).then(|| mesh.vertex_normals());
    let light = unit(add(
        add(scaled(camera.forward, -1.0), scaled(camera.up, 0.6)),
        scaled(camera.right, -0.4),
    ));
    let shade_of = |f: &Fragment| -> [f32; 3] {
        let t = mesh.triangles[f.triangle as usize];
        let w = [f.w0, f.w1, 1.0 - f.w0 - f.w1];
        let n = match &normals {
            Some(vn) => {
                let s = (0..3).fold([0.0; 3], |s, k| {
                    add(s, scaled(vn[t[k] as usize], w[k] as f64))
                });
                unit(s)
            }
            None => {
                let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
                unit(cross(sub(b, a), sub(c, a)))
            }
        };
        let lambert = AMBIENT + (1.0 - AMBIENT) * dot(n, light).abs() as f32;
        let base = match colours {
            Colours::Uniform(c) => c,
            Colours::PerVertex(cs) => (0..3).fold([0.0f32; 3], |s, k| {
                let c = cs[t[k] as usize];
                [s[0] + w[k] * c[0], s[1] + w[k] * c[1], s[2] + w[k] * c[2]]
            }),
        };
        let mut out = base.map(|x| x * lambert);
        if let Some(wire) = style.wireframe {
            let corners = t.map(|i| screen[i as usize]);
            let doubled = edge(corners[0], corners[1], corners[2]).abs();
            // Distance to the edge opposite corner k: w_k × (twice the area) / its length.
            let near = (0..3)
                .map(|k| {
                    let (p, q) = (corners[(k + 1) % 3], corners[(k + 2) % 3]);
                    let len = (p[0] - q[0]).hypot(p[1] - q[1]);
                    w[k] as f64 * doubled / len.max(1e-12)
                })
                .fold(f64::INFINITY, f64::min);
            if near < wire.width * SUPERSAMPLING as f64 / 2.0 {
                out = wire.colour;
            }
        }
        out
    };
    let mut image = Image::filled(width, height, WHITE);
    let weight = 1.0 / (SUPERSAMPLING * SUPERSAMPLING) as f32;
    for y in 0..height as usize {
        for x in 0..width as usize {
            let mut sum = [0.0f32; 3];
            for dy in 0..SUPERSAMPLING {
                for dx in 0..SUPERSAMPLING {
                    let f = &frags[(y * SUPERSAMPLING + dy) * sw + x * SUPERSAMPLING + dx];
                    let c = if f.triangle == u32::MAX {
                        WHITE
                    } else {
                        shade_of(f)
                    };
                    for k in 0..3 {
                        sum[k] += c[k] * weight;
                    }
                }
            }
            let px = to_u8(sum);
            let i = (y * width as usize + x) * 3;
            image.rgb[i..i + 3].copy_from_slice(&px);
        }
    }
    image
}

/// Twice the signed area of (a, b, p) on the screen (x, y only).
fn edge(a: [f64; 3], b: [f64; 3], p: [f64; 3]) -> f64 {
    (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])
}

/// The paper's Fig. 4 pattern: a hue that follows the position in a box (red along x,
/// green along y, blue along z, each from 0.25 to 1) darkened on every other cell of a
/// 3-D checker of side `cell` (world units). A function of 3-D position only, so M and its
/// remesh M̂ show the same pattern where their surfaces agree.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Pattern {
    pub min: [f64; 3],
    pub extent: [f64; 3],
    pub cell: f64,
}

/// Checker side of [`Pattern::for_mesh`], in mean edge lengths.
pub const PATTERN_CELL_EDGES: f64 = 6.0;
/// Brightness of the dark checker cells.
const DARK_CELL: f32 = 0.45;

impl Pattern {
    /// The pattern over `mesh`'s bounding box, with cells [`PATTERN_CELL_EDGES`] mean edge
    /// lengths wide.
    pub fn for_mesh(mesh: &Mesh) -> Pattern {
        let bbox = mesh.bbox();
        let edges = mesh.edges();
        let mean_edge = edges
            .iter()
            .map(|&(a, b)| norm(sub(mesh.positions[a as usize], mesh.positions[b as usize])))
            .sum::<f64>()
            / edges.len().max(1) as f64;
        Pattern {
            min: bbox.min,
            extent: sub(bbox.max, bbox.min),
            cell: (PATTERN_CELL_EDGES * mean_edge).max(f64::MIN_POSITIVE),
        }
    }

    pub fn colour(&self, p: [f64; 3]) -> [f32; 3] {
        let parity = (0..3)
            .map(|k| (p[k] / self.cell).floor() as i64)
            .sum::<i64>()
            .rem_euclid(2);
        let factor = if parity == 0 { 1.0 } else { DARK_CELL };
        [0, 1, 2].map(|k| {
            let t = if self.extent[k] > 0.0 {
                ((p[k] - self.min[k]) / self.extent[k]).clamp(0.0, 1.0)
            } else {
                0.5
            };
            (0.25 + 0.75 * t as f32) * factor
        })
    }

    /// The pattern at every vertex of `mesh`.
    pub fn on(&self, mesh: &Mesh) -> Vec<[f32; 3]> {
        mesh.positions.iter().map(|&p| self.colour(p)).collect()
    }

    /// The pattern of `target` pulled back through `map` (per source vertex, its 0-based
    /// image on `target`): source vertex x gets the colour at `target`'s vertex `map[x]`;
    /// `None` when an image is out of range.
    pub fn pulled_back(&self, target: &Mesh, map: &[u32]) -> Option<Vec<[f32; 3]>> {
        map.iter()
            .map(|&y| target.positions.get(y as usize).map(|&p| self.colour(p)))
            .collect()
    }
}

/// Mean over vertices of the Euclidean RGB distance between two colourings (0 … √3).
pub fn colour_difference(a: &[[f32; 3]], b: &[[f32; 3]]) -> f64 {
    assert_eq!(a.len(), b.len(), "colourings of one mesh");
    let sum: f64 = a
        .iter()
        .zip(b)
        .map(|(p, q)| {
            (0..3)
                .map(|k| ((p[k] - q[k]) as f64).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .sum();
    sum / a.len().max(1) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> Mesh {
        Mesh::new(
            vec![
                [-1.0, -1.0, 0.0],
                [1.0, -1.0, 0.0],
                [1.0, 1.0, 0.0],
                [-1.0, 1.0, 0.0],
            ],
            vec![[0, 1, 2], [0, 2, 3]],
        )
    }

    fn front_camera(half_height: f64) -> Camera {
        Camera {
            center: [0.0; 3],
            right: [1.0, 0.0, 0.0],
            up: [0.0, 1.0, 0.0],
            forward: [0.0, 0.0, -1.0],
            half_height,
        }
    }

    #[test]
    fn a_square_filling_half_the_height_covers_a_quarter_of_the_image() {
        let style = Style {
            flat: true,
            wireframe: None,
        };
        let img = render(
            &square(),
            Colours::Uniform([1.0, 0.0, 0.0]),
            &front_camera(2.0),
            &style,
            40,
            40,
        );
        // The square spans pixels 10..30 in both directions.
        assert_eq!(img.covered(WHITE), 400);
        let centre = &img.rgb[(20 * 40 + 20) * 3..(20 * 40 + 20) * 3 + 3];
        assert!(
            centre[0] > 200 && centre[1] < 20 && centre[2] < 20,
            "{centre:?}"
        );
    }

    #[test]
    fn the_nearer_surface_hides_the_farther_one() {
        let mut m = square();
        // A second, smaller square behind the first (forward is −z: larger z is nearer).
        let n = m.positions.len() as u32;
        m.positions.extend([
            [-0.5, -0.5, -1.0],
            [0.5, -0.5, -1.0],
            [0.5, 0.5, -1.0],
            [-0.5, 0.5, -1.0],
        ]);
        m.triangles.extend([[n, n + 1, n + 2], [n, n + 2, n + 3]]);
        let colours: Vec<[f32; 3]> = (0..8)
            .map(|i| {
                if i < 4 {
                    [0.0, 0.0, 1.0]
                } else {
                    [1.0, 0.0, 0.0]
                }
            })
            .collect();
        let style = Style {
            flat: true,
            wireframe: None,
        };
        let img = render(
            &m,
            Colours::PerVertex(&colours),
            &front_camera(2.0),
            &style,
            40,
            40,
        );
        let centre = &img.rgb[(20 * 40 + 20) * 3..(20 * 40 + 20) * 3 + 3];
        assert!(centre[2] > 200 && centre[0] < 20, "{centre:?}");
    }

    #[test]
    fn the_wireframe_darkens_the_edges_only() {
        let style = Style {
            flat: true,
            wireframe: Some(Wireframe {
                width: 1.0,
                colour: [0.0; 3],
            }),
        };
        let img = render(
            &square(),
            Colours::Uniform([1.0; 3]),
            &front_camera(2.0),
            &style,
            40,
            40,
        );
        let dark = |x: usize, y: usize| img.rgb[(y * 40 + x) * 3] < 128;
        assert!(
            dark(10, 20) && dark(20, 10) && dark(20, 19),
            "border and diagonal"
        );
        assert!(!dark(25, 15) && !dark(15, 25), "inside a triangle");
    }

    #[test]
    fn framing_fits_the_box_and_looks_along_the_thin_axis() {
        let bbox = Aabb {
            min: [-1.0, -10.0, 0.0],
            max: [1.0, 10.0, 8.0],
        };
        let c = Camera::framing(&bbox, 2, 0.0, 0.0, 2.0);
        assert_eq!(c.forward, [1.0, 0.0, 0.0]);
        assert_eq!(c.up, [0.0, 0.0, 1.0]);
        // 20 wide at aspect 2 needs 5 up, 8 tall needs 4: the width decides.
        assert!((c.half_height - 1.04 * 5.0).abs() < 1e-12);
    }

    #[test]
    fn the_pattern_alternates_between_cells_and_follows_position() {
        let p = Pattern {
            min: [0.0; 3],
            extent: [1.0; 3],
            cell: 0.1,
        };
        let a = p.colour([0.05, 0.05, 0.05]);
        let b = p.colour([0.15, 0.05, 0.05]);
        assert!((b[1] / a[1] - DARK_CELL).abs() < 1e-6);
        assert!(p.colour([0.95, 0.05, 0.05])[0] > a[0]);
        let m = square();
        assert_eq!(p.pulled_back(&m, &[0, 9]), None);
        let same = p.on(&m);
        assert_eq!(
            colour_difference(&same, &p.pulled_back(&m, &[0, 1, 2, 3]).unwrap()),
            0.0
        );
    }
}
