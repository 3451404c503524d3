//! `taco match`: a matching method on every same-class pair of TOSCA, TACO and/or MIXED.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

use super::progress::Bars;
use super::stage::{PairSampleArgs, StageArgs};
use super::Outcome;
use taco::matching::descriptors::DescriptorSettings;
use taco::matching::fmaps::FmapsSettings;
use taco::matching::rematching::RematchingSettings;
use taco::matching::run::{run as run_matching, MatchOptions, MatchSettings, MatchSummary, Method};
use taco::matching::scalable::ScalableSettings;
use taco::matching::zoomout::ZoomOutSettings;
use taco::nn::NnSearch;
use taco::store::folder::Dataset;
use taco::store::matches::MATCHES_DIR;
use taco::track::Track;

/// Match every same-class pair of a build with a shape-matching method (paper §4.3)
///
/// Pairs: every unordered pair of poses of an identity class, one direction, A before B in
/// numeric order (cat9 → cat10; 414 pairs on TOSCA's 76 shapes), on TOSCA (the originals),
/// TACO (the remeshes) and/or MIXED (original A → remesh B̂). Writes OUT/matches/METHOD/DATASET/A/B.txt (per vertex of A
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
///
/// Clusters: the items of --shard K/N are the selected pairs (class, then source and
/// target in numeric order), both datasets of a pair together. Every map is its own file,
/// so `taco bench` (or its shards) reads them all; `--merge` lists every pair still missing
/// with the shard that owns it.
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
    /// Also B → A (828 ordered pairs on TOSCA).
    #[arg(long)]
    both_directions: bool,
    #[command(flatten)]
    sample: PairSampleArgs,
    /// Landmark pairs for the descriptors (0: WKS alone).
    #[arg(long, default_value_t = defaults().landmarks)]
    landmarks: usize,
    /// Nearest-neighbour search of the spectral conversions: exact (the true nearest point,
    /// by FLANN's kd-tree or a blocked scan, whichever is cheaper), kdtree, scan (the same
    /// answers by one engine), approx (the authors' 4 randomized trees, 32 checks, seeded).
    #[arg(long, value_enum, default_value_t = defaults().nn)]
    nn: NnSearch,
    /// Seed of `--nn approx`.
    #[arg(long, default_value_t = defaults().seed)]
    seed: u32,
    /// Functional map size of FMaps (eigenfunctions, φ₀ included; at most 101).
    #[arg(long, default_value_t = defaults().fmaps.descriptors.k)]
    k: usize,
    /// WKS energies per signature.
    #[arg(long, default_value_t = defaults().fmaps.descriptors.energies)]
    energies: usize,
    /// Keep every STEP-th descriptor column.
    #[arg(long, default_value_t = defaults().fmaps.descriptors.step)]
    descriptor_step: usize,
    /// Weight of descriptor preservation.
    #[arg(long, default_value_t = defaults().fmaps.w_descr)]
    w_descr: f64,
    /// Weight of Laplacian commutativity.
    #[arg(long, default_value_t = defaults().fmaps.w_lap)]
    w_lap: f64,
    /// Weight of descriptor commutativity.
    #[arg(long, default_value_t = defaults().fmaps.w_dcomm)]
    w_dcomm: f64,
    /// ZoomOut's first size.
    #[arg(long, default_value_t = defaults().zoomout.k_init)]
    zoomout_from: usize,
    /// ZoomOut's last size (≤ 101, the eigenpairs cached).
    #[arg(long, default_value_t = defaults().zoomout.k_final)]
    zoomout_to: usize,
    #[arg(long, default_value_t = defaults().zoomout.step)]
    zoomout_step: usize,
    /// ReMatching: samples of the low-resolution remesher (`taco lowres -n`).
    #[arg(long, default_value_t = defaults().rematching.samples)]
    lowres_samples: usize,
    /// Scalable FMaps: samples p (hat functions; more than 101).
    #[arg(long, default_value_t = defaults().scalable.samples)]
    scalable_samples: usize,
    /// Scalable FMaps: hat radius ρ over the mean sample radius √(area/(π p)).
    #[arg(long, default_value_t = defaults().scalable.dist_ratio)]
    dist_ratio: f64,
    /// Scalable FMaps: ZoomOut steps at the last size on the dense meshes through U Φ̄
    /// after the conversion (0: the upstream's plain conversion).
    #[arg(long, default_value_t = defaults().scalable.dense_iterations)]
    dense_iterations: usize,
    #[command(flatten)]
    stage: StageArgs,
}

/// The library's settings: the defaults of every option above.
fn defaults() -> MatchSettings {
    MatchSettings::default()
}

#[derive(Clone, Copy, Debug, clap::ValueEnum)]
enum DatasetChoice {
    Tosca,
    Taco,
    /// TOSCA and TACO.
    Both,
    /// Original A → remesh B̂ (the cross-connectivity case).
    Mixed,
    /// The part Ã of A's remesh → the full remesh B̂ (a build of the `partial` track).
    Partial,
    /// Point cloud of A → point cloud of B (a build of the `pointcloud` track; FMaps and
    /// ZoomOut).
    Points,
    /// TOSCA, TACO, MIXED, and PARTIAL or POINTS on a build of the `partial` or
    /// `pointcloud` track (POINTS for FMaps and ZoomOut).
    All,
}

pub fn run(args: Args) -> Result<Outcome> {
    let d = defaults();
    let settings = MatchSettings {
        landmarks: args.landmarks,
        nn: args.nn,
        seed: args.seed,
        fmaps: FmapsSettings {
            descriptors: DescriptorSettings {
                k: args.k,
                energies: args.energies,
                step: args.descriptor_step,
            },
            w_descr: args.w_descr,
            w_lap: args.w_lap,
            w_dcomm: args.w_dcomm,
            ..d.fmaps
        },
        zoomout: ZoomOutSettings {
            k_init: args.zoomout_from,
            k_final: args.zoomout_to,
            step: args.zoomout_step,
        },
        rematching: RematchingSettings {
            samples: args.lowres_samples,
        },
        scalable: ScalableSettings {
            samples: args.scalable_samples,
            dist_ratio: args.dist_ratio,
            dense_iterations: args.dense_iterations,
        },
    };
    settings.validate()?;
    let opts = MatchOptions {
        jobs: args.stage.jobs(),
        method: args.method,
        datasets: match args.dataset {
            DatasetChoice::Tosca => vec![Dataset::Tosca],
            DatasetChoice::Taco => vec![Dataset::Taco],
            DatasetChoice::Both => vec![Dataset::Tosca, Dataset::Taco],
            DatasetChoice::Mixed => vec![Dataset::Mixed],
            DatasetChoice::Partial => vec![Dataset::Partial],
            DatasetChoice::Points => vec![Dataset::Points],
            DatasetChoice::All => {
                let mut all = vec![Dataset::Tosca, Dataset::Taco, Dataset::Mixed];
                let track = taco::manifest::Manifest::read(&args.build)?.track;
                match track {
                    Track::Partial { .. } if track.derives_data() => all.push(Dataset::Partial),
                    Track::PointCloud { .. }
                        if matches!(args.method, Method::Fmaps | Method::Zoomout) =>
                    {
                        all.push(Dataset::Points)
                    }
                    _ => {}
                }
                all
            }
        },
        only: args.stage.only.clone(),
        both_directions: args.both_directions,
        pairs_sample: args.sample.sample(),
        settings,
        input: args.stage.input.clone(),
        portion: args.stage.portion(),
    };
    let s = run_matching(&args.build, &opts, &Bars::new())
        .with_context(|| format!("matching in {}", args.build.display()))?;
    print_summary(&args.build, args.method, &s)?;
    if let Some(shard) = args.stage.shard {
        say!(
            "shard {shard} done; after every shard: `taco match {} --method {} --merge`",
            args.build.display(),
            args.method.name()
        );
    }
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
