//! Stage 1: remeshing as the paper does it, LS3 Loop subdivision then Quadric Edge
//! Collapse Decimation back to the original size (MeshLab's filters, reimplemented on
//! OpenMesh in `cpp/src/om_ls3.cpp` and `cpp/src/om_qecd.cpp`; behaviour specified in
//! `docs/remeshing.md`).
//!
//! Lengths are in the mesh's own units; relative lengths are fractions of the input's
//! bounding-box diagonal.

use std::time::Instant;

use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};

use crate::ffi::openmesh as ffi;
use crate::mesh::Mesh;

/// Edge-length threshold of LS3 Loop: edges longer than it are split.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Threshold {
    /// Fraction of the input's bbox diagonal (MeshLab's default: 0.01, shown as "1%").
    Relative(f64),
    /// Absolute length in mesh units.
    Absolute(f64),
}

impl Threshold {
    /// The length used, rounded through float32 as MeshLab stores its parameters.
    pub fn length(&self, diagonal: f64) -> f64 {
        let l = match *self {
            Threshold::Relative(f) => f * diagonal,
            Threshold::Absolute(l) => l,
        };
        l as f32 as f64
    }
}

impl std::str::FromStr for Threshold {
    type Err = String;
    /// `1%` (of the bbox diagonal) or an absolute length such as `0.25`.
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || {
            format!("'{s}' is not a threshold: give a percentage of the bbox diagonal (1%) or a length (0.02)")
        };
        let t = if let Some(p) = s.trim().strip_suffix('%') {
            Threshold::Relative(p.trim().parse::<f64>().map_err(|_| bad())? / 100.0)
        } else {
            Threshold::Absolute(s.trim().parse::<f64>().map_err(|_| bad())?)
        };
        match t {
            Threshold::Relative(v) | Threshold::Absolute(v) if v.is_finite() && v >= 0.0 => Ok(t),
            _ => Err(bad()),
        }
    }
}

/// The ranges of the remeshing parameters, shared by the command line, the C API and
/// [`RemeshParams::validate`]: each check returns the value, or why it is refused.
pub mod limits {
    /// Most LS3 Loop iterations accepted.
    pub const MAX_ITERATIONS: u32 = 6;
    /// Rough memory of OpenMesh per face during LS3 Loop (faces, halfedges, vertices,
    /// properties).
    const BYTES_PER_FACE: f64 = 150.0;

    pub fn iterations(n: u32) -> Result<u32, String> {
        if n > MAX_ITERATIONS {
            let factor = 4f64.powi(n as i32);
            return Err(format!(
                "{n} is too many: at most {MAX_ITERATIONS}: each LS3 Loop iteration can multiply \
                 the face count by 4, so {n} iterations may need {factor:.0}x the input's faces \
                 (about {:.0} GB for a 50,000-face TOSCA shape)",
                50_000.0 * factor * BYTES_PER_FACE / 1e9
            ));
        }
        Ok(n)
    }

    fn finite(v: f64) -> Result<f64, String> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(format!("{v} is not a finite number"))
        }
    }

    /// An LS3 threshold (a fraction of the diagonal or a length).
    pub fn threshold(v: f64) -> Result<f64, String> {
        match finite(v)? {
            v if v < 0.0 => Err(format!("{v} is negative (a threshold is >= 0)")),
            v => Ok(v),
        }
    }

    /// QECD's quality threshold.
    pub fn quality(v: f64) -> Result<f64, String> {
        match finite(v)? {
            v if !(0.0..=1.0).contains(&v) => Err(format!("{v} is outside [0, 1]")),
            v => Ok(v),
        }
    }

    /// A quadric weight.
    pub fn weight(v: f64) -> Result<f64, String> {
        match finite(v)? {
            v if v < 0.0 => Err(format!("{v} is negative (a weight is >= 0)")),
            v => Ok(v),
        }
    }

    /// A target fraction of the original's faces.
    pub fn fraction(v: f64) -> Result<f64, String> {
        match finite(v)? {
            v if v <= 0.0 => Err(format!("{v} is not positive")),
            v => Ok(v),
        }
    }

    /// A target face or vertex count.
    pub fn count(n: usize) -> Result<usize, String> {
        if n == 0 {
            Err("0 is not a positive count".to_string())
        } else {
            Ok(n)
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Ls3Params {
    pub iterations: u32,
    pub threshold: Threshold,
}

/// When QECD stops.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Target {
    /// The face count of the mesh before LS3 (the paper's setting).
    OriginalFaces,
    Faces(usize),
    Vertices(usize),
    /// Fraction of the original face count.
    Fraction(f64),
}

/// How face quadrics are weighted.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum QuadricWeight {
    /// 2·area (MeshLab 2025.7).
    Area,
    /// (2·area)² (MeshLab up to 2023.12).
    AreaSquared,
}

/// MeshLab's Quadric Edge Collapse Decimation options (defaults = MeshLab's).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct QecdParams {
    pub target: Target,
    pub quality_threshold: f64,
    pub optimal_placement: bool,
    pub preserve_boundary: bool,
    pub boundary_weight: f64,
    pub preserve_normal: bool,
    pub planar_quadric: bool,
    pub planar_weight: f64,
    pub autoclean: bool,
    pub quadric_weight: QuadricWeight,
}

impl Default for QecdParams {
    fn default() -> Self {
        QecdParams {
            target: Target::OriginalFaces,
            quality_threshold: 0.3,
            optimal_placement: true,
            preserve_boundary: false,
            boundary_weight: 1.0,
            preserve_normal: false,
            planar_quadric: false,
            planar_weight: 0.001,
            autoclean: true,
            quadric_weight: QuadricWeight::Area,
        }
    }
}

/// Named parameter sets.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Preset {
    /// The paper: MeshLab's defaults, LS3 Loop 3 iterations at 1%, QECD at quality 0.3.
    Paper,
    /// LS3 Loop with 2 iterations at 0.15% of the bbox diagonal (nearly uniform on the dense
    /// shapes) before the same QECD: changes the connectivity of the dense classes too.
    Strong,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RemeshParams {
    pub ls3: Ls3Params,
    /// `None`: stop after LS3.
    pub decimate: Option<QecdParams>,
}

impl RemeshParams {
    /// Every value in its range ([`limits`]); the error names the parameter as the C API's
    /// `RemeshParams` does.
    pub fn validate(&self) -> Result<(), String> {
        let named = |name: &'static str| move |e: String| format!("{name}: {e}");
        limits::iterations(self.ls3.iterations).map_err(named("ls3_iterations"))?;
        let (Threshold::Relative(t) | Threshold::Absolute(t)) = self.ls3.threshold;
        limits::threshold(t).map_err(named("ls3_threshold"))?;
        if let Some(q) = &self.decimate {
            limits::quality(q.quality_threshold).map_err(named("quality_threshold"))?;
            limits::weight(q.boundary_weight).map_err(named("boundary_weight"))?;
            limits::weight(q.planar_weight).map_err(named("planar_weight"))?;
            match q.target {
                Target::OriginalFaces => {}
                Target::Faces(n) | Target::Vertices(n) => {
                    limits::count(n).map_err(named("target_value"))?;
                }
                Target::Fraction(x) => {
                    limits::fraction(x).map_err(named("target_value"))?;
                }
            }
        }
        Ok(())
    }

    pub fn preset(p: Preset) -> RemeshParams {
        let ls3 = match p {
            Preset::Paper => Ls3Params {
                iterations: 3,
                threshold: Threshold::Relative(0.01),
            },
            Preset::Strong => Ls3Params {
                iterations: 2,
                threshold: Threshold::Relative(0.0015),
            },
        };
        RemeshParams {
            ls3,
            decimate: Some(QecdParams::default()),
        }
    }
}

impl Default for RemeshParams {
    fn default() -> Self {
        RemeshParams::preset(Preset::Paper)
    }
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RemeshStats {
    pub ls3_seconds: f64,
    /// Full Loop iterations after LS3 Loop ([`remesh_refined`]; 0, and not written, for
    /// [`remesh`]).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub refinements: u32,
    pub qecd_seconds: f64,
    /// Edge collapses performed by QECD.
    pub collapses: usize,
    /// Candidate collapses refused by OpenMesh's link condition.
    pub refused_link: usize,
    /// Stale-entry purges of the QECD heap.
    pub heap_purges: usize,
}

fn is_zero(n: &u32) -> bool {
    *n == 0
}

pub struct Remeshed {
    /// After LS3 Loop.
    pub ls3: Mesh,
    /// Final result (equal to `ls3` when decimation is off).
    pub mesh: Mesh,
    pub stats: RemeshStats,
}

/// The C++ side's result as a mesh, refusing non-finite coordinates (which only
/// degenerate input, such as coincident vertices of one face, can produce).
fn finite_mesh(positions: &[f64], triangles: &[u32], stage: &str) -> Result<Mesh> {
    if positions.iter().any(|x| !x.is_finite()) {
        bail!(
            "{stage} produced non-finite coordinates: the input has degenerate geometry \
             (coincident vertices, or faces whose normals cancel at a vertex, such as two \
             faces on the same three vertices)"
        );
    }
    Ok(Mesh::from_flat(positions, triangles))
}

/// LS3 Loop alone.
pub fn ls3_loop(mesh: &Mesh, p: &Ls3Params) -> Result<Mesh> {
    let threshold = p.threshold.length(mesh.bbox_diagonal());
    let iterations = i32::try_from(p.iterations).context("too many LS3 iterations")?;
    let out = ffi::ls3_loop(
        mesh.flat_positions(),
        mesh.flat_triangles(),
        &ffi::Ls3In {
            iterations,
            threshold,
        },
    )
    .context("LS3 Loop")?;
    finite_mesh(&out.positions, &out.triangles, "LS3 Loop")
}

/// LS3 Loop, then full Loop iterations (threshold 0) while the mesh has fewer than
/// `min_faces` faces; returns the mesh and how many full iterations it took.
pub fn ls3_refined(mesh: &Mesh, p: &Ls3Params, min_faces: usize) -> Result<(Mesh, u32)> {
    let mut ls3 = ls3_loop(mesh, p)?;
    let full = Ls3Params {
        iterations: 1,
        threshold: Threshold::Absolute(0.0),
    };
    let mut refinements = 0;
    while ls3.n_faces() < min_faces {
        if refinements == limits::MAX_ITERATIONS {
            bail!(
                "{} full Loop iterations leave {} faces, fewer than the {min_faces} wanted",
                limits::MAX_ITERATIONS,
                ls3.n_faces()
            );
        }
        ls3 = ls3_loop(&ls3, &full)?;
        refinements += 1;
    }
    Ok((ls3, refinements))
}

/// QECD alone; `original_faces` resolves [`Target::OriginalFaces`] and [`Target::Fraction`].
pub fn qecd(mesh: &Mesh, p: &QecdParams, original_faces: usize) -> Result<(Mesh, RemeshStats)> {
    let (target_faces, target_vertices) = match p.target {
        Target::OriginalFaces => (original_faces, 0),
        Target::Faces(f) => (f, 0),
        Target::Vertices(v) => (0, v),
        Target::Fraction(x) => ((x * original_faces as f64).round() as usize, 0),
    };
    if target_faces == 0 && target_vertices == 0 {
        bail!("QECD target is zero: give a positive face or vertex count");
    }
    let input = ffi::QecdIn {
        target_faces,
        target_vertices,
        quality_threshold: p.quality_threshold,
        optimal_placement: p.optimal_placement,
        preserve_boundary: p.preserve_boundary,
        boundary_weight: p.boundary_weight,
        preserve_normal: p.preserve_normal,
        planar_quadric: p.planar_quadric,
        planar_weight: p.planar_weight,
        autoclean: p.autoclean,
        area_squared: p.quadric_weight == QuadricWeight::AreaSquared,
    };
    let out = ffi::qecd(mesh.flat_positions(), mesh.flat_triangles(), &input)
        .context("quadric edge collapse")?;
    let stats = RemeshStats {
        collapses: out.collapses,
        refused_link: out.refused_link,
        heap_purges: out.purges,
        ..Default::default()
    };
    Ok((
        Mesh::from_flat(&out.mesh.positions, &out.mesh.triangles),
        stats,
    ))
}

/// LS3 Loop then (unless disabled) QECD.
pub fn remesh(mesh: &Mesh, p: &RemeshParams) -> Result<Remeshed> {
    remesh_refined(mesh, p, 0)
}

/// [`remesh`] where LS3 Loop's result is subdivided further, by full Loop iterations
/// (threshold 0, ×4 faces each), while it has fewer than `min_faces` faces: the way to a
/// QECD target above what LS3 Loop leaves (the `resolution` track). `min_faces` = 0 is
/// [`remesh`].
pub fn remesh_refined(mesh: &Mesh, p: &RemeshParams, min_faces: usize) -> Result<Remeshed> {
    let t = Instant::now();
    let (ls3, refinements) = ls3_refined(mesh, &p.ls3, min_faces)?;
    let ls3_seconds = t.elapsed().as_secs_f64();
    let Some(q) = &p.decimate else {
        return Ok(Remeshed {
            mesh: ls3.clone(),
            ls3,
            stats: RemeshStats {
                ls3_seconds,
                refinements,
                ..Default::default()
            },
        });
    };
    let t = Instant::now();
    let (out, mut stats) = qecd(&ls3, q, mesh.n_faces())?;
    stats.ls3_seconds = ls3_seconds;
    stats.refinements = refinements;
    stats.qecd_seconds = t.elapsed().as_secs_f64();
    Ok(Remeshed {
        ls3,
        mesh: out,
        stats,
    })
}

pub fn openmesh_version() -> String {
    ffi::openmesh_version()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thresholds_parse() {
        assert_eq!(
            "1%".parse::<Threshold>().unwrap(),
            Threshold::Relative(0.01)
        );
        assert_eq!(
            "0.5".parse::<Threshold>().unwrap(),
            Threshold::Absolute(0.5)
        );
        assert!("x%".parse::<Threshold>().is_err());
        assert!("-1".parse::<Threshold>().is_err());
        assert_eq!(Threshold::Relative(0.01).length(100.0), 1.0f32 as f64);
    }
}
