//! `taco demo`: the main job (build + evaluation) on the embedded synthetic class or a
//! given dataset folder.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;

use super::build::print_summary;
use super::remesh::RemeshOptions;
use taco::build::{build, BuildOptions};
use taco::io::write_mesh;
use taco::synth::finger_class;

/// The main job: build and evaluate the embedded synthetic class (or a dataset folder)
///
/// Without INPUT, generates a synthetic class (an articulated tube in 5 poses sharing one
/// connectivity, bent near-isometrically at two joints) into DIR/input. Builds it (or
/// INPUT) into DIR/build and evaluates it into DIR/build/report, exactly as `taco build`
/// and `taco eval` do.
#[derive(clap::Args)]
pub struct Args {
    /// A dataset folder to use instead of the synthetic class.
    input: Option<PathBuf>,
    /// Output folder.
    #[arg(short, long, default_value = "taco-demo")]
    output: PathBuf,
    #[command(flatten)]
    remesh: RemeshOptions,
}

pub fn run(args: Args) -> Result<ExitCode> {
    let input = match args.input {
        Some(dir) => dir,
        None => {
            let dir = args.output.join("input");
            for (name, mesh) in finger_class() {
                write_mesh(&dir.join(format!("{name}.off")), &mesh)?;
            }
            dir
        }
    };
    let opts = BuildOptions {
        params: args.remesh.params()?,
        jobs: std::thread::available_parallelism().map_or(1, |n| n.get()),
        only: None,
        class_regex: None,
        pairs: true,
        progress: true,
    };
    let out = args.output.join("build");
    let report = build(&input, &out, &opts)?;
    print_summary(&report);
    let e = taco::eval::evaluate(&out, opts.jobs, true)?;
    let kept = e.shapes.iter().filter(|s| s.topology_kept()).count();
    println!(
        "evaluated {} shapes ({kept} keep their topology): {}",
        e.shapes.len(),
        out.join("report/summary.md").display()
    );
    println!("input in {}, build in {}", input.display(), out.display());
    let ok = report.manifest.failures.is_empty() && e.failures.is_empty();
    Ok(if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}
