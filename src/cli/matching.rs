//! `taco match`: a matching method on every same-class pair of TOSCA and/or TACO.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use regex::Regex;

use super::progress::Bars;
use super::Outcome;
use taco::matching::descriptors::DescriptorSettings;
use taco::matching::fmaps::FmapsSettings;
use taco::matching::rematching::RematchingSettings;
use taco::matching::run::{run as run_matching, MatchOptions, MatchSettings, MatchSummary, Method};
use taco::matching::scalable::ScalableSettings;
use taco::matching::zoomout::ZoomOutSettings;
use taco::nn::NnSearch;
use taco::shard::Shard;
use taco::store::folder::Dataset;
use taco::store::matches::MATCHES_DIR;

/// Match every same-class pair of a build with a shape-matching method (paper §4.3)
///
/// Pairs: every unordered pair of poses of an identity class, one direction, A before B in
/// numeric order (cat9 → cat10; 414 pairs on TOSCA's 76 shapes), on TOSCA (the originals)
/// and/or TACO (the remeshes). Writes OUT/matches/METHOD/DATASET/A/B.txt (per vertex of A
/// its 0-based match on B, one per line, like pairs/) and B.json (landmarks used, seconds,
/// optimiser outcome, settings, sha256 of the map). A rerun recomputes only what is
/// missing or stale, so an interrupted run resumes.
///
/// Methods: `fmaps` = Nogneng–Ovsjanikov 2017 (120 WKS + landmark-WKS descriptors, k = 50,
/// L-BFGS, no ICP, then the nearest-neighbour conversion); `zoomout` = ZoomOut from the
/// FMaps map (k 20 → 100 step 5; computes and writes the FMaps map if missing);
/// `rematching` = ReMatching (both shapes remeshed by `taco lowres` to --lowres-samples
/// vertices keeping their topology, FMaps + ZoomOut between them, the dense map through
/// the low-resolution basis interpolated by the weight map); `scalable` = Scalable FMaps
/// (3000 geodesic FPS samples, hat functions of radius 4·√(area/(π p)) with partition of
/// unity, the reduced p × p eigenproblem, FMaps + ZoomOut on the samples, the dense map
/// through U Φ̄, then 2 ZoomOut steps at k = 100 on the dense meshes).
/// Eigenbases (101 pairs, cotangent Laplacian, lumped mass, unit area) come from the
/// evaluation's cache, OUT/cache/eigen/, and are computed there when missing. Landmarks:
/// geodesic FPS on the class's first TOSCA pose, carried to TACO through from_orig and the
/// pair's ground truth.
#[derive(clap::Args)]
#[command(after_help = super::EXIT_CODES)]
pub struct Args {
    /// A folder written by `taco build`.
    build: PathBuf,
    #[arg(long, value_enum)]
    method: Method,
    /// Which dataset's pairs.
    #[arg(long, value_enum, default_value = "both")]
    dataset: DatasetChoice,
    /// Only the shapes whose name matches this regular expression (both of a pair).
    #[arg(long, value_name = "REGEX")]
    only: Option<Regex>,
    /// Also B → A (828 ordered pairs on TOSCA).
    #[arg(long)]
    both_directions: bool,
    /// Landmark pairs for the descriptors (0: WKS alone).
    #[arg(long, default_value_t = 5)]
    landmarks: usize,
    /// Nearest-neighbour search of the spectral conversions: exact (the true nearest point,
    /// by FLANN's kd-tree or a blocked scan, whichever is cheaper), kdtree, scan (the same
    /// answers by one engine), approx (the authors' 4 randomized trees, 32 checks, seeded).
    #[arg(long, value_enum, default_value_t = NnSearch::Exact)]
    nn: NnSearch,
    /// Seed of `--nn approx`.
    #[arg(long, default_value_t = 0)]
    seed: u32,
    /// Functional map size of FMaps (eigenfunctions, φ₀ included).
    #[arg(long, default_value_t = 50, value_parser = clap::value_parser!(u32).range(2..=101))]
    k: u32,
    /// WKS energies per signature.
    #[arg(long, default_value_t = 100, value_parser = clap::value_parser!(u32).range(1..))]
    energies: u32,
    /// Keep every STEP-th descriptor column.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..))]
    descriptor_step: u32,
    /// Weight of descriptor preservation.
    #[arg(long, default_value_t = 1e-1)]
    w_descr: f64,
    /// Weight of Laplacian commutativity.
    #[arg(long, default_value_t = 1e-3)]
    w_lap: f64,
    /// Weight of descriptor commutativity.
    #[arg(long, default_value_t = 1.0)]
    w_dcomm: f64,
    /// ZoomOut's first size.
    #[arg(long, default_value_t = 20, value_parser = clap::value_parser!(u32).range(1..=101))]
    zoomout_from: u32,
    /// ZoomOut's last size (≤ 101, the eigenpairs cached).
    #[arg(long, default_value_t = 100, value_parser = clap::value_parser!(u32).range(1..=101))]
    zoomout_to: u32,
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..))]
    zoomout_step: u32,
    /// ReMatching: samples of the low-resolution remesher (`taco lowres -n`).
    #[arg(long, default_value_t = 3000, value_parser = clap::value_parser!(u32).range(4..))]
    lowres_samples: u32,
    /// Scalable FMaps: samples p (hat functions).
    #[arg(long, default_value_t = 3000, value_parser = clap::value_parser!(u32).range(102..))]
    scalable_samples: u32,
    /// Scalable FMaps: hat radius ρ over the mean sample radius √(area/(π p)).
    #[arg(long, default_value_t = 4.0)]
    dist_ratio: f64,
    /// Scalable FMaps: ZoomOut steps at the last size on the dense meshes through U Φ̄
    /// after the conversion (0: the upstream's plain conversion).
    #[arg(long, default_value_t = 2)]
    dense_iterations: u32,
    /// The originals' folder, when it moved since the build.
    #[arg(long, value_name = "DIR")]
    input: Option<PathBuf>,
    /// Only shard K of N: the selected pairs at positions p % N == K (class, then source
    /// and target in numeric order), both datasets. Every map is its own file: shards
    /// need no merge, `taco bench` (or its shards) reads them all.
    #[arg(long, value_name = "K/N")]
    shard: Option<Shard>,
    /// Worker threads (default: all cores).
    #[arg(long, short)]
    jobs: Option<usize>,
}

#[derive(Clone, Copy, Debug, clap::ValueEnum)]
enum DatasetChoice {
    Tosca,
    Taco,
    Both,
}

fn weight(name: &str, w: f64) -> Result<f64> {
    if w.is_finite() && w >= 0.0 {
        Ok(w)
    } else {
        anyhow::bail!("--{name} must be a finite number ≥ 0, not {w}")
    }
}

pub fn run(args: Args) -> Result<Outcome> {
    let settings = MatchSettings {
        landmarks: args.landmarks,
        nn: args.nn,
        seed: args.seed,
        fmaps: FmapsSettings {
            descriptors: DescriptorSettings {
                k: args.k as usize,
                energies: args.energies as usize,
                step: args.descriptor_step as usize,
            },
            w_descr: weight("w-descr", args.w_descr)?,
            w_lap: weight("w-lap", args.w_lap)?,
            w_dcomm: weight("w-dcomm", args.w_dcomm)?,
            ..Default::default()
        },
        zoomout: ZoomOutSettings {
            k_init: args.zoomout_from as usize,
            k_final: args.zoomout_to as usize,
            step: args.zoomout_step as usize,
        },
        rematching: RematchingSettings {
            samples: args.lowres_samples as usize,
        },
        scalable: ScalableSettings {
            samples: args.scalable_samples as usize,
            dist_ratio: if args.dist_ratio.is_finite() && args.dist_ratio > 0.0 {
                args.dist_ratio
            } else {
                anyhow::bail!(
                    "--dist-ratio must be a finite number > 0, not {}",
                    args.dist_ratio
                )
            },
            dense_iterations: args.dense_iterations as usize,
        },
    };
    if settings.zoomout.k_init > settings.zoomout.k_final {
        anyhow::bail!(
            "--zoomout-from {} is above --zoomout-to {}",
            args.zoomout_from,
            args.zoomout_to
        );
    }
    let opts = MatchOptions {
        jobs: super::jobs(args.jobs),
        method: args.method,
        datasets: match args.dataset {
            DatasetChoice::Tosca => vec![Dataset::Tosca],
            DatasetChoice::Taco => vec![Dataset::Taco],
            DatasetChoice::Both => vec![Dataset::Tosca, Dataset::Taco],
        },
        only: args.only,
        both_directions: args.both_directions,
        settings,
        input: args.input,
        shard: args.shard,
    };
    let s = run_matching(&args.build, &opts, &Bars::new())
        .with_context(|| format!("matching in {}", args.build.display()))?;
    print_summary(&args.build, args.method, &s)?;
    Ok(Outcome::from_failures(s.failures.len()))
}

/// A matching run's failures on stderr, its counts on stdout (unless -q).
pub fn print_summary(build: &Path, method: Method, s: &MatchSummary) -> Result<()> {
    for (n, e) in &s.failures {
        eprintln!("failed: {n}: {e}");
    }
    say!(
        "{}: {} pairs computed, {} already done, {} failed; maps in {}",
        method.name(),
        s.computed,
        s.reused,
        s.failures.len(),
        build.join(MATCHES_DIR).join(method.name()).display()
    );
    Ok(())
}
