//! Subcommands of the `taco` binary.

#[macro_use]
mod out;
mod bench;
mod build;
mod demo;
mod eval;
mod geodesics;
mod info;
mod lowres;
mod matching;
mod progress;
mod remesh;
mod render_steps;
mod report;
mod slurm;
mod spectrum;
mod stage;

use std::io::IsTerminal;
use std::process::ExitCode;

use clap::{ArgAction, Parser, Subcommand};
use tracing_subscriber::filter::Targets;
use tracing_subscriber::layer::SubscriberExt;
use tracing_subscriber::util::SubscriberInitExt;

const EXIT_CODES: &str = "Exit codes: 0 success; 1 some inputs failed (each is named on stderr, \
                          the others are done); 2 usage error or fatal error (unreadable input \
                          folder, unwritable output, bad parameter).";

/// `taco --version`: the version, the libraries this build runs with, and the source
/// fingerprint that keys the caches (the manifest's `versions.source`).
fn long_version() -> &'static str {
    static TEXT: std::sync::LazyLock<String> = std::sync::LazyLock::new(|| {
        let v = taco::versions();
        format!(
            "{}\nOpenMesh {}, CGAL {}, FLANN {}, CHOLMOD {}\neigensolver compiled for: {}\n\
             source {} (results cached by a build of other sources or for another \
             instruction set are recomputed)",
            v.taco, v.openmesh, v.cgal, v.flann, v.cholmod, v.cpp_target, v.source
        )
    });
    &TEXT
}

#[derive(Parser)]
#[command(
    name = "taco",
    version,
    long_version = long_version(),
    about = "Build and evaluate connectivity-altered shape-matching benchmarks (TACO)",
    long_about = "taco remeshes every shape of a dataset whose poses share one triangulation \
                  (LS3 Loop subdivision + Quadric Edge Collapse, as MeshLab does), so that \
                  poses no longer share connectivity, and computes new ground-truth \
                  correspondences between the remeshed poses.",
    after_help = EXIT_CODES
)]
pub(crate) struct Cli {
    /// Print nothing but errors: no progress, no summaries, no warnings (data that a
    /// command exists to print, such as `taco info`'s rows, is still printed).
    #[arg(short, long, global = true, conflicts_with = "verbose")]
    quiet: bool,
    /// More log output on stderr: -v each stage of each shape with timings, -vv more.
    /// TACO_LOG sets the levels instead (e.g. TACO_LOG=debug or info,taco::remesh=trace).
    #[arg(short, long, global = true, action = ArgAction::Count)]
    verbose: u8,
    #[command(subcommand)]
    command: Command,
}

impl Cli {
    /// The checks of a command's options beyond their syntax that need no input (those
    /// `taco slurm` runs before writing scripts).
    pub(crate) fn check(&self) -> anyhow::Result<()> {
        if let Command::Build(args) = &self.command {
            args.params()?;
        }
        Ok(())
    }
}

#[derive(Subcommand)]
enum Command {
    Info(info::Args),
    Build(build::Args),
    Merge(build::MergeArgs),
    Slurm(slurm::Args),
    Eval(eval::Args),
    Remesh(remesh::Args),
    RenderSteps(render_steps::Args),
    Lowres(lowres::Args),
    Spectrum(spectrum::Args),
    Geodesics(geodesics::Args),
    Match(matching::Args),
    Bench(bench::Args),
    Report(report::Args),
    Demo(demo::Args),
}

/// How a command that ran to its end went.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// Exit code 0.
    Success,
    /// Exit code 1: some inputs failed, the rest is done.
    InputsFailed,
}

impl Outcome {
    pub fn from_failures(n: usize) -> Outcome {
        if n == 0 {
            Outcome::Success
        } else {
            Outcome::InputsFailed
        }
    }
}

/// Exit code of a usage or fatal error.
const FATAL: u8 = 2;

pub fn main() -> ExitCode {
    let cli = Cli::parse(); // usage errors exit with 2
    out::set_quiet(cli.quiet);
    let level = match (cli.quiet, cli.verbose) {
        (true, _) => "error",
        (_, 0) => "info",
        (_, 1) => "debug",
        _ => "trace",
    };
    // TACO_LOG: a default level and per-module levels, `info,taco::remesh=trace`.
    let filter: Targets = std::env::var("TACO_LOG")
        .ok()
        .and_then(|f| f.parse().ok())
        .unwrap_or_else(|| level.parse().expect("a level is a filter"));
    tracing_subscriber::fmt()
        .with_max_level(tracing::Level::TRACE) // `filter` decides
        .with_writer(std::io::stderr)
        .with_ansi(std::io::stderr().is_terminal())
        .with_target(false)
        .without_time()
        .finish()
        .with(filter)
        .init();
    let result = match cli.command {
        Command::Info(a) => info::run(a),
        Command::Build(a) => build::run(a),
        Command::Merge(a) => build::merge(a),
        Command::Slurm(a) => slurm::run(a),
        Command::Eval(a) => eval::run(a),
        Command::Remesh(a) => remesh::run(a),
        Command::RenderSteps(a) => render_steps::run(a),
        Command::Lowres(a) => lowres::run(a),
        Command::Spectrum(a) => spectrum::run(a),
        Command::Geodesics(a) => geodesics::run(a),
        Command::Match(a) => matching::run(a),
        Command::Bench(a) => bench::run(a),
        Command::Report(a) => report::run(a),
        Command::Demo(a) => demo::run(a),
    };
    match result {
        Ok(Outcome::Success) => ExitCode::SUCCESS,
        Ok(Outcome::InputsFailed) => ExitCode::from(1),
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(FATAL)
        }
    }
}

/// Worker threads: the option's value, or all cores.
/// Reads the one input mesh of a single-mesh command; `None` (the error printed) when it
/// cannot be read, so that the command exits 1 as for any failed input.
pub fn read_input(path: &std::path::Path) -> Option<taco::Mesh> {
    match taco::io::read_mesh(path) {
        Ok(m) => Some(m),
        Err(e) => {
            eprintln!("error: {e}");
            None
        }
    }
}

pub fn jobs(option: Option<usize>) -> usize {
    option.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}
