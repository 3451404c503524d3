//! `taco build`: the connectivity-altered dataset with ground truth (the main job).

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use regex::Regex;

use super::remesh::RemeshOptions;
use taco::build::{build, BuildOptions, BuildReport};

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pairs {
    /// Every ordered pair of one class.
    All,
    /// Shapes and maps only (shared-edge ratios are still computed).
    None,
}

/// Build the connectivity-altered dataset with ground truth (the main job)
///
/// Remeshes every shape of a dataset folder and writes nearest-neighbour maps, the ground
/// truth of every ordered same-class pair, and a manifest (layout in the README). Reruns
/// resume: shapes whose outputs match the manifest are not recomputed.
#[derive(clap::Args)]
pub struct Args {
    /// Dataset folder (TOSCA: shapes NAME<digits>.off[.gz], poses of a class share connectivity).
    input: PathBuf,
    /// Output folder.
    #[arg(short, long)]
    output: PathBuf,
    /// Which pair ground truths to write.
    #[arg(long, value_enum, default_value_t = Pairs::All)]
    pairs: Pairs,
    /// Shapes processed at once (default: all cores).
    #[arg(long, short)]
    jobs: Option<usize>,
    /// Only the shapes whose name matches this regex.
    #[arg(long)]
    only: Option<Regex>,
    /// Class of a shape = first capture group of this regex on its name (default: the name
    /// without its trailing digits and one separator before them, `^(.*?)[-_ ]?\d*$`).
    #[arg(long)]
    class_regex: Option<Regex>,
    #[command(flatten)]
    remesh: RemeshOptions,
}

pub fn run(args: Args) -> Result<ExitCode> {
    let opts = BuildOptions {
        params: args.remesh.params()?,
        jobs: args
            .jobs
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
        only: args.only,
        class_regex: args.class_regex,
        pairs: args.pairs == Pairs::All,
        progress: true,
    };
    let report = build(&args.input, &args.output, &opts).with_context(|| {
        format!(
            "building {} into {}",
            args.input.display(),
            args.output.display()
        )
    })?;
    print_summary(&report);
    Ok(if report.manifest.failures.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

pub fn print_summary(r: &BuildReport) {
    let m = &r.manifest;
    println!(
        "{} shapes ({} built, {} reused), {} pair maps, {} failed, {:.1} s",
        m.shapes.len(),
        r.built,
        r.reused,
        m.classes.iter().map(|c| c.pairs).sum::<usize>(),
        m.failures.len(),
        m.seconds
    );
    println!(
        "{:<12} {:>6} {:>6}  shared-edge ratio mean [min, max]",
        "class", "shapes", "pairs"
    );
    for c in &m.classes {
        let ratio = c.shared_edge_ratio.as_ref().map_or("-".to_string(), |s| {
            format!("{:.3} [{:.3}, {:.3}]", s.mean, s.min, s.max)
        });
        println!(
            "{:<12} {:>6} {:>6}  {ratio}",
            c.name,
            c.shapes.len(),
            c.pairs
        );
    }
    for f in &m.failures {
        eprintln!("failed: {}: {}", f.name, f.error);
    }
}
