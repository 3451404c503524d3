//! Challenge tracks (`taco build --track NAME[:PARAM=VALUE,…]`, `docs/tracks.md`): how a
//! build derives each pose's data from its original, beyond the paper's remesh.
//!
//! A track is deterministic: whatever it draws for a shape is seeded by the track's `seed`
//! and the shape's name, so a shape gets the same data whatever else is built with it,
//! in any order and on any number of threads. Its parameters are recorded in the manifest.

use std::collections::BTreeMap;

use anyhow::{bail, Result};
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use crate::mesh::Mesh;
use crate::remesh::{remesh, remesh_refined, Preset, RemeshParams, Remeshed, Target};

/// The tracks and their parameters, for messages and `--help`.
pub const TRACKS: &str = "paper, strong, resolution[:min=F,max=F,seed=N], noise[:sigma=F,seed=N], \
     partial[:keep=F,seed=N], pointcloud[:density=F,seed=N]";

/// The densities `pointcloud` accepts (points per remesh vertex).
pub const DENSITY_RANGE: (f64, f64) = (0.05, 2.0);

/// Fewest vertices of a part or points of a cloud: the methods' eigenbasis has 101
/// eigenpairs besides the constant.
fn min_vertices() -> usize {
    crate::spectral::EigenSettings::default().k + 1
}

/// Smallest and largest resolution factor accepted: below 0.1 QECD leaves too few
/// triangles to carry a TOSCA pose's limbs; above 4 the full Loop iterations it needs
/// (×4 faces each) outgrow memory on the dense poses (a michael pose at ×4 passes 1.6 M
/// faces before QECD).
pub const RESOLUTION_RANGE: (f64, f64) = (0.1, 4.0);

/// Largest noise level accepted (in mean edge lengths): beyond it the noise folds the
/// surface over itself everywhere.
pub const MAX_NOISE: f64 = 2.0;

/// A track: what `taco build` makes of each shape.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "name", rename_all = "snake_case")]
pub enum Track {
    /// The paper's build: the remeshing parameters as given.
    #[default]
    Paper,
    /// The `strong` preset (LS3 at 0.15 % of the diagonal): connectivity changed on every
    /// class, dense ones included.
    Strong,
    /// Every pose remeshed to its own size: QECD to `factor` × the original's face count,
    /// factor drawn log-uniformly in [`min`, `max`] per shape (seeded by `seed` and the
    /// shape's name). Where LS3 Loop leaves fewer faces than the target, full Loop
    /// iterations (threshold 0) follow until it does not.
    Resolution { min: f64, max: f64, seed: u64 },
    /// The paper's remesh with every vertex moved along its area-weighted normal by a
    /// Gaussian draw of standard deviation `sigma` × the remesh's mean edge length (seeded
    /// by `seed` and the shape's name; vertex order). The methods get the noisy mesh
    /// (`data/NAME.off`); correspondences are the remesh's (noise moves vertices, not
    /// correspondences), and geodesics are measured on the clean remesh.
    Noise { sigma: f64, seed: u64 },
    /// The paper's remesh, and a part of it for the PARTIAL pairs (partial Ã → full B̂,
    /// the SHREC'16 partial convention): the faces on one side of a plane of drawn
    /// direction (seeded by `seed` and the shape's name), placed so that they hold `keep`
    /// of the area, then their largest connected component ([`cut`]). TOSCA, TACO and
    /// MIXED are the paper's; the part is `data/NAME.off` with
    /// `data/NAME.to_remesh.txt` (π_ÃÂ, the inclusion).
    Partial { keep: f64, seed: u64 },
    /// The paper's remesh, and points on its surface for the POINTS pairs (cloud → cloud,
    /// no faces given to the methods): a Poisson-disk sample of about `density` × the
    /// remesh's vertex count ([`poisson_disk`], seeded by `seed` and the shape's name),
    /// `data/NAME.off` without faces, with π_XM̂ (`data/NAME.to_remesh.txt`, each point's
    /// nearest remesh vertex) and π_M̂X (`data/NAME.from_remesh.txt`, each remesh vertex's
    /// nearest point).
    #[serde(rename = "pointcloud")]
    PointCloud { density: f64, seed: u64 },
}

/// The data of a shape on a track, when it is not the remesh itself.
pub enum TrackData {
    /// The remesh's vertices moved (`noise`): vertex for vertex the remesh's.
    Moved(Mesh),
    /// A part of the remesh (`partial`): `to_remesh[i]` is the remesh vertex that the
    /// part's vertex `i` is (0-based, increasing).
    Part { mesh: Mesh, to_remesh: Vec<u32> },
    /// Points on the remesh's surface (`pointcloud`), with each point's nearest remesh
    /// vertex and each remesh vertex's nearest point (0-based).
    Points {
        points: Vec<[f64; 3]>,
        to_remesh: Vec<u32>,
        from_remesh: Vec<u32>,
    },
}

impl Track {
    pub fn is_paper(&self) -> bool {
        *self == Track::Paper
    }

    /// Whether the track derives data with vertices of its own from each remesh (a part
    /// on `partial` with keep < 1, a cloud on `pointcloud`), matched as pairs of their own.
    pub fn derives_data(&self) -> bool {
        match *self {
            Track::Partial { keep, .. } => keep < 1.0,
            Track::PointCloud { .. } => true,
            _ => false,
        }
    }

    /// The track's name as given on the command line.
    pub fn name(&self) -> &'static str {
        match self {
            Track::Paper => "paper",
            Track::Strong => "strong",
            Track::Resolution { .. } => "resolution",
            Track::Noise { .. } => "noise",
            Track::Partial { .. } => "partial",
            Track::PointCloud { .. } => "pointcloud",
        }
    }

    /// The remeshing parameters of the track from the ones given (`base`): `strong` takes
    /// the strong preset's LS3, the others keep `base`.
    pub fn params(&self, base: &RemeshParams) -> RemeshParams {
        match self {
            Track::Strong => RemeshParams {
                ls3: RemeshParams::preset(Preset::Strong).ls3,
                decimate: base.decimate.clone(),
            },
            Track::Paper
            | Track::Resolution { .. }
            | Track::Noise { .. }
            | Track::Partial { .. }
            | Track::PointCloud { .. } => base.clone(),
        }
    }

    /// The size factor of shape `name` (1 outside the `resolution` track): a fraction of
    /// the original's face count.
    pub fn resolution_factor(&self, name: &str) -> f64 {
        let Track::Resolution { min, max, seed } = *self else {
            return 1.0;
        };
        if min == max {
            return min;
        }
        let u = unit_draw(seed, "resolution", name);
        (min.ln() + u * (max.ln() - min.ln())).exp()
    }

    /// The remeshing parameters of shape `name` (`params`: [`Self::params`]): with a
    /// resolution factor other than 1, QECD's target becomes that fraction of the
    /// original's faces.
    pub fn shape_params(&self, params: &RemeshParams, name: &str) -> RemeshParams {
        let factor = self.resolution_factor(name);
        let mut p = params.clone();
        if factor != 1.0 {
            if let Some(q) = p.decimate.as_mut() {
                q.target = Target::Fraction(factor);
            }
        }
        p
    }

    /// The faces LS3 Loop must leave for shape `name` (`original_faces`: its original's),
    /// the rest made by full Loop iterations ([`remesh_refined`]): the resolution target
    /// above ×1, else 0.
    pub fn min_faces(&self, name: &str, original_faces: usize) -> usize {
        match self.target_faces(name, original_faces) {
            Some(target) if target > original_faces => target,
            _ => 0,
        }
    }

    /// QECD's face target for shape `name` when the track sets one (a resolution factor
    /// other than 1): round(factor × `original_faces`).
    fn target_faces(&self, name: &str, original_faces: usize) -> Option<usize> {
        let factor = self.resolution_factor(name);
        (factor != 1.0).then(|| (factor * original_faces as f64).round() as usize)
    }

    /// Shape `name` remeshed for this track (`original`: its mesh; `params`:
    /// [`Self::params`]). A resolution target that QECD stops short of (it runs out of
    /// collapses) by more than 2 % is this shape's failure.
    pub fn remesh(&self, original: &Mesh, params: &RemeshParams, name: &str) -> Result<Remeshed> {
        let faces = original.n_faces();
        let Some(target) = self.target_faces(name, faces) else {
            return remesh(original, params);
        };
        let factor = self.resolution_factor(name);
        let r = remesh_refined(
            original,
            &self.shape_params(params, name),
            self.min_faces(name, faces),
        )?;
        if r.mesh.n_faces() > target + target / 50 {
            bail!(
                "QECD stopped at {} faces, above its target of {target} (×{factor:.3} of the \
                 original's {} faces)",
                r.mesh.n_faces(),
                original.n_faces()
            );
        }
        Ok(r)
    }

    /// The data of shape `name` when it is not the remesh `remesh` itself: on `noise`
    /// (σ > 0) the noisy remesh, on `partial` (keep < 1) its part, on `pointcloud` points
    /// on it. A part or cloud too small for the methods' eigenbasis is this shape's
    /// failure.
    pub fn data(&self, remesh: &Mesh, name: &str) -> Result<Option<TrackData>> {
        match *self {
            Track::Noise { sigma, seed } if sigma > 0.0 => {
                Ok(Some(TrackData::Moved(noisy(remesh, sigma, seed, name))))
            }
            Track::Partial { keep, seed } if keep < 1.0 => {
                let mut rng =
                    rand_chacha::ChaCha8Rng::seed_from_u64(draw_seed(seed, "partial", name));
                let direction = loop {
                    let d: [f64; 3] = std::array::from_fn(|_| rng.sample(StandardNormal));
                    let n = crate::mesh::norm(d);
                    if n > 1e-9 {
                        break [d[0] / n, d[1] / n, d[2] / n];
                    }
                };
                let (mesh, to_remesh) = cut(remesh, direction, keep);
                if mesh.n_vertices() < min_vertices() {
                    bail!(
                        "the cut (keep={keep}, direction {direction:.3?}) leaves {} vertices, \
                         fewer than the {} the methods' eigenbasis needs",
                        mesh.n_vertices(),
                        min_vertices()
                    );
                }
                Ok(Some(TrackData::Part { mesh, to_remesh }))
            }
            Track::PointCloud { density, seed } => {
                let count = (density * remesh.n_vertices() as f64).round() as usize;
                let mut rng =
                    rand_chacha::ChaCha8Rng::seed_from_u64(draw_seed(seed, "pointcloud", name));
                let points = poisson_disk(remesh, count, &mut rng);
                if points.len() < min_vertices() {
                    bail!(
                        "the sample has {} points (density={density} of {} vertices), fewer \
                         than the {} the methods' eigenbasis needs",
                        points.len(),
                        remesh.n_vertices(),
                        min_vertices()
                    );
                }
                let to_remesh = crate::nn::nearest_map(&remesh.positions, &points)?;
                let from_remesh = crate::nn::nearest_map(&points, &remesh.positions)?;
                Ok(Some(TrackData::Points {
                    points,
                    to_remesh,
                    from_remesh,
                }))
            }
            _ => Ok(None),
        }
    }

    /// Whether the remeshing options given can serve this track: `resolution` sets QECD's
    /// target itself, so it needs decimation on and its target left at the default.
    pub fn check_params(&self, base: &RemeshParams) -> Result<(), String> {
        if let Track::Resolution { .. } = self {
            match &base.decimate {
                None => return Err("track resolution decimates: drop --no-decimate".into()),
                Some(q) if q.target != Target::OriginalFaces => {
                    return Err("track resolution sets the QECD target of each shape: drop \
                         --target-faces, --target-vertices and --target-fraction"
                        .into())
                }
                Some(_) => {}
            }
        }
        Ok(())
    }
}

/// `remesh` with every vertex moved along its area-weighted normal by a Gaussian draw of
/// standard deviation `sigma` × its mean edge length (vertex order).
fn noisy(remesh: &Mesh, sigma: f64, seed: u64, name: &str) -> Mesh {
    let scale = sigma * remesh.mean_edge_length();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(draw_seed(seed, "noise", name));
    let normals = remesh.vertex_normals();
    let positions = remesh
        .positions
        .iter()
        .zip(&normals)
        .map(|(p, n)| {
            let h: f64 = scale * rng.sample::<f64, _>(StandardNormal);
            [p[0] + h * n[0], p[1] + h * n[1], p[2] + h * n[2]]
        })
        .collect();
    Mesh::new(positions, remesh.triangles.clone())
}

/// The part of `mesh` that a plane cut keeps: its faces in decreasing order of
/// `direction`·centroid (ties: lower face first) until they hold `keep` of the area, then
/// the largest connected component of those (by area; faces joined through shared
/// vertices; ties: the component of the lowest vertex). Returns the part, its vertices in
/// `mesh`'s order, and per part vertex its 0-based vertex of `mesh`.
pub fn cut(mesh: &Mesh, direction: [f64; 3], keep: f64) -> (Mesh, Vec<u32>) {
    let n_faces = mesh.n_faces();
    let height = |t: &[u32; 3]| -> f64 {
        let c = t.iter().fold([0.0; 3], |acc, &v| {
            let p = mesh.positions[v as usize];
            [acc[0] + p[0], acc[1] + p[1], acc[2] + p[2]]
        });
        crate::mesh::dot(c, direction) / 3.0
    };
    let heights: Vec<f64> = mesh.triangles.iter().map(height).collect();
    let areas: Vec<f64> = mesh
        .triangles
        .iter()
        .map(|t| mesh.triangle_area(t))
        .collect();
    let mut order: Vec<usize> = (0..n_faces).collect();
    order.sort_by(|&a, &b| heights[b].total_cmp(&heights[a]).then(a.cmp(&b)));
    let wanted = keep * areas.iter().sum::<f64>();
    let mut kept = vec![false; n_faces];
    let mut area = 0.0;
    for &f in &order {
        if area >= wanted {
            break;
        }
        kept[f] = true;
        area += areas[f];
    }
    // Components of the kept faces, by union-find over their vertices.
    let mut parent: Vec<u32> = (0..mesh.n_vertices() as u32).collect();
    fn root(parent: &mut [u32], mut v: u32) -> u32 {
        while parent[v as usize] != v {
            let up = parent[parent[v as usize] as usize];
            parent[v as usize] = up;
            v = up;
        }
        v
    }
    for (t, _) in mesh.triangles.iter().zip(&kept).filter(|(_, &k)| k) {
        for w in &t[1..] {
            let (a, b) = (root(&mut parent, t[0]), root(&mut parent, *w));
            if a != b {
                parent[a.max(b) as usize] = a.min(b);
            }
        }
    }
    let mut component_area: BTreeMap<u32, f64> = BTreeMap::new();
    for (f, t) in mesh.triangles.iter().enumerate().filter(|(f, _)| kept[*f]) {
        *component_area.entry(root(&mut parent, t[0])).or_default() += areas[f];
    }
    let largest = component_area
        .iter()
        .fold(None, |best: Option<(u32, f64)>, (&r, &a)| match best {
            Some((_, b)) if b >= a => best,
            _ => Some((r, a)),
        })
        .map(|(r, _)| r);
    let faces: Vec<[u32; 3]> = mesh
        .triangles
        .iter()
        .enumerate()
        .filter(|(f, t)| kept[*f] && Some(root(&mut parent, t[0])) == largest)
        .map(|(_, t)| *t)
        .collect();
    let mut used = vec![false; mesh.n_vertices()];
    for v in faces.iter().flatten() {
        used[*v as usize] = true;
    }
    let to_remesh: Vec<u32> = (0..mesh.n_vertices() as u32)
        .filter(|&v| used[v as usize])
        .collect();
    let mut from_remesh = vec![u32::MAX; mesh.n_vertices()];
    for (i, &v) in to_remesh.iter().enumerate() {
        from_remesh[v as usize] = i as u32;
    }
    let positions = to_remesh
        .iter()
        .map(|&v| mesh.positions[v as usize])
        .collect();
    let triangles = faces
        .iter()
        .map(|t| t.map(|v| from_remesh[v as usize]))
        .collect();
    (Mesh::new(positions, triangles), to_remesh)
}

/// About `count` points on the surface of `mesh`, none closer to another than r =
/// 0.75·√(area / count): candidates drawn uniformly by area (8 per point wanted), each kept
/// when no point kept before it lies within r (dart throwing, in the order drawn). Their
/// density is the surface's own, not the mesh's vertices'.
pub fn poisson_disk(mesh: &Mesh, count: usize, rng: &mut impl Rng) -> Vec<[f64; 3]> {
    let areas: Vec<f64> = mesh
        .triangles
        .iter()
        .map(|t| mesh.triangle_area(t))
        .collect();
    let mut cumulative = Vec::with_capacity(areas.len());
    let mut total = 0.0;
    for a in &areas {
        total += a;
        cumulative.push(total);
    }
    if count == 0 || total <= 0.0 {
        return Vec::new();
    }
    let r = 0.75 * (total / count as f64).sqrt();
    let cell = |p: &[f64; 3]| p.map(|x| (x / r).floor() as i64);
    let mut grid: std::collections::HashMap<[i64; 3], Vec<u32>> = Default::default();
    let mut points: Vec<[f64; 3]> = Vec::new();
    for _ in 0..8 * count {
        let u: f64 = rng.random::<f64>() * total;
        let f = cumulative.partition_point(|&c| c <= u).min(areas.len() - 1);
        let (s, t): (f64, f64) = (rng.random::<f64>().sqrt(), rng.random());
        let [a, b, c] = mesh.triangles[f].map(|v| mesh.positions[v as usize]);
        let p: [f64; 3] =
            std::array::from_fn(|i| (1.0 - s) * a[i] + s * (1.0 - t) * b[i] + s * t * c[i]);
        let home = cell(&p);
        let near = (0..27).any(|n| {
            let key = [
                home[0] + n % 3 - 1,
                home[1] + n / 3 % 3 - 1,
                home[2] + n / 9 - 1,
            ];
            grid.get(&key).is_some_and(|list| {
                list.iter()
                    .any(|&q| crate::mesh::dist(points[q as usize], p) < r)
            })
        });
        if !near {
            grid.entry(home).or_default().push(points.len() as u32);
            points.push(p);
        }
    }
    points
}

/// A number in [0, 1) drawn for track `what` from `seed` and `name` (53 bits of
/// [`draw_seed`]).
fn unit_draw(seed: u64, what: &str, name: &str) -> f64 {
    (draw_seed(seed, what, name) >> 11) as f64 / (1u64 << 53) as f64
}

/// The seed of a random stream of track `what` for shape `name` (64 bits of a sha256).
fn draw_seed(seed: u64, what: &str, name: &str) -> u64 {
    let digest = crate::io::sha256_hex(format!("track {what} {seed} {name}").as_bytes());
    u64::from_str_radix(&digest[..16], 16).expect("hex digest")
}

impl std::fmt::Display for Track {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Track::Resolution { min, max, seed } => {
                write!(f, "resolution:min={min},max={max},seed={seed}")
            }
            Track::Noise { sigma, seed } => write!(f, "noise:sigma={sigma},seed={seed}"),
            Track::Partial { keep, seed } => write!(f, "partial:keep={keep},seed={seed}"),
            Track::PointCloud { density, seed } => {
                write!(f, "pointcloud:density={density},seed={seed}")
            }
            other => f.write_str(other.name()),
        }
    }
}

impl std::str::FromStr for Track {
    type Err = String;

    /// `NAME` or `NAME:PARAM=VALUE,…` (see [`TRACKS`]); every parameter has a default.
    fn from_str(s: &str) -> Result<Track, String> {
        let (name, params) = match s.split_once(':') {
            Some((n, p)) => (n.trim(), p),
            None => (s.trim(), ""),
        };
        let mut values = Params::parse(name, params)?;
        let track = match name {
            "paper" => Track::Paper,
            "strong" => Track::Strong,
            "resolution" => {
                let (lo, hi) = RESOLUTION_RANGE;
                let min = values.number("min", 0.3)?;
                let max = values.number("max", 3.0)?;
                let seed = values.seed()?;
                for (what, v) in [("min", min), ("max", max)] {
                    if !(lo..=hi).contains(&v) {
                        return Err(format!(
                            "track resolution: {what}={v} is outside [{lo}, {hi}] (a factor of \
                             the original's face count)"
                        ));
                    }
                }
                if min > max {
                    return Err(format!("track resolution: min={min} is above max={max}"));
                }
                Track::Resolution { min, max, seed }
            }
            "noise" => {
                let sigma = values.number("sigma", 0.3)?;
                let seed = values.seed()?;
                if !(0.0..=MAX_NOISE).contains(&sigma) {
                    return Err(format!(
                        "track noise: sigma={sigma} is outside [0, {MAX_NOISE}] (in mean edge \
                         lengths of the remesh)"
                    ));
                }
                Track::Noise { sigma, seed }
            }
            "partial" => {
                let keep = values.number("keep", 0.7)?;
                let seed = values.seed()?;
                if !(keep > 0.0 && keep <= 1.0) {
                    return Err(format!(
                        "track partial: keep={keep} is outside (0, 1] (the share of the \
                         remesh's area that the cut keeps)"
                    ));
                }
                Track::Partial { keep, seed }
            }
            "pointcloud" => {
                let (lo, hi) = DENSITY_RANGE;
                let density = values.number("density", 0.5)?;
                let seed = values.seed()?;
                if !(lo..=hi).contains(&density) {
                    return Err(format!(
                        "track pointcloud: density={density} is outside [{lo}, {hi}] (points \
                         per vertex of the remesh)"
                    ));
                }
                Track::PointCloud { density, seed }
            }
            _ => return Err(format!("unknown track '{name}': the tracks are {TRACKS}")),
        };
        values.finish(name)?;
        Ok(track)
    }
}

/// The `PARAM=VALUE` list of a track, taken out as the track reads them.
struct Params(Vec<(String, String)>);

impl Params {
    fn parse(track: &str, list: &str) -> Result<Params, String> {
        let mut pairs: Vec<(String, String)> = Vec::new();
        for item in list.split(',').map(str::trim).filter(|i| !i.is_empty()) {
            let Some((k, v)) = item.split_once('=') else {
                return Err(format!(
                    "track {track}: '{item}' is not PARAM=VALUE (the tracks are {TRACKS})"
                ));
            };
            let k = k.trim().to_string();
            if pairs.iter().any(|(seen, _)| *seen == k) {
                return Err(format!("track {track}: {k} is given twice"));
            }
            pairs.push((k, v.trim().to_string()));
        }
        Ok(Params(pairs))
    }

    fn take(&mut self, key: &str) -> Option<String> {
        let i = self.0.iter().position(|(k, _)| k == key)?;
        Some(self.0.remove(i).1)
    }

    fn number(&mut self, key: &str, default: f64) -> Result<f64, String> {
        match self.take(key) {
            None => Ok(default),
            Some(v) => v
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| {
                    format!("{key}={v} is not a finite number (the tracks are {TRACKS})")
                }),
        }
    }

    fn seed(&mut self) -> Result<u64, String> {
        match self.take("seed") {
            None => Ok(0),
            Some(v) => v
                .parse::<u64>()
                .map_err(|_| format!("seed={v} is not a whole number >= 0")),
        }
    }

    /// Refuses what the track did not read.
    fn finish(self, track: &str) -> Result<(), String> {
        match self.0.first() {
            None => Ok(()),
            Some((k, _)) => Err(format!(
                "track {track} has no parameter '{k}' (the tracks are {TRACKS})"
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tracks_parse_with_defaults_and_refuse_what_they_do_not_know() {
        assert_eq!("paper".parse::<Track>().unwrap(), Track::Paper);
        assert_eq!(
            "resolution".parse::<Track>().unwrap(),
            Track::Resolution {
                min: 0.3,
                max: 3.0,
                seed: 0
            }
        );
        let t: Track = "resolution:max=2, seed=7".parse().unwrap();
        assert_eq!(
            t,
            Track::Resolution {
                min: 0.3,
                max: 2.0,
                seed: 7
            }
        );
        assert_eq!(t.to_string().parse::<Track>().unwrap(), t);
        for (bad, says) in [
            ("noisy", "unknown track 'noisy'"),
            ("paper:x=1", "track paper has no parameter 'x'"),
            ("resolution:min=0.01", "min=0.01 is outside [0.1, 4]"),
            ("resolution:min=2,max=1", "min=2 is above max=1"),
            ("resolution:min", "'min' is not PARAM=VALUE"),
            ("resolution:seed=-1", "seed=-1 is not a whole number"),
            ("resolution:max=1,max=2", "max is given twice"),
        ] {
            let e = bad.parse::<Track>().unwrap_err();
            assert!(e.contains(says), "{bad}: {e}");
        }
    }

    #[test]
    fn resolution_factors_are_log_uniform_in_range_and_depend_on_name_and_seed_only() {
        let t = Track::Resolution {
            min: 0.3,
            max: 3.0,
            seed: 0,
        };
        let factors: Vec<f64> = (0..2000)
            .map(|i| t.resolution_factor(&format!("shape{i}")))
            .collect();
        assert!(factors.iter().all(|f| (0.3..3.0).contains(f)));
        // log-uniform: half of them below the geometric mean √(0.3·3) ≈ 0.949.
        let below = factors.iter().filter(|&&f| f < 0.9f64.sqrt()).count();
        assert!((900..1100).contains(&below), "{below} of 2000");
        // Pinned: the resolution track's vertex counts (and results) depend on it.
        const PINNED_WOLF0: f64 = 0.42014083630605936;
        assert_eq!(t.resolution_factor("wolf0"), PINNED_WOLF0);
        let reseeded = Track::Resolution {
            min: 0.3,
            max: 3.0,
            seed: 1,
        };
        assert_ne!(
            t.resolution_factor("wolf0"),
            reseeded.resolution_factor("wolf0")
        );
        let fixed = Track::Resolution {
            min: 1.0,
            max: 1.0,
            seed: 0,
        };
        let p = RemeshParams::default();
        assert_eq!(fixed.shape_params(&fixed.params(&p), "wolf0"), p);
    }
}
