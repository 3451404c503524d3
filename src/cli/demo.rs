//! `taco demo`: the main job (build + evaluation) on the embedded synthetic class or a
//! given dataset folder.

use std::path::PathBuf;

use anyhow::Result;

use super::progress::Bars;
use super::remesh::RemeshOptions;
use super::Outcome;
use taco::build::{build, BuildOptions};
use taco::eval::{evaluate, EvalOptions};
use taco::io::write_mesh;
use taco::synth::finger_class;

/// The main job: build and evaluate the embedded synthetic class (or a dataset folder)
///
/// Without INPUT, generates a synthetic class (an articulated tube in 5 poses sharing one
/// connectivity, bent near-isometrically at two joints) into DIR/input. Builds it (or
/// INPUT) into DIR/build and evaluates it into DIR/build/report, exactly as `taco build`
/// and `taco eval` do.
#[derive(clap::Args)]
#[command(after_help = super::EXIT_CODES)]
pub struct Args {
    /// A dataset folder to use instead of the synthetic class.
    input: Option<PathBuf>,
    /// Output folder.
    #[arg(short, long, default_value = "taco-demo")]
    output: PathBuf,
    #[command(flatten)]
    remesh: RemeshOptions,
}

pub fn run(args: Args) -> Result<Outcome> {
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
        jobs: super::jobs(None),
        only: None,
        class_regex: None,
        pairs: true,
        vts: None,
        shard: None,
    };
    let out = args.output.join("build");
    let report = build(&input, &out, &opts, &Bars::new())?;
    super::build::print_summary(&report)?;
    let eval_opts = EvalOptions {
        jobs: opts.jobs,
        ..Default::default()
    };
    let e = evaluate(&out, &eval_opts, &Bars::new())?;
    super::eval::print_summary(&e)?;
    say!(
        "input in {}, build in {}, report in {}",
        input.display(),
        out.display(),
        out.join("report/summary.md").display()
    );
    Ok(Outcome::from_failures(
        report.manifest.failures.len() + e.failures.len(),
    ))
}
