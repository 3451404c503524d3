//! `taco report`: rewrites `OUT/report/` from what the stages cached, computing no result.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

use super::progress::Bars;
use super::Outcome;
use taco::bench::{bench, BenchOptions, BenchRecord, PairScore, BENCH_RECORD};
use taco::eval::{evaluate, EvalOptions, EvalRecord, Evaluation, EVAL_RECORD};
use taco::manifest::Manifest;
use taco::report::tracks::{TrackScores, TrackTruth};
use taco::report::{drawn_methods, write_evaluation, write_pictures, REPORT_DIR};
use taco::store::cache::Cache;
use taco::store::folder::Dataset;
use taco::track::Track;

/// Rewrite OUT/report/ from the cache, computing no result
///
/// Reads back what the last `taco eval` and `taco bench` that wrote a report cached, with
/// the settings they recorded (OUT/cache/eval/settings.json, OUT/cache/bench/options.json,
/// external methods included), and writes every table, figure and picture again: after
/// moving the originals (--input), after an upgrade of taco's report, or to redraw the
/// pictures of the maps now in OUT/matches (Fig. 2, whose close-ups take LS3 Loop and QECD
/// steps, comes from OUT/cache/pictures/, drawn again only where missing or stale). A score the cache lacks is named (exit 1) and
/// the rest of the report is written; evaluation results the cache lacks are left out, as
/// `taco eval --metrics` leaves out the stages it does not run (a stage that some shapes
/// lack is named, with those shapes, in a warning).
#[derive(clap::Args)]
#[command(after_help = super::EXIT_CODES)]
pub struct Args {
    /// A folder written by `taco build` (and `taco eval`, `taco match`, `taco bench`).
    build: PathBuf,
    /// The originals' folder, when it moved since the build.
    #[arg(long, value_name = "DIR")]
    input: Option<PathBuf>,
    /// Worker threads for reading the cache and drawing (default: all cores).
    #[arg(long, short)]
    jobs: Option<usize>,
    /// Print the file:// URL of the 3-D report (index.html) at the end, to open in a browser.
    #[arg(long)]
    open: bool,
    /// Other builds of the same dataset (the challenge tracks, `taco build --track`): their
    /// Table 1 (from `taco bench`) beside this build's and their ground truth (from
    /// `taco eval`), in report/tracks.md, tracks.csv and Fig. 8 per track (docs/tracks.md).
    /// A build not yet scored (this one included) shows its ground truth only.
    #[arg(long, value_name = "DIR", num_args = 1..)]
    tracks: Vec<PathBuf>,
}

/// `taco report BUILD --tracks DIRS` (the demo's last step).
pub(super) fn with_tracks(build: &Path, tracks: Vec<PathBuf>) -> Result<Outcome> {
    run(Args {
        build: build.to_path_buf(),
        input: None,
        jobs: None,
        open: false,
        tracks,
    })
}

pub fn run(args: Args) -> Result<Outcome> {
    let out = &args.build;
    let manifest =
        Manifest::read(out).with_context(|| format!("{} is not a build folder", out.display()))?;
    let cache = Cache::new(out);
    let jobs = super::jobs(args.jobs);
    let mut failures = Vec::new();
    let evaluation = match cache.value::<EvalRecord>(EVAL_RECORD) {
        Some(record) => {
            let opts = EvalOptions::cached(&record, jobs, args.input.clone())?;
            let e = evaluate(out, &opts, &Bars::new())
                .with_context(|| format!("reading the evaluation of {}", out.display()))?;
            write_evaluation(out, &e, &opts.eigen)?;
            for gap in evaluation_gaps(out, &manifest, &opts, &e) {
                tracing::warn!("{gap}");
            }
            failures.extend(e.failures.iter().cloned());
            say!("evaluation: {} shapes read back", e.evaluated);
            Some(e)
        }
        None => {
            say!(
                "evaluation: none recorded (run `taco eval {}`)",
                out.display()
            );
            None
        }
    };
    match cache.value::<BenchRecord>(BENCH_RECORD) {
        Some(record) => {
            let opts = BenchOptions::cached(&record, jobs, args.input.clone())?;
            let b = bench(out, &opts, &Bars::new())
                .with_context(|| format!("reading the scores of {}", out.display()))?;
            failures.extend(b.failures.iter().cloned());
            // Before the page: index.html embeds summary.md with its Tracks section.
            if !args.tracks.is_empty() {
                let truth = TrackTruth::new(&manifest, evaluation.as_ref());
                write_tracks(out, &manifest, &b.scores, truth, &args.tracks, jobs)?;
            }
            super::bench::write_report(out, args.input.as_deref(), &b, jobs)?;
        }
        None => {
            say!("scores: none recorded (run `taco bench {}`)", out.display());
            if !args.tracks.is_empty() {
                // The ground truth of every build; TOSCA's and this build's columns show —.
                let truth = TrackTruth::new(&manifest, evaluation.as_ref());
                write_tracks(out, &manifest, &[], truth, &args.tracks, jobs)?;
            }
            write_pictures(out, args.input.as_deref(), &drawn_methods(out)?, jobs)?;
        }
    }
    for (n, e) in &failures {
        eprintln!("failed: {n}: {e}");
    }
    let page = out.join(REPORT_DIR).join("index.html");
    if args.open {
        let path = std::fs::canonicalize(&page).unwrap_or(page.clone());
        // Percent-encoded (a space is %20), as a browser's address bar takes it.
        match url::Url::from_file_path(&path) {
            Ok(u) => println!("{u}"),
            Err(()) => println!("file://{}", path.display()),
        }
    } else {
        say!("report in {} (and summary.md beside it)", page.display());
    }
    Ok(Outcome::from_failures(failures.len()))
}

/// Per-shape stages of the evaluation that some of its shapes lack in the cache (left out
/// of the report), each a line naming them; a stage that no shape has was not run.
fn evaluation_gaps(
    out: &Path,
    manifest: &Manifest,
    opts: &EvalOptions,
    e: &Evaluation,
) -> Vec<String> {
    let selected: Vec<&str> = manifest
        .shapes
        .iter()
        .map(|s| s.name.as_str())
        .filter(|n| opts.only.as_ref().map_or(true, |r| r.is_match(n)))
        .collect();
    let stages: [(&str, &str, BTreeSet<&str>); 3] = [
        (
            "distances",
            "distances",
            e.shapes.iter().map(|s| s.name.as_str()).collect(),
        ),
        (
            "eigenbases",
            "spectral",
            e.spectral.iter().map(|s| s.name.as_str()).collect(),
        ),
        (
            "geodesic distortion",
            "geodesic",
            e.geodesic.iter().map(|s| s.name.as_str()).collect(),
        ),
    ];
    stages
        .iter()
        .filter(|(_, _, have)| !have.is_empty())
        .filter_map(|(what, metric, have)| {
            let lacking: Vec<&str> = selected
                .iter()
                .copied()
                .filter(|n| !have.contains(n))
                .collect();
            (!lacking.is_empty()).then(|| {
                format!(
                    "evaluation: no {what} in the cache for {} shape{} ({}), left out of the \
                     report; `taco eval {} --metrics {metric}` computes it",
                    lacking.len(),
                    if lacking.len() == 1 { "" } else { "s" },
                    lacking.join(", "),
                    out.display()
                )
            })
        })
        .collect()
}

/// The tracks table of the build `out` (its `scores` and `truth`) beside the builds in
/// `dirs`, each read back from its bench and eval caches. A build is named by its track,
/// or by its folder where two builds share a track.
fn write_tracks(
    out: &Path,
    manifest: &Manifest,
    scores: &[PairScore],
    truth: TrackTruth,
    dirs: &[PathBuf],
    jobs: usize,
) -> Result<()> {
    let mut builds = Vec::new();
    for dir in dirs {
        let m = Manifest::read(dir)
            .with_context(|| format!("--tracks {}: not a build folder", dir.display()))?;
        let scores = match Cache::new(dir).value::<BenchRecord>(BENCH_RECORD) {
            Some(record) => {
                let opts = BenchOptions::cached(&record, jobs, None)?;
                let b = bench(dir, &opts, &Bars::new())
                    .with_context(|| format!("reading the scores of {}", dir.display()))?;
                for (n, e) in &b.failures {
                    tracing::warn!("--tracks {}: {n}: {e}", dir.display());
                }
                b.scores
            }
            None => {
                tracing::warn!(
                    "--tracks {}: not scored (`taco bench {}` scores it): its column shows —, \
                     its ground truth is shown",
                    dir.display(),
                    dir.display()
                );
                Vec::new()
            }
        };
        let truth = TrackTruth::new(&m, cached_evaluation(dir, jobs).as_ref());
        builds.push((m.track.clone(), dir.as_path(), scores, truth));
    }
    let base_name = manifest.track.name();
    let named = |track: &str, dir: &Path| {
        let shared =
            builds.iter().filter(|b| b.0.name() == track).count() > 1 || track == base_name;
        if shared {
            std::fs::canonicalize(dir)
                .ok()
                .and_then(|d| d.file_name().map(|f| f.to_string_lossy().into_owned()))
                .unwrap_or_else(|| dir.display().to_string())
        } else {
            track.to_string()
        }
    };
    let mut tracks: Vec<TrackScores> = Vec::new();
    for (track, dir, scores, truth) in &builds {
        let name = named(track.name(), dir);
        if name == base_name
            || name == taco::report::tracks::MIXED
            || tracks.iter().any(|t| t.name == name)
        {
            anyhow::bail!(
                "--tracks {}: its name {name} is taken by another build; give the folders \
                 names of their own",
                dir.display()
            );
        }
        tracks.push(TrackScores {
            name,
            dataset: track_dataset(track),
            scores: scores.clone(),
            truth: truth.clone(),
        });
    }
    let base = TrackScores {
        name: base_name.to_string(),
        dataset: Dataset::Taco,
        scores: scores.to_vec(),
        truth,
    };
    let md = taco::report::tracks::write(&out.join(REPORT_DIR), &base, &tracks)?;
    for line in md
        .lines()
        .take_while(|l| !l.starts_with(taco::report::tracks::LONG_TABLE_INTRO))
    {
        say!("{line}");
    }
    Ok(())
}

/// What `taco eval` cached for the track build `dir`: none when it was never evaluated,
/// or when it cannot be read back (a warning says why; its row of the ground-truth table
/// then shows —). Shapes it failed are named in warnings.
fn cached_evaluation(dir: &Path, jobs: usize) -> Option<Evaluation> {
    let record = Cache::new(dir).value::<EvalRecord>(EVAL_RECORD)?;
    let read = EvalOptions::cached(&record, jobs, None)
        .and_then(|opts| evaluate(dir, &opts, &Bars::new()));
    match read {
        Ok(e) => {
            for (n, err) in &e.failures {
                tracing::warn!("--tracks {}: evaluation: {n}: {err}", dir.display());
            }
            Some(e)
        }
        Err(err) => {
            tracing::warn!(
                "--tracks {}: its evaluation cannot be read back ({err:#}); its ground truth \
                 is left out",
                dir.display()
            );
            None
        }
    }
}

/// The dataset whose scores are a track's in the tracks table: PARTIAL on `partial`,
/// POINTS on `pointcloud` (their TACO is the paper's), else TACO.
pub(super) fn track_dataset(track: &Track) -> Dataset {
    match track {
        Track::Partial { .. } if track.derives_data() => Dataset::Partial,
        Track::PointCloud { .. } => Dataset::Points,
        _ => Dataset::Taco,
    }
}
