//! `taco eval`: the mesh-quality report of a build folder.

use std::path::PathBuf;

use anyhow::{Context, Result};

use super::progress::Bars;
use super::Outcome;
use taco::eval::{evaluate, EvalOptions};

/// Mesh-quality report of a build folder (paper §4.1)
///
/// Topology of originals and remeshes, Hausdorff and Chamfer distances, connectivity
/// change; writes OUT/report/ (quality.csv, classes.csv, summary.md, figures as SVG and PNG).
/// Every file read is checked against the sha256 in the manifest: a changed original or
/// remesh is refused (that shape fails, exit code 1).
#[derive(clap::Args)]
#[command(after_help = super::EXIT_CODES)]
pub struct Args {
    /// A folder written by `taco build` (its manifest names the originals).
    build: PathBuf,
    /// The originals' folder, when it moved since the build (default: the manifest's input,
    /// stored relative to the build folder).
    #[arg(long, value_name = "DIR")]
    input: Option<PathBuf>,
    /// Worker threads (default: all cores).
    #[arg(long, short)]
    jobs: Option<usize>,
}

pub fn run(args: Args) -> Result<Outcome> {
    let opts = EvalOptions {
        jobs: super::jobs(args.jobs),
        input: args.input,
    };
    let e = evaluate(&args.build, &opts, &Bars::new())
        .with_context(|| format!("evaluating {}", args.build.display()))?;
    print_summary(&e)?;
    say!("report in {}", args.build.join("report").display());
    Ok(Outcome::from_failures(e.failures.len()))
}

/// The evaluation's summary on stdout (unless -q), its failures on stderr.
pub fn print_summary(e: &taco::eval::Evaluation) -> Result<()> {
    for s in e.shapes.iter().filter(|s| !s.topology_kept()) {
        eprintln!("topology changed: {}", s.name);
    }
    for (n, err) in &e.failures {
        eprintln!("failed: {n}: {err}");
    }
    let kept = e.shapes.iter().filter(|s| s.topology_kept()).count();
    say!(
        "{} shapes evaluated, {kept} keep their topology, {} failed",
        e.shapes.len(),
        e.failures.len()
    );
    say!(
        "{:<10} {:>6} {:>12} {:>12} {:>12}",
        "class",
        "shapes",
        "Hausdorff",
        "Chamfer",
        "H/diag"
    );
    for c in &e.classes {
        say!(
            "{:<10} {:>6} {:>12.3e} {:>12.3e} {:>12.3e}",
            c.name,
            c.shapes,
            c.hausdorff_mean,
            c.chamfer_mean,
            c.hausdorff_rel_diag_mean
        );
    }
    Ok(())
}
