//! Subcommands of the `taco` binary.

mod build;
mod demo;
mod eval;
mod info;
mod remesh;

use std::io::IsTerminal;
use std::process::ExitCode;

use clap::{ArgAction, Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "taco",
    version,
    about = "Build and evaluate connectivity-altered shape-matching benchmarks (TACO)",
    long_about = "taco remeshes every shape of a dataset whose poses share one triangulation \
                  (LS3 Loop subdivision + Quadric Edge Collapse, as MeshLab does), so that \
                  poses no longer share connectivity, and computes new ground-truth \
                  correspondences between the remeshed poses."
)]
struct Cli {
    /// Only print errors.
    #[arg(short, long, global = true, conflicts_with = "verbose")]
    quiet: bool,
    /// More log output (-v debug, -vv trace).
    #[arg(short, long, global = true, action = ArgAction::Count)]
    verbose: u8,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    Info(info::Args),
    Build(build::Args),
    Eval(eval::Args),
    Remesh(remesh::Args),
    Demo(demo::Args),
}

pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let level = match (cli.quiet, cli.verbose) {
        (true, _) => "error",
        (_, 0) => "info",
        (_, 1) => "debug",
        _ => "trace",
    };
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_env("TACO_LOG")
                .unwrap_or_else(|_| level.into()),
        )
        .with_writer(std::io::stderr)
        .with_ansi(std::io::stderr().is_terminal())
        .with_target(false)
        .without_time()
        .init();
    let result = match cli.command {
        Command::Info(a) => info::run(a),
        Command::Build(a) => build::run(a),
        Command::Eval(a) => eval::run(a),
        Command::Remesh(a) => remesh::run(a),
        Command::Demo(a) => demo::run(a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
