//! `taco slurm`: ready-to-submit Slurm scripts for the whole pipeline, every stage a job
//! array of shards (`docs/scale-out.md`).

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::Parser;

use super::Outcome;
use taco::io::write_atomic;
use taco::matching::run::Method;

/// Largest array index Slurm accepts by default (MaxArraySize = 1001).
const MAX_ARRAY_SIZE: usize = 1001;

/// A stage of the pipeline, in pipeline order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, clap::ValueEnum)]
enum PipelineStage {
    Build,
    Eval,
    Match,
    Bench,
}

/// Write Slurm scripts that run the pipeline — build, eval, match, bench — as job arrays
///
/// Every selected stage is an array of N tasks (task K runs the stage with --shard K/N,
/// N fixed in the script) followed by a merge job: OUT/slurm/build.sbatch then
/// build-merge.sbatch (`taco merge`); eval-shapes.sbatch, eval-pairs.sbatch, then
/// eval-merge.sbatch (`taco eval --merge`, the report); one match-METHOD.sbatch per method,
/// then match-merge.sbatch (`taco match --merge` per method: every pair present); then
/// bench.sbatch and bench-merge.sbatch (Table 1). submit.sh submits them all with
/// dependencies and prints every job id: a stage's first array starts when the merge
/// before it succeeded (afterok); within a stage, jobs wait for the arrays before them to
/// end, failed tasks included (afterany), so the stage's merge always runs and exits 1
/// naming every missing item and the shard that owns it, which stops the later stages.
/// The pair shards of eval wait for its shape shards; ZoomOut's array for FMaps' (it
/// refines FMaps' maps); matching for the evaluation's shape stage when both run (it
/// reuses the eigenbases). Logs go to OUT/slurm/logs/. To rerun failed tasks after fixing their
/// cause: `sbatch --array=17,42 OUT/slurm/STAGE.sbatch`, then the stage's merge and the
/// stages after it (`bash OUT/slurm/submit.sh --from STAGE`).
///
/// Options of the stages: build options go after `--` (`-- --preset strong`); the others
/// in --eval-options, --match-options, --bench-options, each one string in shell syntax
/// (`--match-options "--nn approx"`). --shard, --merge and --jobs are set by the scripts.
#[derive(clap::Args)]
#[command(after_help = super::EXIT_CODES)]
pub struct Args {
    /// Dataset folder.
    input: PathBuf,
    /// Output folder (on a filesystem every node mounts).
    #[arg(short, long)]
    output: PathBuf,
    /// Number of shards (array tasks) of every stage, at most MaxArraySize.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=MAX_ARRAY_SIZE as u64))]
    shards: u64,
    /// Stages to run, comma-separated (run in pipeline order).
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "build,eval,match,bench"
    )]
    stages: Vec<PipelineStage>,
    /// Methods of the match and bench stages, comma-separated (Table 1's order).
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "fmaps,zoomout,scalable,rematching"
    )]
    methods: Vec<Method>,
    /// Options of `taco eval`, in shell syntax.
    #[arg(long, value_name = "OPTIONS", allow_hyphen_values = true)]
    eval_options: Option<String>,
    /// Options of `taco match` (every method), in shell syntax.
    #[arg(long, value_name = "OPTIONS", allow_hyphen_values = true)]
    match_options: Option<String>,
    /// Options of `taco bench`, in shell syntax.
    #[arg(long, value_name = "OPTIONS", allow_hyphen_values = true)]
    bench_options: Option<String>,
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
    /// At most this many tasks of an array at once (the array's %M).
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

/// A stage's options: split, checked to parse as `taco COMMAND`'s (errors now, not on the
/// cluster) and free of what the scripts set.
fn stage_options(what: &str, command: &[&str], text: &[String]) -> Result<Vec<String>> {
    for o in text {
        let name = o.split('=').next().unwrap_or(o);
        let name = if name.starts_with("-j") && !name.starts_with("--") {
            "-j"
        } else {
            name
        };
        if ["--shard", "--merge", "--jobs", "-j", "--stage"].contains(&name) {
            bail!("{what}: {name} is set by the scripts; leave it out");
        }
    }
    let mut probe: Vec<String> = ["taco"]
        .iter()
        .chain(command)
        .map(|s| s.to_string())
        .collect();
    probe.extend(text.iter().cloned());
    match super::Cli::try_parse_from(&probe) {
        Err(e) => bail!("{what} are not those of `taco {}`:\n{e}", command[0]),
        Ok(cli) => cli
            .check()
            .with_context(|| format!("{what} do not go together"))?,
    }
    Ok(text.iter().map(|o| quote(o)).collect())
}

fn split(what: &str, text: &Option<String>) -> Result<Vec<String>> {
    match text {
        None => Ok(Vec::new()),
        Some(t) => shlex::split(t).with_context(|| format!("{what}: unbalanced quotes in {t:?}")),
    }
}

/// One job of the pipeline.
struct Job {
    /// Script and job name: `build`, `eval-shapes`, `match-fmaps`, …
    name: String,
    /// Whether it is an array of the shards.
    array: bool,
    /// The command after `taco`, quoted (an array's gets `--shard "$K/$N"` appended).
    command: String,
    /// (dependency kind, job names) it waits for.
    after: Option<(&'static str, Vec<String>)>,
}

pub fn run(args: Args) -> Result<Outcome> {
    let mut stages = args.stages.clone();
    stages.sort();
    stages.dedup();
    let mut methods = args.methods.clone();
    methods.sort_by_key(|m| Method::table_order(m.name()));
    methods.dedup();
    let input = absolute(&args.input)?;
    let output = absolute(&args.output)?;
    if stages.contains(&PipelineStage::Build) && !input.is_dir() {
        bail!("{} is not a folder", input.display());
    }
    let build_options = stage_options(
        "the build options after `--`",
        &["build", "IN", "-o", "OUT"],
        &args.build_options,
    )?;
    let eval_options = stage_options(
        "--eval-options",
        &["eval", "OUT"],
        &split("--eval-options", &args.eval_options)?,
    )?;
    let match_options = stage_options(
        "--match-options",
        &["match", "OUT", "--method", "fmaps"],
        &split("--match-options", &args.match_options)?,
    )?;
    let bench_options = stage_options(
        "--bench-options",
        &["bench", "OUT"],
        &split("--bench-options", &args.bench_options)?,
    )?;
    let taco = match &args.taco {
        Some(t) => absolute(t)?,
        None => std::env::current_exe().context("cannot find this taco binary")?,
    };
    let dir = output.join("slurm");
    std::fs::create_dir_all(dir.join("logs"))
        .with_context(|| format!("cannot create {}", dir.display()))?;
    let (input_q, output_q) = (
        quote(&input.display().to_string()),
        quote(&output.display().to_string()),
    );
    let cpus = args.cpus_per_task;
    let join = |words: &[String]| words.join(" ");

    // The jobs in submission order; `last` is the merge the next stage waits for.
    let mut jobs: Vec<Job> = Vec::new();
    let mut last: Option<String> = None;
    let after_ok = |last: &Option<String>| last.as_ref().map(|l| ("afterok", vec![l.clone()]));
    let mut eval_shapes = None;
    for stage in &stages {
        match stage {
            PipelineStage::Build => {
                jobs.push(Job {
                    name: "build".into(),
                    array: true,
                    command: format!("build {input_q} -o {output_q} {}", join(&build_options)),
                    after: None,
                });
                jobs.push(Job {
                    name: "build-merge".into(),
                    array: false,
                    command: format!("merge {output_q}"),
                    after: Some(("afterany", vec!["build".into()])),
                });
                last = Some("build-merge".into());
            }
            PipelineStage::Eval => {
                let opts = join(&eval_options);
                jobs.push(Job {
                    name: "eval-shapes".into(),
                    array: true,
                    command: format!("eval {output_q} {opts} --stage shapes"),
                    after: after_ok(&last),
                });
                // The pair shards read what the shape shards cached (a shape that failed
                // is left out, and the merge names it).
                jobs.push(Job {
                    name: "eval-pairs".into(),
                    array: true,
                    command: format!("eval {output_q} {opts} --stage pairs"),
                    after: Some(("afterany", vec!["eval-shapes".into()])),
                });
                jobs.push(Job {
                    name: "eval-merge".into(),
                    array: false,
                    command: format!("eval {output_q} {opts} --merge"),
                    after: Some(("afterany", vec!["eval-pairs".into()])),
                });
                eval_shapes = Some("eval-shapes".to_string());
                last = Some("eval-merge".into());
            }
            PipelineStage::Match => {
                let opts = join(&match_options);
                // Matching reuses the evaluation's eigenbases and ZoomOut FMaps' maps: they
                // wait for those arrays to end (afterany: what is missing they compute).
                let after_any = |name: &str| Some(("afterany", vec![name.to_string()]));
                let mut arrays = Vec::new();
                for m in &methods {
                    let name = format!("match-{}", m.name());
                    let after = if *m == Method::Zoomout && methods.contains(&Method::Fmaps) {
                        after_any("match-fmaps")
                    } else if let Some(shapes) = &eval_shapes {
                        after_any(shapes)
                    } else {
                        after_ok(&last)
                    };
                    jobs.push(Job {
                        name: name.clone(),
                        array: true,
                        command: format!("match {output_q} --method {} {opts}", m.name()),
                        after,
                    });
                    arrays.push(name);
                }
                let merges: Vec<String> = methods
                    .iter()
                    .map(|m| {
                        format!(
                            "\"$taco\" match {output_q} --method {} {opts} --merge --jobs {cpus} || status=1",
                            m.name()
                        )
                    })
                    .collect();
                jobs.push(Job {
                    name: "match-merge".into(),
                    array: false,
                    command: merges.join("\n"),
                    after: Some(("afterany", arrays)),
                });
                last = Some("match-merge".into());
            }
            PipelineStage::Bench => {
                let names: Vec<&str> = methods.iter().map(|m| m.name()).collect();
                let opts = format!("--methods {} {}", names.join(","), join(&bench_options));
                jobs.push(Job {
                    name: "bench".into(),
                    array: true,
                    command: format!("bench {output_q} {opts}"),
                    after: after_ok(&last),
                });
                jobs.push(Job {
                    name: "bench-merge".into(),
                    array: false,
                    command: format!("bench {output_q} {opts} --merge"),
                    after: Some(("afterany", vec!["bench".into()])),
                });
                last = Some("bench-merge".into());
            }
        }
    }

    let n = args.shards;
    let throttle = args.throttle.map_or(String::new(), |m| format!("%{m}"));
    let partition = args.partition.as_deref().map_or(String::new(), |p| {
        format!("#SBATCH --partition={}\n", quote(p))
    });
    let logs = quote(&dir.join("logs").display().to_string());
    let taco_q = quote(&taco.display().to_string());
    let dir_q = quote(&dir.display().to_string());
    for job in &jobs {
        let header = format!(
            "#!/bin/bash\n\
             # Written by `taco slurm`: the {name} job of the pipeline of {output_q}.\n\
             #SBATCH --job-name=taco-{name}\n\
             {array}\
             #SBATCH --cpus-per-task={cpus}\n\
             #SBATCH --mem={mem}\n\
             #SBATCH --time={time}\n\
             {partition}\
             #SBATCH --output={logs}/{name}-{log}.out\n\
             set -euo pipefail\n\
             taco={taco_q}\n",
            name = job.name,
            array = if job.array {
                format!(
                    "# Rerun failed tasks: sbatch --array=17,42 {dir_q}/{}.sbatch\n\
                     #SBATCH --array=0-{}{throttle}\n",
                    job.name,
                    n - 1
                )
            } else {
                String::new()
            },
            mem = quote(&args.mem),
            time = quote(&args.time),
            log = if job.array { "%A_%a" } else { "%j" },
        );
        let body = if job.array {
            format!(
                "# Fixed here: SLURM_ARRAY_TASK_COUNT is the count of a (partial) resubmission.\n\
                 N={n}\n\
                 exec \"$taco\" {} --shard \"$SLURM_ARRAY_TASK_ID/$N\" --jobs {cpus}\n",
                job.command
            )
        } else if job.command.contains('\n') {
            format!("status=0\n{}\nexit $status\n", job.command)
        } else {
            format!("exec \"$taco\" {} --jobs {cpus}\n", job.command)
        };
        let path = dir.join(format!("{}.sbatch", job.name));
        write_atomic(&path, format!("{header}{body}").as_bytes())?;
        set_executable(&path)?;
    }
    let mut submit = String::from(
        "#!/bin/bash\n\
         # Written by `taco slurm`: submits the pipeline's jobs with their dependencies and\n\
         # prints `NAME job ID` for each. `--from NAME` starts at that job (after a fix).\n\
         set -euo pipefail\n\
         here=$(cd \"$(dirname \"$0\")\" && pwd)\n\
         from=\"\"\n\
         if [ \"${1:-}\" = --from ]; then from=\"$2\"; fi\n\
         declare -A id\n\
         started=\"\"\n",
    );
    for job in &jobs {
        let deps = match &job.after {
            Some((kind, names)) => {
                let ids: Vec<String> = names.iter().map(|n| format!("${{id[{n}]:-}}")).collect();
                format!("{kind}:{}", ids.join(":"))
            }
            None => String::new(),
        };
        submit.push_str(&format!(
            "if [ -z \"$from\" ] || [ \"$from\" = {name} ] || [ -n \"$started\" ]; then\n  \
               started=1\n  \
               deps=\"{deps}\"\n  \
               deps=$(echo \"$deps\" | sed -e 's/::*/:/g' -e 's/:$//' -e 's/^\\(after[a-z]*\\)$//')\n  \
               j=$(sbatch --parsable ${{deps:+--dependency=$deps}} \"$here/{name}.sbatch\")\n  \
               id[{name}]=${{j%%;*}}\n  \
               echo \"{name} job ${{id[{name}]}}\"\n\
             fi\n",
            name = job.name,
        ));
    }
    write_atomic(&dir.join("submit.sh"), submit.as_bytes())?;
    set_executable(&dir.join("submit.sh"))?;
    let names: Vec<&str> = jobs.iter().map(|j| j.name.as_str()).collect();
    say!(
        "wrote {} jobs to {} ({}; {n} shards each); submit with: bash {}/submit.sh",
        jobs.len(),
        dir.display(),
        names.join(", "),
        dir.display()
    );
    Ok(Outcome::Success)
}

fn set_executable(p: &Path) -> Result<()> {
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(p, std::fs::Permissions::from_mode(0o755))
        .with_context(|| format!("cannot make {} executable", p.display()))
}
