//! `taco build`: the connectivity-altered dataset with ground truth (the main job).

use std::path::PathBuf;

use anyhow::{Context, Result};
use regex::Regex;

use super::progress::Bars;
use super::remesh::RemeshOptions;
use super::Outcome;
use taco::build::{build, BuildOptions, BuildReport};
use taco::manifest::ClassGroundTruth;

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pairs {
    /// Every ordered pair of one identity class.
    All,
    /// Shapes, maps and vts/ only (shared-edge ratios are still computed).
    None,
}

/// Build the connectivity-altered dataset with ground truth (the main job)
///
/// Remeshes every shape of a dataset folder and writes nearest-neighbour maps, the ground
/// truth of every ordered same-class pair, the correspondences to template points
/// (vts/NAME.vts) and a manifest (layout in the README). Reruns resume: shapes whose outputs
/// match the manifest are not recomputed; files of earlier runs that this build does not
/// list are removed.
///
/// Ground truth is checked, never assumed: a class gets identity ground truth (pairs/) only
/// when all its originals have identical triangle arrays, or explicit ground truth from
/// --vts files; any other class is refused (exit code 1) while the others build.
#[derive(clap::Args)]
#[command(after_help = super::EXIT_CODES)]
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
    /// Folder of explicit correspondences DIR/NAME.vts (one 1-based vertex index of NAME
    /// per line; line t = template point t; same line count within a class), for datasets
    /// whose poses do not share connectivity (FAUST_r, SCAPE_r, SHREC'19, SMAL_r, DT4D). A
    /// class with .vts files gets vts/NAME.vts through the remesh and no pairs/.
    #[arg(long, value_name = "DIR")]
    vts: Option<PathBuf>,
    #[command(flatten)]
    remesh: RemeshOptions,
}

pub fn run(args: Args) -> Result<Outcome> {
    let opts = BuildOptions {
        params: args.remesh.params()?,
        jobs: super::jobs(args.jobs),
        only: args.only,
        class_regex: args.class_regex,
        pairs: args.pairs == Pairs::All,
        vts: args.vts,
    };
    let report = build(&args.input, &args.output, &opts, &Bars::new()).with_context(|| {
        format!(
            "building {} into {}",
            args.input.display(),
            args.output.display()
        )
    })?;
    print_summary(&report)?;
    Ok(Outcome::from_failures(report.manifest.failures.len()))
}

/// The build's summary on stdout (unless -q), its failures on stderr.
pub fn print_summary(r: &BuildReport) -> Result<()> {
    let m = &r.manifest;
    for f in &m.failures {
        eprintln!("failed: {}: {}", f.name, f.error);
    }
    say!(
        "{} shapes ({} built, {} reused), {} pair maps, {} failed, {:.1} s",
        m.shapes.len(),
        r.built,
        r.reused,
        m.pairs.len(),
        m.failures.len(),
        m.seconds
    );
    say!(
        "{:<12} {:>6} {:>6}  {:<9} shared-edge ratio mean [min, max]",
        "class",
        "shapes",
        "pairs",
        "truth"
    );
    for c in &m.classes {
        let ratio = c.shared_edge_ratio.as_ref().map_or("-".to_string(), |s| {
            format!("{:.3} [{:.3}, {:.3}]", s.mean, s.min, s.max)
        });
        let truth = match c.ground_truth {
            ClassGroundTruth::Identity => "identity",
            ClassGroundTruth::Vts { .. } => "vts",
            ClassGroundTruth::Refused => "REFUSED",
        };
        say!(
            "{:<12} {:>6} {:>6}  {truth:<9} {ratio}",
            c.name,
            c.shapes.len(),
            c.pairs
        );
    }
    Ok(())
}
