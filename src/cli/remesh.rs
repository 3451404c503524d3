//! `taco remesh`: one mesh through LS3 Loop and Quadric Edge Collapse.

use std::path::PathBuf;

use anyhow::{Context, Result};

use super::Outcome;
use taco::io::{read_mesh, write_mesh};
use taco::remesh::{limits, remesh, Preset, QuadricWeight, RemeshParams, Target, Threshold};

fn iterations(s: &str) -> Result<u32, String> {
    let n: u32 = s
        .parse()
        .map_err(|_| format!("'{s}' is not a number of iterations"))?;
    limits::iterations(n)
}

/// A finite number (the syntax; the ranges are the library's [`limits`]).
fn number(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|_| format!("'{s}' is not a number"))?;
    if !v.is_finite() {
        return Err(format!("'{s}' is not a finite number"));
    }
    Ok(v)
}

fn quality(s: &str) -> Result<f64, String> {
    limits::quality(number(s)?)
}

fn weight(s: &str) -> Result<f64, String> {
    limits::weight(number(s)?)
}

fn fraction(s: &str) -> Result<f64, String> {
    limits::fraction(number(s)?)
}

fn count(s: &str) -> Result<usize, String> {
    let n = s
        .parse::<usize>()
        .map_err(|_| format!("'{s}' is not a positive count"))?;
    limits::count(n).map_err(|_| format!("'{s}' is not a positive count"))
}

/// Remeshing parameters, shared by `remesh` and `build`. Unset options keep the preset's value.
#[derive(clap::Args, Clone, Debug)]
pub struct RemeshOptions {
    /// Parameter set: `paper` (MeshLab's defaults, as in the paper) or `strong` (LS3 with
    /// 2 iterations at 0.15% of the diagonal: changes the connectivity of dense shapes too)
    /// [default: paper].
    #[arg(long, value_enum)]
    preset: Option<Preset>,
    /// LS3 Loop iterations (at most 6: each can multiply the face count by 4).
    #[arg(long, value_parser = iterations)]
    iterations: Option<u32>,
    /// LS3 edge threshold: edges longer than this are split; a percentage of the bbox
    /// diagonal (`1%`) or an absolute length; 0 splits every edge.
    #[arg(long)]
    threshold: Option<Threshold>,
    /// Stop after LS3 Loop (no decimation).
    #[arg(long)]
    no_decimate: bool,
    /// QECD quality threshold in [0, 1]: collapses creating triangles of lower quality are
    /// penalised.
    #[arg(long, value_parser = quality)]
    quality: Option<f64>,
    /// QECD target face count (default: the original's face count).
    #[arg(long, value_parser = count, conflicts_with_all = ["target_vertices", "target_fraction"])]
    target_faces: Option<usize>,
    /// QECD target vertex count.
    #[arg(long, value_parser = count, conflicts_with = "target_fraction")]
    target_vertices: Option<usize>,
    /// QECD target as a fraction (> 0) of the original's face count.
    #[arg(long, value_parser = fraction)]
    target_fraction: Option<f64>,
    /// Never collapse an edge that touches the boundary.
    #[arg(long)]
    preserve_boundary: bool,
    /// Weight of the boundary quadrics (>= 0).
    #[arg(long, value_parser = weight)]
    boundary_weight: Option<f64>,
    /// Penalise collapses that turn face normals by more than 45°.
    #[arg(long)]
    preserve_normal: bool,
    /// Add planar quadrics on every edge (keeps more triangles in flat regions).
    #[arg(long)]
    planar_quadric: bool,
    /// Weight of the planar quadrics (>= 0).
    #[arg(long, value_parser = weight)]
    planar_weight: Option<f64>,
    /// Place the merged vertex at the edge midpoint instead of the quadric minimum.
    #[arg(long)]
    no_optimal_placement: bool,
    /// Keep zero-area faces, duplicate and unreferenced vertices after decimation.
    #[arg(long)]
    no_autoclean: bool,
    /// Face quadric weight: `area` (MeshLab 2025.7) or `area-squared` (MeshLab ≤ 2023.12).
    #[arg(long, value_enum)]
    quadric_weight: Option<QuadricWeight>,
}

impl RemeshOptions {
    /// Whether any LS3 Loop option is given (`--preset`, `--iterations`, `--threshold`).
    pub fn sets_ls3(&self) -> bool {
        self.preset.is_some() || self.iterations.is_some() || self.threshold.is_some()
    }

    pub fn params(&self) -> Result<RemeshParams> {
        let mut p = RemeshParams::preset(self.preset.unwrap_or(Preset::Paper));
        if let Some(i) = self.iterations {
            p.ls3.iterations = i;
        }
        if let Some(t) = self.threshold {
            p.ls3.threshold = t;
        }
        if self.no_decimate {
            p.decimate = None;
            return Ok(p);
        }
        let q = p.decimate.as_mut().context("preset without decimation")?;
        if let Some(v) = self.quality {
            q.quality_threshold = v;
        }
        if let Some(f) = self.target_faces {
            q.target = Target::Faces(f);
        }
        if let Some(v) = self.target_vertices {
            q.target = Target::Vertices(v);
        }
        if let Some(x) = self.target_fraction {
            q.target = Target::Fraction(x);
        }
        q.preserve_boundary |= self.preserve_boundary;
        q.preserve_normal |= self.preserve_normal;
        q.planar_quadric |= self.planar_quadric;
        q.optimal_placement &= !self.no_optimal_placement;
        q.autoclean &= !self.no_autoclean;
        if let Some(w) = self.boundary_weight {
            q.boundary_weight = w;
        }
        if let Some(w) = self.planar_weight {
            q.planar_weight = w;
        }
        if let Some(w) = self.quadric_weight {
            q.quadric_weight = w;
        }
        p.validate().map_err(anyhow::Error::msg)?;
        Ok(p)
    }
}

/// Remesh one mesh: LS3 Loop, then Quadric Edge Collapse
///
/// LS3 Loop subdivision then Quadric Edge Collapse Decimation back to the original face
/// count, as MeshLab's filters at their defaults (the paper's §3).
#[derive(clap::Args)]
#[command(after_help = super::EXIT_CODES)]
pub struct Args {
    /// Input mesh.
    input: PathBuf,
    /// Output mesh (.off, .obj or .ply).
    #[arg(short, long)]
    output: PathBuf,
    /// Also write the LS3 Loop result here.
    #[arg(long)]
    ls3_output: Option<PathBuf>,
    #[command(flatten)]
    options: RemeshOptions,
}

pub fn run(args: Args) -> Result<Outcome> {
    let params = args.options.params()?;
    let remeshed = read_mesh(&args.input)
        .map_err(anyhow::Error::from)
        .and_then(|mesh| {
            let r = remesh(&mesh, &params)
                .with_context(|| format!("remeshing {}", args.input.display()))?;
            Ok((mesh, r))
        });
    let (mesh, r) = match remeshed {
        Ok(x) => x,
        Err(e) => {
            // The one input failed: exit code 1, as for any failed input.
            eprintln!("error: {e:#}");
            return Ok(Outcome::InputsFailed);
        }
    };
    write_mesh(&args.output, &r.mesh)?;
    if let Some(p) = &args.ls3_output {
        write_mesh(p, &r.ls3)?;
    }
    say!(
        "{}: V {} F {} -> LS3 V {} F {} ({:.3} s) -> V {} F {} ({:.3} s, {} collapses, {} refused by the link condition)",
        args.input.display(),
        mesh.n_vertices(),
        mesh.n_faces(),
        r.ls3.n_vertices(),
        r.ls3.n_faces(),
        r.stats.ls3_seconds,
        r.mesh.n_vertices(),
        r.mesh.n_faces(),
        r.stats.qecd_seconds,
        r.stats.collapses,
        r.stats.refused_link
    );
    Ok(Outcome::Success)
}
