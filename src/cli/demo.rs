//! `taco demo`: the main job — build, evaluation, the four matching methods and their
//! scores (Table 1) — on the embedded synthetic class or a given dataset folder.

use std::path::{Path, PathBuf};

use anyhow::Result;

use super::progress::Bars;
use super::remesh::RemeshOptions;
use super::Outcome;
use taco::bench::{bench, BenchOptions};
use taco::build::{build, BuildOptions};
use taco::eval::{evaluate, EvalOptions, Metric};
use taco::io::write_mesh;
use taco::matching::run::{run as run_matching, MatchOptions, MatchSettings, Method};
use taco::remesh::RemeshParams;
use taco::shard::Portion;
use taco::store::folder::Dataset;
use taco::synth::finger_class;
use taco::track::Track;

/// Samples of ReMatching's low-resolution remesh and of Scalable FMaps on the synthetic
/// class (3,602 vertices a pose; the methods' defaults, 3000, suit TOSCA's 4–53 k).
const SYNTHETIC_SAMPLES: usize = 800;
/// Geodesic sources on the synthetic class: eq. 4's FPS samples and `taco bench`'s
/// target-side sample (the defaults, 5000 and 4000, would take every vertex: a minute of
/// heat solves for a class that needs far fewer to be measured).
const SYNTHETIC_GEODESIC_SAMPLES: usize = 1000;

/// The main job: build, evaluate, match and score the embedded synthetic class (or a
/// dataset folder)
///
/// Without INPUT, generates a synthetic class (an articulated tube in 5 poses sharing one
/// connectivity, bent near-isometrically at two joints) into DIR/input. Builds it (or
/// INPUT) into DIR/build, evaluates it, runs the four matching methods (fmaps, zoomout,
/// scalable, rematching) on every pair of TOSCA and TACO and scores them, exactly as
/// `taco build`, `taco eval`, `taco match` and `taco bench` do with their defaults (on the
/// synthetic class, ReMatching and Scalable FMaps use 800 samples, eq. 4 and the scoring
/// 1000 geodesic sources), and prints Table 1. With --tracks, also builds each challenge
/// track into DIR/NAME, evaluates its ground truth (distances, eq. 4), matches and scores
/// it with every method that applies, and adds the tracks table to DIR/build's report.
/// Everything is cached: a rerun recomputes nothing.
#[derive(clap::Args)]
#[command(after_help = super::EXIT_CODES)]
pub struct Args {
    /// A dataset folder to use instead of the synthetic class.
    input: Option<PathBuf>,
    /// Output folder.
    #[arg(short, long, default_value = "taco-demo")]
    output: PathBuf,
    /// Challenge tracks to build and score beside the paper's build (docs/tracks.md), e.g.
    /// `--tracks strong partial pointcloud` (parameters as `taco build --track`).
    #[arg(long, value_name = "NAME[:PARAM=VALUE,…]", num_args = 1.., value_parser = str::parse::<Track>)]
    tracks: Vec<Track>,
    #[command(flatten)]
    remesh: RemeshOptions,
}

/// What every build of the demo shares.
struct Job {
    input: PathBuf,
    synthetic: bool,
    params: RemeshParams,
    jobs: usize,
}

pub fn run(args: Args) -> Result<Outcome> {
    if let Some(t) = args.tracks.iter().find(|t| **t == Track::default()) {
        anyhow::bail!(
            "--tracks {}: the demo's main build is that track already",
            t.name()
        );
    }
    for (i, t) in args.tracks.iter().enumerate() {
        if args.tracks[..i].iter().any(|u| u.name() == t.name()) {
            anyhow::bail!(
                "--tracks: {} is given twice; each track goes into DIR/{}, so give each \
                 track once (other parameters: `taco build --track` into folders of their own, \
                 then `taco report --tracks`)",
                t.name(),
                t.name()
            );
        }
    }
    let base_params = args.remesh.params()?;
    let track_params = args
        .tracks
        .iter()
        .map(|t| {
            super::build::track_params(t, &args.remesh)
                .map_err(|e| anyhow::anyhow!("--tracks {}: {e:#}", t.name()))
        })
        .collect::<Result<Vec<_>>>()?;
    let synthetic = args.input.is_none();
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
    let job = Job {
        input,
        synthetic,
        params: base_params,
        jobs: super::jobs(None),
    };
    let out = args.output.join("build");
    let mut failures = pipeline(&job, &out, &Track::default(), &job.params)?;
    let mut dirs = Vec::new();
    for (t, params) in args.tracks.iter().zip(&track_params) {
        let dir = args.output.join(t.name());
        say!("track {}: {}", t.name(), dir.display());
        // One track that cannot be completed (say, every part too small to match) is that
        // track's failure; the others and the report go on, showing what it has.
        match pipeline(&job, &dir, t, params) {
            Ok(n) => failures += n,
            Err(e) => {
                eprintln!("failed: track {}: {e:#}", t.name());
                failures += 1;
            }
        }
        if dir.join(taco::manifest::MANIFEST).is_file() {
            dirs.push(dir);
        }
    }
    if !dirs.is_empty() {
        if let Outcome::InputsFailed = super::report::with_tracks(&out, dirs)? {
            failures += 1;
        }
    }
    say!(
        "input in {}, build in {}, report in {}",
        job.input.display(),
        out.display(),
        out.join("report/summary.md").display()
    );
    Ok(Outcome::from_failures(failures))
}

/// Builds `track` (with remeshing `params`) into `out`, evaluates it (all stages for the paper's build; the ground
/// truth's, distances and eq. 4, for a track), runs every method that applies on its
/// datasets (TOSCA and TACO; a track's own: TACO, PARTIAL or POINTS), scores them and
/// writes the report; returns the number of failures.
fn pipeline(job: &Job, out: &Path, track: &Track, params: &RemeshParams) -> Result<usize> {
    let opts = BuildOptions {
        params: params.clone(),
        track: track.clone(),
        jobs: job.jobs,
        only: None,
        class_regex: None,
        pairs: true,
        vts: None,
        shard: None,
    };
    let report = build(&job.input, out, &opts, &Bars::new())?;
    super::build::print_summary(&report)?;
    let paper = *track == Track::default();
    let mut eval_opts = EvalOptions {
        jobs: job.jobs,
        ..Default::default()
    };
    if !paper {
        eval_opts.metrics = vec![Metric::Distances, Metric::Geodesic];
    }
    if job.synthetic {
        eval_opts.geodesic_samples = SYNTHETIC_GEODESIC_SAMPLES;
    }
    let e = evaluate(out, &eval_opts, &Bars::new())?;
    taco::report::write_evaluation(out, &e, &eval_opts.eigen)?;
    super::eval::print_summary(&e)?;
    let mut settings = MatchSettings::default();
    if job.synthetic {
        settings.rematching.samples = SYNTHETIC_SAMPLES;
        settings.scalable.samples = SYNTHETIC_SAMPLES;
    }
    let datasets = if paper {
        vec![Dataset::Tosca, Dataset::Taco]
    } else {
        vec![super::report::track_dataset(track)]
    };
    let mut failures = report.manifest.failures.len() + e.failures.len();
    for method in Method::ALL {
        if datasets.contains(&Dataset::Points) && method.needs_faces() {
            continue;
        }
        let summary = run_matching(
            out,
            &MatchOptions {
                jobs: job.jobs,
                method,
                datasets: datasets.clone(),
                only: None,
                both_directions: false,
                pairs_sample: None,
                settings: settings.clone(),
                input: None,
                portion: Portion::All,
            },
            &Bars::new(),
        )?;
        super::matching::print_summary(out, method, &summary)?;
        failures += summary.failures.len();
    }
    let mut bench_opts = BenchOptions {
        jobs: job.jobs,
        ..Default::default()
    };
    if job.synthetic {
        bench_opts.eval_sample = SYNTHETIC_GEODESIC_SAMPLES;
    }
    let b = bench(out, &bench_opts, &Bars::new())?;
    for (n, err) in &b.failures {
        eprintln!("failed: {n}: {err}");
    }
    super::bench::write_report(out, None, &b, job.jobs)?;
    Ok(failures + b.failures.len())
}
