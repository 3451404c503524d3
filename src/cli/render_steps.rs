//! `taco render-steps`: the paper's Fig. 2 for one mesh.

use std::path::PathBuf;

use anyhow::{Context, Result};

use super::remesh::RemeshOptions;
use super::Outcome;
use taco::io::write_atomic;

/// Draw what LS3 Loop and QECD do to one mesh's triangles (the paper's Fig. 2)
///
/// Four panels, 360 × 360 pixels each, wireframe on, as in OUT/report/pictures/fig2_*.png:
/// a close-up of MESH around its extremity (the vertex farthest from its area-weighted
/// centroid: a hand, a paw, a tail), then the same after LS3 Loop, after QECD alone (to half
/// the faces) and after LS3 Loop + QECD, under the remeshing options (those of `taco
/// remesh`). The view: z up, from the side of the thinner horizontal axis.
#[derive(clap::Args)]
#[command(after_help = super::EXIT_CODES)]
pub struct Args {
    /// The mesh (OFF, OBJ, PLY; .gz too).
    mesh: PathBuf,
    /// The PNG to write.
    #[arg(short, long)]
    output: PathBuf,
    #[command(flatten)]
    remesh: RemeshOptions,
}

pub fn run(args: Args) -> Result<Outcome> {
    let params = args.remesh.params()?;
    let Some(mesh) = super::read_input(&args.mesh) else {
        return Ok(Outcome::InputsFailed);
    };
    let png = taco::report::pictures::render_steps(&mesh, &params)
        .with_context(|| format!("drawing {}", args.mesh.display()))?;
    write_atomic(&args.output, &png)?;
    say!("wrote {}", args.output.display());
    Ok(Outcome::Success)
}
