//! `taco build`: the connectivity-altered dataset with ground truth (the main job).

use std::path::PathBuf;

use anyhow::{Context, Result};
use regex_lite::Regex;

use super::progress::Bars;
use super::remesh::RemeshOptions;
use super::Outcome;
use taco::build::{build, BuildOptions, BuildReport};
use taco::manifest::ClassGroundTruth;
use taco::shard::Shard;
use taco::track::Track;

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
    /// Shard K of N (clusters: one process per shard, then `taco merge OUT`): only the
    /// shapes at positions p of the name-sorted list (after --only) with p % N == K,
    /// checkpointed to OUT/manifest.d/shapes-K-of-N.json; no class or pair stage.
    #[arg(long, value_name = "K/N")]
    shard: Option<Shard>,
    /// Challenge track (docs/tracks.md): `paper` (the paper's build), `strong` (the strong
    /// preset: connectivity changed on every class), `resolution[:min=F,max=F,seed=N]`
    /// (each pose decimated to its own size, factor × the original's faces drawn
    /// log-uniformly per shape in [min, max], defaults 0.3 and 3, within [0.1, 4]),
    /// `noise[:sigma=F,seed=N]` (the remesh moved along its normals by Gaussian noise of
    /// sigma × its mean edge length, default 0.3, within [0, 2]; the methods get
    /// data/NAME.off), `partial[:keep=F,seed=N]` (the remesh and its part cut by a plane
    /// of drawn direction, keeping the share keep of the area, default 0.7, within (0, 1],
    /// largest component: data/NAME.off with data/NAME.to_remesh.txt, matched as PARTIAL
    /// pairs, part → full remesh), `pointcloud[:density=F,seed=N]` (points on the remesh,
    /// Poisson-disk, density × its vertex count, default 0.5, within [0.05, 2]: data/NAME.off
    /// without faces, matched as POINTS pairs by FMaps and ZoomOut).
    #[arg(long, default_value = "paper", value_name = "NAME[:PARAM=VALUE,…]", value_parser = str::parse::<Track>)]
    track: Track,
    #[command(flatten)]
    remesh: RemeshOptions,
}

impl Args {
    /// The remeshing parameters with the track's applied, or why the options do not go
    /// together (a usage error: `taco slurm` checks it too, before any job runs).
    pub fn params(&self) -> Result<taco::remesh::RemeshParams> {
        track_params(&self.track, &self.remesh)
    }
}

/// The remeshing parameters of `track` on the options `remesh`, or why they do not go
/// together (`taco build --track` and `taco demo --tracks`).
pub fn track_params(track: &Track, remesh: &RemeshOptions) -> Result<taco::remesh::RemeshParams> {
    let base = remesh.params()?;
    if *track == Track::Strong && remesh.sets_ls3() {
        anyhow::bail!(
            "track strong sets LS3 Loop (the strong preset): drop --preset, --iterations and --threshold"
        );
    }
    track.check_params(&base).map_err(anyhow::Error::msg)?;
    Ok(track.params(&base))
}

pub fn run(args: Args) -> Result<Outcome> {
    let params = args.params()?;
    let opts = BuildOptions {
        params,
        track: args.track,
        jobs: super::jobs(args.jobs),
        only: args.only,
        class_regex: args.class_regex,
        pairs: args.pairs == Pairs::All,
        vts: args.vts,
        shard: args.shard,
    };
    let report = build(&args.input, &args.output, &opts, &Bars::new()).with_context(|| {
        format!(
            "building {} into {}",
            args.input.display(),
            args.output.display()
        )
    })?;
    if let Some(shard) = args.shard {
        let m = &report.manifest;
        print_failures(m);
        say!(
            "shard {shard}: {} shapes ({} built, {} reused), {} failed, {:.1} s; then `taco merge {}`",
            m.shapes.len(),
            report.built,
            report.reused,
            m.failures.len(),
            m.seconds,
            args.output.display()
        );
    } else {
        print_summary(&report)?;
    }
    Ok(Outcome::from_failures(report.manifest.failures.len()))
}

/// Merge the shard parts of a sharded build into the complete build
///
/// Checks that the parts in OUT/manifest.d/ come from one command (same code, parameters,
/// input, selection, shard count) and cover every shape, then writes the class and pair
/// stages and manifest.json, exactly as a single `taco build` would (timings aside; the
/// manifest's seconds are the shards' sum, so merging twice gives the same bytes). Exits 1
/// listing every missing shape and the shard that owns it.
#[derive(clap::Args)]
#[command(after_help = super::EXIT_CODES)]
pub struct MergeArgs {
    /// Output folder of the shards.
    output: PathBuf,
    /// Worker threads for the pair stage (default: all cores).
    #[arg(long, short)]
    jobs: Option<usize>,
}

pub fn merge(args: MergeArgs) -> Result<Outcome> {
    match taco::build::merge::merge(&args.output, super::jobs(args.jobs), &Bars::new()) {
        Ok(report) => {
            print_summary(&report)?;
            Ok(Outcome::from_failures(report.manifest.failures.len()))
        }
        Err(e) => match e.downcast_ref::<taco::build::merge::Incomplete>() {
            Some(incomplete) => {
                eprint!("{incomplete}");
                Ok(Outcome::InputsFailed)
            }
            None => Err(e.context(format!("merging {}", args.output.display()))),
        },
    }
}

fn print_failures(m: &taco::manifest::Manifest) {
    for f in &m.failures {
        eprintln!("failed: {}: {}", f.name, f.error);
    }
}

/// The build's summary on stdout (unless -q), its failures on stderr.
pub fn print_summary(r: &BuildReport) -> Result<()> {
    let m = &r.manifest;
    print_failures(m);
    say!(
        "{} shapes ({} built, {} reused), {} pair maps, {} failed, {:.1} s",
        m.shapes.len(),
        r.built,
        r.reused,
        m.pairs.len(),
        m.failures.len(),
        m.seconds
    );
    if !m.track.is_paper() {
        say!("track {}", m.track);
    }
    say!(
        "{:<12} {:>6} {:>6}  {:<9} {:<24} shared-edge ratio mean [min, max]",
        "class",
        "shapes",
        "pairs",
        "truth",
        "remesh vertices (× orig)"
    );
    for c in &m.classes {
        let members = || m.shapes.iter().filter(|s| s.class == c.name);
        let factor = |s: &taco::manifest::ShapeRecord| s.remesh_vertices as f64 / s.vertices as f64;
        let sizes = match (
            members().map(|s| s.remesh_vertices).min(),
            members().map(|s| s.remesh_vertices).max(),
        ) {
            (Some(lo), Some(hi)) => format!(
                "{lo}–{hi} (×{:.2}–×{:.2})",
                members().map(factor).fold(f64::INFINITY, f64::min),
                members().map(factor).fold(0.0, f64::max)
            ),
            _ => "-".to_string(),
        };
        let ratio = c.shared_edge_ratio.as_ref().map_or("-".to_string(), |s| {
            format!("{:.3} [{:.3}, {:.3}]", s.mean, s.min, s.max)
        });
        let truth = match c.ground_truth {
            ClassGroundTruth::Identity => "identity",
            ClassGroundTruth::Vts { .. } => "vts",
            ClassGroundTruth::Refused => "REFUSED",
        };
        say!(
            "{:<12} {:>6} {:>6}  {truth:<9} {sizes:<24} {ratio}",
            c.name,
            c.shapes.len(),
            c.pairs
        );
    }
    let parts: Vec<(&str, usize, usize)> = m
        .shapes
        .iter()
        .filter_map(|s| Some((s.class.as_str(), s.data_vertices?, s.remesh_vertices)))
        .collect();
    if !parts.is_empty() {
        say!(
            "track data ({} per remesh vertex): per class min–max",
            if matches!(m.track, Track::PointCloud { .. }) {
                "points"
            } else {
                "vertices kept"
            }
        );
        for c in &m.classes {
            let shares: Vec<f64> = parts
                .iter()
                .filter(|p| p.0 == c.name)
                .map(|p| p.1 as f64 / p.2 as f64)
                .collect();
            if let (Some(lo), Some(hi)) = (
                shares.iter().copied().reduce(f64::min),
                shares.iter().copied().reduce(f64::max),
            ) {
                say!("{:<12} {:.2}–{:.2}", c.name, lo, hi);
            }
        }
    }
    Ok(())
}
