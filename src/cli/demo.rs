//! `taco demo`: the embedded default job on a synthetic class.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;

use taco::io::write_mesh;
use taco::remesh::{remesh, RemeshParams};
use taco::synth::finger_class;

/// Generate a synthetic class (an articulated tube in 5 poses sharing one connectivity,
/// bent near-isometrically at two joints) and run the pipeline on it.
#[derive(clap::Args)]
pub struct Args {
    /// Output folder: `input/` holds the generated poses, `shapes/` their remeshes.
    #[arg(short, long, default_value = "taco-demo")]
    output: PathBuf,
}

pub fn run(args: Args) -> Result<ExitCode> {
    let params = RemeshParams::default();
    for (name, mesh) in finger_class() {
        write_mesh(
            &args.output.join("input").join(format!("{name}.off")),
            &mesh,
        )?;
        let r = remesh(&mesh, &params)?;
        write_mesh(
            &args.output.join("shapes").join(format!("{name}.off")),
            &r.mesh,
        )?;
        println!(
            "{name}: V {} F {} -> LS3 V {} -> V {} F {}",
            mesh.n_vertices(),
            mesh.n_faces(),
            r.ls3.n_vertices(),
            r.mesh.n_vertices(),
            r.mesh.n_faces()
        );
    }
    println!("wrote {}", args.output.display());
    Ok(ExitCode::SUCCESS)
}
