//! `taco eval`: the mesh-quality report of a build folder.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};

/// Mesh-quality report of a build folder (paper §4.1)
///
/// Topology of originals and remeshes, Hausdorff and Chamfer distances, connectivity
/// change; writes OUT/report/ (quality.csv, classes.csv, summary.md, figures as SVG and PNG).
#[derive(clap::Args)]
pub struct Args {
    /// A folder written by `taco build` (its manifest names the originals).
    build: PathBuf,
    /// Worker threads (default: all cores).
    #[arg(long, short)]
    jobs: Option<usize>,
}

pub fn run(args: Args) -> Result<ExitCode> {
    let jobs = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let e = taco::eval::evaluate(&args.build, jobs, true)
        .with_context(|| format!("evaluating {}", args.build.display()))?;
    let kept = e.shapes.iter().filter(|s| s.topology_kept()).count();
    println!(
        "{} shapes evaluated, {kept} keep their topology, {} failed",
        e.shapes.len(),
        e.failures.len()
    );
    println!(
        "{:<10} {:>6} {:>12} {:>12} {:>12}",
        "class", "shapes", "Hausdorff", "Chamfer", "H/diag"
    );
    for c in &e.classes {
        println!(
            "{:<10} {:>6} {:>12.3e} {:>12.3e} {:>12.3e}",
            c.name, c.shapes, c.hausdorff_mean, c.chamfer_mean, c.hausdorff_rel_diag_mean
        );
    }
    for s in e.shapes.iter().filter(|s| !s.topology_kept()) {
        eprintln!("topology changed: {}", s.name);
    }
    for (n, err) in &e.failures {
        eprintln!("failed: {n}: {err}");
    }
    println!("report in {}", args.build.join("report").display());
    Ok(if e.failures.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}
