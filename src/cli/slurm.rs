//! `taco slurm`: ready-to-submit Slurm scripts for a sharded build (`docs/scale-out.md`).

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::Parser;

use super::Outcome;
use taco::io::write_atomic;

/// Largest array index Slurm accepts by default (MaxArraySize = 1001).
const MAX_ARRAY_SIZE: usize = 1001;

/// Write Slurm scripts that build a dataset as a job array of shards, then merge it
///
/// Writes OUT/slurm/shapes.sbatch (an array job: task K runs `taco build IN -o OUT --shard
/// K/N BUILD-OPTIONS`, with N fixed in the script), merge.sbatch (`taco merge OUT`) and
/// submit.sh, which submits the array, then the merge with --dependency=afterany (it runs
/// even when a task failed, and then lists what is missing) and prints both job ids. The
/// scripts call this taco binary by absolute path unless --taco names another. Logs go to
/// OUT/slurm/logs/. To rerun failed tasks after fixing their cause: `sbatch
/// --array=17,42 OUT/slurm/shapes.sbatch`, then `sbatch OUT/slurm/merge.sbatch`.
///
/// Build options (--only, --preset, --pairs, …) go after `--`: `taco slurm IN -o OUT
/// --shards 64 -- --preset strong`.
#[derive(clap::Args)]
#[command(after_help = super::EXIT_CODES)]
pub struct Args {
    /// Dataset folder.
    input: PathBuf,
    /// Output folder (on a filesystem every node mounts).
    #[arg(short, long)]
    output: PathBuf,
    /// Number of shards (array tasks), at most MaxArraySize.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=MAX_ARRAY_SIZE as u64))]
    shards: u64,
    /// Slurm partition (default: the cluster's default partition).
    #[arg(long)]
    partition: Option<String>,
    /// Time limit per task, in Slurm's syntax (e.g. 04:00:00).
    #[arg(long, default_value = "04:00:00")]
    time: String,
    /// Memory per task, in Slurm's syntax (e.g. 8G).
    #[arg(long, default_value = "8G")]
    mem: String,
    /// CPUs per task (also taco's --jobs).
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u64).range(1..))]
    cpus_per_task: u64,
    /// At most this many tasks at once (the array's %M).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    throttle: Option<u64>,
    /// The taco binary the scripts run (default: this one).
    #[arg(long)]
    taco: Option<PathBuf>,
    /// Options of `taco build` (after `--`).
    #[arg(last = true)]
    build_options: Vec<String>,
}

/// A word for a bash script, single-quoted unless it is plainly safe.
fn quote(s: &str) -> String {
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=:%+,@".contains(c))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

fn absolute(p: &Path) -> Result<PathBuf> {
    std::path::absolute(p).with_context(|| format!("cannot make {} absolute", p.display()))
}

pub fn run(args: Args) -> Result<Outcome> {
    // The build options must parse as `taco build`'s (errors now, not on the cluster).
    let mut probe = vec![
        "taco".to_string(),
        "build".into(),
        "IN".into(),
        "-o".into(),
        "OUT".into(),
    ];
    probe.extend(args.build_options.iter().cloned());
    if let Err(e) = super::Cli::try_parse_from(&probe) {
        bail!("the build options after `--` are not those of `taco build`:\n{e}");
    }
    if args
        .build_options
        .iter()
        .any(|o| o == "--shard" || o.starts_with("--shard="))
    {
        bail!("--shard is set by the scripts; leave it out of the build options");
    }
    let input = absolute(&args.input)?;
    let output = absolute(&args.output)?;
    if !input.is_dir() {
        bail!("{} is not a folder", input.display());
    }
    let taco = match &args.taco {
        Some(t) => absolute(t)?,
        None => std::env::current_exe().context("cannot find this taco binary")?,
    };
    let dir = output.join("slurm");
    std::fs::create_dir_all(dir.join("logs"))
        .with_context(|| format!("cannot create {}", dir.display()))?;
    let n = args.shards;
    let throttle = args.throttle.map_or(String::new(), |m| format!("%{m}"));
    let partition = args.partition.as_deref().map_or(String::new(), |p| {
        format!("#SBATCH --partition={}\n", quote(p))
    });
    let build_options: Vec<String> = args.build_options.iter().map(|o| quote(o)).collect();
    let logs = quote(&dir.join("logs").display().to_string());
    let (taco, input_q, output_q) = (
        quote(&taco.display().to_string()),
        quote(&input.display().to_string()),
        quote(&output.display().to_string()),
    );
    let shapes = format!(
        "#!/bin/bash\n\
         # Written by `taco slurm`: shard $SLURM_ARRAY_TASK_ID of {n} of the build of {input_q}.\n\
         # Rerun failed tasks: sbatch --array=17,42 {dir}/shapes.sbatch\n\
         #SBATCH --job-name=taco-shapes\n\
         #SBATCH --array=0-{last}{throttle}\n\
         #SBATCH --cpus-per-task={cpus}\n\
         #SBATCH --mem={mem}\n\
         #SBATCH --time={time}\n\
         {partition}\
         #SBATCH --output={logs}/shapes-%A_%a.out\n\
         set -euo pipefail\n\
         # Fixed here: SLURM_ARRAY_TASK_COUNT is the count of a (partial) resubmission.\n\
         N={n}\n\
         exec {taco} build {input_q} -o {output_q} --shard \"$SLURM_ARRAY_TASK_ID/$N\" --jobs {cpus} {opts}\n",
        dir = quote(&dir.display().to_string()),
        last = n - 1,
        cpus = args.cpus_per_task,
        mem = quote(&args.mem),
        time = quote(&args.time),
        opts = build_options.join(" "),
    );
    let merge = format!(
        "#!/bin/bash\n\
         # Written by `taco slurm`: merges the shards of {output_q} (exit 1 lists missing shapes).\n\
         #SBATCH --job-name=taco-merge\n\
         #SBATCH --cpus-per-task={cpus}\n\
         #SBATCH --mem={mem}\n\
         #SBATCH --time={time}\n\
         {partition}\
         #SBATCH --output={logs}/merge-%j.out\n\
         set -euo pipefail\n\
         exec {taco} merge {output_q} --jobs {cpus}\n",
        cpus = args.cpus_per_task,
        mem = quote(&args.mem),
        time = quote(&args.time),
    );
    let submit = "#!/bin/bash\n\
         # Written by `taco slurm`: submits the shard array, then the merge after it (afterany:\n\
         # the merge also runs when a task failed, and names what is missing). Prints both ids.\n\
         set -euo pipefail\n\
         here=$(cd \"$(dirname \"$0\")\" && pwd)\n\
         shapes=$(sbatch --parsable \"$here/shapes.sbatch\")\n\
         shapes=${shapes%%;*}\n\
         merge=$(sbatch --parsable --dependency=afterany:\"$shapes\" \"$here/merge.sbatch\")\n\
         echo \"shapes job $shapes\"\n\
         echo \"merge job ${merge%%;*}\"\n";
    for (name, text) in [
        ("shapes.sbatch", shapes),
        ("merge.sbatch", merge),
        ("submit.sh", submit.to_string()),
    ] {
        write_atomic(&dir.join(name), text.as_bytes())?;
        set_executable(&dir.join(name))?;
    }
    say!(
        "wrote {}/{{shapes.sbatch,merge.sbatch,submit.sh}} ({n} shards); submit with: bash {}/submit.sh",
        dir.display(),
        dir.display()
    );
    Ok(Outcome::Success)
}

fn set_executable(p: &Path) -> Result<()> {
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(p, std::fs::Permissions::from_mode(0o755))
        .with_context(|| format!("cannot make {} executable", p.display()))
}
