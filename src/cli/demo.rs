//! `taco demo`: the main job on the embedded synthetic class.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;

use super::build::print_summary;
use super::remesh::RemeshOptions;
use taco::build::{build, BuildOptions};
use taco::io::write_mesh;
use taco::synth::finger_class;

/// Generate a synthetic class (an articulated tube in 5 poses sharing one connectivity,
/// bent near-isometrically at two joints) into DIR/input and build it into DIR/build,
/// exactly as `taco build` does for a dataset folder.
#[derive(clap::Args)]
pub struct Args {
    /// Output folder.
    #[arg(short, long, default_value = "taco-demo")]
    output: PathBuf,
    #[command(flatten)]
    remesh: RemeshOptions,
}

pub fn run(args: Args) -> Result<ExitCode> {
    let input = args.output.join("input");
    for (name, mesh) in finger_class() {
        write_mesh(&input.join(format!("{name}.off")), &mesh)?;
    }
    let opts = BuildOptions {
        params: args.remesh.params()?,
        jobs: std::thread::available_parallelism().map_or(1, |n| n.get()),
        only: None,
        class_regex: None,
        pairs: true,
        progress: true,
    };
    let report = build(&input, &args.output.join("build"), &opts)?;
    print_summary(&report);
    println!(
        "input poses in {}, build in {}",
        input.display(),
        args.output.join("build").display()
    );
    Ok(if report.manifest.failures.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}
