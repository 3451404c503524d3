//! `taco demo`: the main job — build, evaluation, the four matching methods and their
//! scores (Table 1) — on the embedded synthetic class or a given dataset folder.

use std::path::PathBuf;

use anyhow::Result;

use super::progress::Bars;
use super::remesh::RemeshOptions;
use super::Outcome;
use taco::bench::{bench, BenchOptions};
use taco::build::{build, BuildOptions};
use taco::eval::{evaluate, EvalOptions};
use taco::io::write_mesh;
use taco::matching::run::{run as run_matching, MatchOptions, MatchSettings, Method};
use taco::shard::Portion;
use taco::store::folder::Dataset;
use taco::synth::finger_class;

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
/// 1000 geodesic sources), and prints Table 1.
/// Everything is cached: a rerun recomputes nothing.
#[derive(clap::Args)]
#[command(after_help = super::EXIT_CODES)]
pub struct Args {
    /// A dataset folder to use instead of the synthetic class.
    input: Option<PathBuf>,
    /// Output folder.
    #[arg(short, long, default_value = "taco-demo")]
    output: PathBuf,
    #[command(flatten)]
    remesh: RemeshOptions,
}

pub fn run(args: Args) -> Result<Outcome> {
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
    let opts = BuildOptions {
        params: args.remesh.params()?,
        track: Default::default(),
        jobs: super::jobs(None),
        only: None,
        class_regex: None,
        pairs: true,
        vts: None,
        shard: None,
    };
    let out = args.output.join("build");
    let report = build(&input, &out, &opts, &Bars::new())?;
    super::build::print_summary(&report)?;
    let mut eval_opts = EvalOptions {
        jobs: opts.jobs,
        ..Default::default()
    };
    if synthetic {
        eval_opts.geodesic_samples = SYNTHETIC_GEODESIC_SAMPLES;
    }
    let e = evaluate(&out, &eval_opts, &Bars::new())?;
    taco::report::write_evaluation(&out, &e, &eval_opts.eigen)?;
    super::eval::print_summary(&e)?;
    let mut settings = MatchSettings::default();
    if synthetic {
        settings.rematching.samples = SYNTHETIC_SAMPLES;
        settings.scalable.samples = SYNTHETIC_SAMPLES;
    }
    let mut match_failures = 0;
    for method in Method::ALL {
        let summary = run_matching(
            &out,
            &MatchOptions {
                jobs: opts.jobs,
                method,
                datasets: vec![Dataset::Tosca, Dataset::Taco],
                only: None,
                both_directions: false,
                pairs_sample: None,
                settings: settings.clone(),
                input: None,
                portion: Portion::All,
            },
            &Bars::new(),
        )?;
        super::matching::print_summary(&out, method, &summary)?;
        match_failures += summary.failures.len();
    }
    let mut bench_opts = BenchOptions {
        jobs: opts.jobs,
        ..Default::default()
    };
    if synthetic {
        bench_opts.eval_sample = SYNTHETIC_GEODESIC_SAMPLES;
    }
    let b = bench(&out, &bench_opts, &Bars::new())?;
    for (n, err) in &b.failures {
        eprintln!("failed: {n}: {err}");
    }
    super::bench::write_report(&out, None, &b, opts.jobs)?;
    say!(
        "input in {}, build in {}, report in {}",
        input.display(),
        out.display(),
        out.join("report/summary.md").display()
    );
    Ok(Outcome::from_failures(
        report.manifest.failures.len() + e.failures.len() + match_failures + b.failures.len(),
    ))
}
