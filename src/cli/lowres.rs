//! `taco lowres`: ReMatching's low-resolution Voronoi remesher on one mesh.

use std::path::PathBuf;

use anyhow::{Context, Result};

use super::Outcome;
use taco::eval::surface_distances;
use taco::io::{write_atomic, write_mesh};
use taco::lowres::lowres;
use taco::surface::{check, SurfaceReport};

/// Remesh one mesh to a low resolution that keeps its topology (ReMatching's remesher)
///
/// Voronoi farthest-point sampling of N vertices with graph geodesics, then samples added
/// until every Voronoi cell, pair and triple of adjacent cells is a closed disk (the
/// closed-ball property, for manifold inputs), then the dual triangulation, cleaned up
/// (ReMatching, Maggioli et al. ECCV 2024; upstream filthynobleman/rematching, MIT).
/// Every output vertex sits on an input vertex (--origin lists which). The weight map
/// (--weights) holds, per input vertex, the barycentric coordinates of its projection on
/// the output (CGAL's AABB tree): rows = input vertices, 3 entries each, rows sum to 1.
/// Prints both topologies (Euler characteristic, boundary loops, components) and the
/// Hausdorff distance to the input; exits 1 when the topology changed.
#[derive(clap::Args)]
#[command(after_help = super::EXIT_CODES)]
pub struct Args {
    /// Input mesh.
    input: PathBuf,
    /// Output mesh (.off, .obj or .ply).
    #[arg(short, long)]
    output: PathBuf,
    /// Samples of the Voronoi FPS (the repair adds some).
    #[arg(short, default_value_t = 3000, value_parser = clap::value_parser!(u32).range(4..))]
    n: u32,
    /// Write the weight map here (Matrix Market coordinate format, 1-based).
    #[arg(long, value_name = "FILE.mtx")]
    weights: Option<PathBuf>,
    /// Write, per output vertex, its 0-based input vertex here (one per line).
    #[arg(long, value_name = "FILE.txt")]
    origin: Option<PathBuf>,
}

fn topology(r: &SurfaceReport) -> String {
    format!(
        "χ {} boundary loops {} components {}{}",
        r.euler,
        r.boundary_cycles,
        r.components,
        if r.manifold() { "" } else { " (not manifold)" }
    )
}

pub fn run(args: Args) -> Result<Outcome> {
    let Some(mesh) = super::read_input(&args.input) else {
        return Ok(Outcome::InputsFailed);
    };
    let before = check(&mesh)?;
    let t = std::time::Instant::now();
    let low = match lowres(&mesh, args.n as usize, before.manifold()) {
        Ok(l) => l,
        Err(e) => {
            eprintln!("error: {}: {e:#}", args.input.display());
            return Ok(Outcome::InputsFailed);
        }
    };
    let seconds = t.elapsed().as_secs_f64();
    let after = check(&low.mesh)?;
    write_mesh(&args.output, &low.mesh)?;
    if let Some(p) = &args.weights {
        write_atomic(p, low.weights.to_matrix_market().as_bytes())
            .with_context(|| format!("writing {}", p.display()))?;
    }
    if let Some(p) = &args.origin {
        write_atomic(p, &taco::maps::to_text(&low.origin))
            .with_context(|| format!("writing {}", p.display()))?;
    }
    let d = surface_distances(&mesh, &low.mesh)?;
    let s = &low.stats;
    say!(
        "{}: V {} F {} -> V {} F {} ({} samples asked, {} after {} repair rounds{}; {:.2} s)",
        args.input.display(),
        mesh.n_vertices(),
        mesh.n_faces(),
        low.mesh.n_vertices(),
        low.mesh.n_faces(),
        s.requested,
        s.samples,
        s.repair_rounds,
        if s.repaired {
            ""
        } else {
            ", input not manifold: no repair"
        },
        seconds
    );
    say!("input:  {}", topology(&before));
    say!("output: {}", topology(&after));
    say!(
        "Hausdorff {:.4e} of the bounding-box diagonal ({:.4e} in the paper's unit cube), Chamfer {:.4e}",
        d.hausdorff_rel_diag,
        d.hausdorff,
        d.chamfer
    );
    let kept = after.euler == before.euler
        && after.boundary_cycles == before.boundary_cycles
        && after.components == before.components;
    if !kept {
        eprintln!(
            "topology changed: {} -> {} (more samples, -n, usually keep it)",
            topology(&before),
            topology(&after)
        );
        return Ok(Outcome::InputsFailed);
    }
    Ok(Outcome::Success)
}
