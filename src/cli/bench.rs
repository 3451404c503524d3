//! `taco bench`: AGE, AUC and accuracy curves of every matched pair; Table 1 and Fig. 8.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};

use super::progress::Bars;
use super::stage::{PairSampleArgs, StageArgs};
use super::Outcome;
use taco::bench::{bench, Bench, BenchOptions};
use taco::report::{bench as report, REPORT_DIR};

/// Score the maps of `taco match` (and of external methods) against the ground truth
/// (paper §4.3: Table 1, Fig. 8)
///
/// Per pair A → B, the error of vertex x is the geodesic distance on B between its
/// predicted and its true image, over B's geodesic diameter (heat method on the intrinsic
/// Delaunay triangulation). AGE = mean error; accuracy curve = percent of errors ≤ t on
/// t = 0:0.001:0.5; AUC = its rectangle sum (the reading of Table 1), AUC_trapz beside it;
/// the same with errors over √area. Distances come from a uniform random sample of K target
/// vertices (fixed seed, `--eval-sample`), shared by every pair and method ending on that
/// target; a source vertex is scored when its true image is sampled.
///
/// External methods: --external NAME=DIR reads DIR/tosca/A/B.txt, DIR/taco/A/B.txt,
/// DIR/mixed/A/B.txt (original A → remesh B̂), DIR/partial/A/B.txt (part of A's remesh →
/// B̂) and DIR/points/A/B.txt (point cloud → point cloud, points of B), those present
/// (per vertex of A the 0-based vertex of B, one per line; the layout of OUT/matches/METHOD/).
///
/// Writes OUT/report/matching.csv (method, dataset, class, source, target, age, auc,
/// auc_trapz, age_sqrt_area, auc_sqrt_area, auc_trapz_sqrt_area, acc0, frac_above_0p5,
/// n_source, n_evaluated, n_target, diam, sqrt_area, seconds), matching_curves.csv (mean
/// curves per method, dataset, class), matching.md (Table 1 layout and TACO/TOSCA ratios,
/// also the "Matching" section of summary.md) and Fig. 8 (matching_curves.svg/.png).
/// Scores are cached in OUT/cache/bench/: a rerun scores only new or changed maps.
///
/// Clusters: the items of --shard K/N are the target shapes of the selected pairs (sorted
/// by name, both datasets of a target together): a shard scores every map into its
/// targets; `--merge` writes the report and names the shard of every map not scored.
#[derive(clap::Args)]
#[command(after_help = super::EXIT_CODES)]
pub struct Args {
    /// A folder written by `taco build` (and `taco match`).
    build: PathBuf,
    /// Methods of `taco match` to score, comma-separated (default: every one in OUT/matches).
    #[arg(long, value_delimiter = ',')]
    methods: Vec<String>,
    /// Another method's maps: NAME=DIR with DIR/tosca/A/B.txt, DIR/taco/A/B.txt,
    /// DIR/mixed/A/B.txt, DIR/partial/A/B.txt, DIR/points/A/B.txt.
    #[arg(long, value_name = "NAME=DIR")]
    external: Vec<String>,
    /// Target vertices sampled per target shape (0: every vertex).
    #[arg(long, default_value_t = BenchOptions::default().eval_sample)]
    eval_sample: usize,
    /// Seed of the target sample.
    #[arg(long, default_value_t = BenchOptions::default().seed)]
    seed: u64,
    /// Also score B → A maps.
    #[arg(long)]
    both_directions: bool,
    #[command(flatten)]
    sample: PairSampleArgs,
    #[command(flatten)]
    common: StageArgs,
}

pub fn run(args: Args) -> Result<Outcome> {
    let mut external = Vec::new();
    for e in &args.external {
        let Some((name, dir)) = e.split_once('=') else {
            bail!("--external {e}: expected NAME=DIR");
        };
        if name.is_empty() || name.contains('/') || name == "." || name == ".." {
            bail!("--external {e}: the name must be non-empty, contain no '/', and be neither '.' nor '..'");
        }
        // Absolute, so the report names its maps the same from any working folder.
        let dir = std::fs::canonicalize(dir).unwrap_or_else(|_| PathBuf::from(dir));
        external.push((name.to_string(), dir));
    }
    let opts = BenchOptions {
        jobs: args.common.jobs(),
        eval_sample: args.eval_sample,
        seed: args.seed,
        datasets: BenchOptions::default().datasets,
        only: args.common.only.clone(),
        both_directions: args.both_directions,
        pairs_sample: args.sample.sample(),
        methods: args.methods,
        external,
        input: args.common.input.clone(),
        portion: args.common.portion(),
    };
    let b = bench(&args.build, &opts, &Bars::new())
        .with_context(|| format!("scoring the maps in {}", args.build.display()))?;
    for (n, e) in &b.failures {
        eprintln!("failed: {n}: {e}");
    }
    if let Some(shard) = args.common.shard {
        say!(
            "shard {shard}: {} maps scored, {} failed; then `taco bench {} --merge`",
            b.scores.len(),
            b.failures.len(),
            args.build.display()
        );
        return Ok(Outcome::from_failures(b.failures.len()));
    }
    write_report(&args.build, args.common.input.as_deref(), &b, opts.jobs)?;
    Ok(Outcome::from_failures(b.failures.len()))
}

/// Writes the scores' report and the pictures of the scored maps (on `jobs` threads) into
/// `BUILD/report/` and prints Table 1 and the counts (unless -q).
pub fn write_report(build: &Path, input: Option<&Path>, b: &Bench, jobs: usize) -> Result<()> {
    let dir = build.join(REPORT_DIR);
    let md = report::write(&dir, b)?;
    taco::report::write_pictures(build, input, &b.methods, jobs)?;
    for line in md.lines().take_while(|l| !l.starts_with("Per class")) {
        say!("{line}");
    }
    say!(
        "{} maps scored, {} failed; report in {}",
        b.scores.len(),
        b.failures.len(),
        dir.display()
    );
    Ok(())
}
