//! `taco slurm` on a real single-node Slurm (Debian's slurm-wlm + munge, started here as in
//! `../shared/docs/scale-out.md`, stopped by PID): the scripts it writes for wolf + centaur
//! with N = 4 build the same bytes as a plain `taco build`; a task made to fail gives a
//! merge that exits non-zero naming the shape and its shard; resubmitting just that index
//! after fixing the file completes the dataset. Needs root (skipped otherwise, with a
//! message) and the Slurm binaries (installed by `.ci/test-deps`).

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use common::golden::{differing, digests, golden_path, read_golden, zero_match_seconds, ONLY};
use common::{run_ok, taco};

/// munged, slurmctld and slurmd of one test, stopped in reverse order when dropped.
struct Slurm {
    conf: PathBuf,
    daemons: Vec<Child>,
    /// Held while the daemons run.
    _one: std::sync::MutexGuard<'static, ()>,
}

impl Drop for Slurm {
    fn drop(&mut self) {
        for d in self.daemons.iter_mut().rev() {
            let _ = d.kill();
            let _ = d.wait();
        }
    }
}

fn wait_for(what: &str, timeout: Duration, mut ready: impl FnMut() -> bool) {
    let start = Instant::now();
    while !ready() {
        assert!(start.elapsed() < timeout, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// One Slurm at a time: the daemons of a test listen on fixed ports.
static ONE_SLURM: std::sync::Mutex<()> = std::sync::Mutex::new(());

impl Slurm {
    fn start(d: &Path) -> Slurm {
        for sub in ["munge", "state", "spool", "log"] {
            std::fs::create_dir_all(d.join(sub)).unwrap();
        }
        let key = d.join("munge/munge.key");
        run_ok(
            Command::new("mungekey")
                .arg("--create")
                .arg(format!("--keyfile={}", key.display())),
        );
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(d.join("munge"), std::fs::Permissions::from_mode(0o755)).unwrap();
        std::fs::set_permissions(&key, std::fs::Permissions::from_mode(0o400)).unwrap();
        let socket = d.join("munge/munge.socket.2");
        let spawn = |cmd: &mut Command| {
            cmd.stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
                .unwrap()
        };
        let one = ONE_SLURM.lock().unwrap_or_else(|e| e.into_inner());
        let mut slurm = Slurm {
            conf: d.join("slurm.conf"),
            daemons: Vec::new(),
            _one: one,
        };
        slurm.daemons.push(spawn(
            Command::new("munged")
                .args(["--foreground", "--force"])
                .arg(format!("--key-file={}", key.display()))
                .arg(format!("--socket={}", socket.display()))
                .arg(format!(
                    "--pid-file={}",
                    d.join("munge/munged.pid").display()
                ))
                .arg(format!(
                    "--seed-file={}",
                    d.join("munge/munged.seed").display()
                ))
                .arg(format!("--log-file={}", d.join("log/munged.log").display())),
        ));
        wait_for("munged", Duration::from_secs(10), || socket.exists());
        let p = |s: &str| d.join(s).display().to_string();
        let conf = format!(
            "ClusterName=taco-test\nSlurmctldHost=localhost(127.0.0.1)\nSlurmctldPort=16817\nSlurmdPort=16818\n\
             SlurmUser=root\nAuthType=auth/munge\nCredType=cred/munge\nAuthInfo=socket={socket}\n\
             StateSaveLocation={state}\nSlurmdSpoolDir={spool}\nSlurmctldPidFile={cpid}\nSlurmdPidFile={dpid}\n\
             SlurmctldLogFile={clog}\nSlurmdLogFile={dlog}\nProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\n\
             JobAcctGatherType=jobacct_gather/none\nAccountingStorageType=accounting_storage/none\n\
             JobCompType=jobcomp/filetxt\nJobCompLoc={comp}\nMailProg=/bin/true\nMpiDefault=none\n\
             SelectType=select/cons_tres\nSelectTypeParameters=CR_Core\nReturnToService=2\nMinJobAge=300\n\
             SchedulerParameters=batch_sched_delay=0\n\
             NodeName=localhost NodeAddr=127.0.0.1 CPUs=2 Sockets=1 CoresPerSocket=2 ThreadsPerCore=1 RealMemory=1000 State=UNKNOWN\n\
             PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP\n",
            socket = socket.display(),
            state = p("state"),
            spool = p("spool"),
            cpid = p("slurmctld.pid"),
            dpid = p("slurmd.pid"),
            clog = p("log/slurmctld.log"),
            dlog = p("log/slurmd.log"),
            comp = p("log/jobcomp.txt"),
        );
        std::fs::write(&slurm.conf, conf).unwrap();
        slurm.daemons.push(spawn(
            Command::new("slurmctld")
                .args(["-D", "-i", "-f"])
                .arg(&slurm.conf),
        ));
        slurm.daemons.push(spawn(
            Command::new("slurmd")
                .args(["-D", "-N", "localhost", "-f"])
                .arg(&slurm.conf),
        ));
        let conf = slurm.conf.clone();
        wait_for("an idle Slurm node", Duration::from_secs(30), || {
            Command::new("sinfo")
                .args(["-h", "-n", "localhost", "-o", "%T"])
                .env("SLURM_CONF", &conf)
                .output()
                .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "idle")
        });
        slurm
    }

    fn command(&self, program: &str) -> Command {
        let mut c = Command::new(program);
        c.env("SLURM_CONF", &self.conf);
        c
    }

    /// Waits until the jobs have left the queue.
    fn wait(&self, jobs: &[&str]) {
        self.wait_up_to(jobs, Duration::from_secs(120));
    }

    fn wait_up_to(&self, jobs: &[&str], timeout: Duration) {
        wait_for("the Slurm jobs", timeout, || {
            let o = self
                .command("squeue")
                .args(["-h", "-o", "%i", "-j", &jobs.join(",")])
                .output()
                .unwrap();
            String::from_utf8_lossy(&o.stdout).trim().is_empty()
        });
    }

    /// `sbatch --parsable ARGS…` → the job id.
    fn sbatch(&self, args: &[&Path]) -> String {
        let out = run_ok(self.command("sbatch").arg("--parsable").args(args));
        String::from_utf8(out.stdout)
            .unwrap()
            .trim()
            .split(';')
            .next()
            .unwrap()
            .to_string()
    }
}

/// The manifest without its timings and every other file of the build.
fn contents(
    out: &Path,
) -> (
    serde_json::Value,
    std::collections::BTreeMap<PathBuf, Vec<u8>>,
) {
    (common::manifest_sans_timings(out), common::build_files(out))
}

/// Whether the daemons can be started here; under `CI=true` they must be.
fn slurm_available() -> bool {
    // SAFETY: geteuid has no preconditions.
    if unsafe { libc::geteuid() } != 0 {
        assert!(
            !common::in_ci(),
            "CI runs as root: the Slurm test cannot be skipped there"
        );
        common::skipped("starting slurmctld, slurmd and munged needs root");
        return false;
    }
    let found = [
        "munged",
        "mungekey",
        "slurmctld",
        "slurmd",
        "sbatch",
        "squeue",
        "sinfo",
    ]
    .iter()
    .all(|b| {
        Command::new("sh")
            .arg("-c")
            .arg(format!("command -v {b}"))
            .output()
            .is_ok_and(|o| o.status.success())
    });
    if !found && common::in_ci() {
        panic!("Slurm is missing: .ci/test-deps installs slurm-wlm and munge");
    }
    if !found {
        common::skipped("slurm-wlm and munge are not installed (bash .ci/test-deps installs them)");
    }
    found
}

#[test]
fn slurm_array_builds_merges_and_recovers_a_failed_task() {
    if !slurm_available() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let Some(input) = common::wolves_and_centaurs(dir.path()) else {
        return;
    };
    let plain = dir.path().join("plain");
    common::build_ok(&input, &plain, &[]);
    let slurm = Slurm::start(&dir.path().join("slurm"));

    let scripts = |out: &Path| {
        run_ok(
            taco()
                .arg("-q")
                .arg("slurm")
                .arg(&input)
                .arg("-o")
                .arg(out)
                .args([
                    "--stages",
                    "build",
                    "--shards",
                    "4",
                    "--cpus-per-task",
                    "1",
                    "--mem",
                    "400M",
                    "--time",
                    "00:10:00",
                ])
                .arg("--taco")
                .arg(env!("CARGO_BIN_EXE_taco")),
        );
        out.join("slurm")
    };
    // The whole path: submit.sh, the array, the merge after it.
    let out = dir.path().join("out");
    let s = scripts(&out);
    let printed =
        String::from_utf8(run_ok(slurm.command("bash").arg(s.join("submit.sh"))).stdout).unwrap();
    let ids: Vec<&str> = printed
        .lines()
        .map(|l| l.rsplit(' ').next().unwrap())
        .collect();
    assert_eq!(ids.len(), 2, "submit.sh prints two job ids: {printed}");
    slurm.wait(&ids);
    assert_eq!(
        contents(&out),
        contents(&plain),
        "the Slurm build differs from a plain build"
    );

    // A task that fails: centaur5 (shard 1 of 4) unreadable.
    let broken = input.join("centaur5.off.gz");
    let original = std::fs::read_link(&broken).unwrap();
    std::fs::remove_file(&broken).unwrap();
    std::fs::write(&broken, b"not a gzip stream").unwrap();
    let out2 = dir.path().join("out2");
    let s2 = scripts(&out2);
    let printed =
        String::from_utf8(run_ok(slurm.command("bash").arg(s2.join("submit.sh"))).stdout).unwrap();
    let ids: Vec<&str> = printed
        .lines()
        .map(|l| l.rsplit(' ').next().unwrap())
        .collect();
    slurm.wait(&ids);
    let merge_log =
        std::fs::read_to_string(s2.join(format!("logs/build-merge-{}.out", ids[1]))).unwrap();
    assert!(
        merge_log.contains("centaur5: shard 1/4 (failed: "),
        "{merge_log}"
    );
    let comp = std::fs::read_to_string(dir.path().join("slurm/log/jobcomp.txt")).unwrap();
    let merge_line = comp
        .lines()
        .find(|l| l.contains(&format!("JobId={} ", ids[1])))
        .unwrap();
    assert!(
        merge_line.contains("JobState=FAILED"),
        "the merge job must fail: {merge_line}"
    );
    assert!(!out2.join("manifest.json").exists());

    // Fix the file, resubmit index 1 alone, then the merge: the dataset completes.
    std::fs::remove_file(&broken).unwrap();
    std::os::unix::fs::symlink(original, &broken).unwrap();
    let retry = slurm.sbatch(&[Path::new("--array=1"), &s2.join("build.sbatch")]);
    slurm.wait(&[&retry]);
    let merge = slurm.sbatch(&[&s2.join("build-merge.sbatch")]);
    slurm.wait(&[&merge]);
    assert_eq!(
        contents(&out2),
        contents(&plain),
        "the recovered build differs from a plain build"
    );
}

/// The job ids `submit.sh` printed (`NAME job ID` lines).
fn submitted(slurm: &Slurm, scripts: &Path) -> (Vec<String>, Vec<String>) {
    let printed =
        String::from_utf8(run_ok(slurm.command("bash").arg(scripts.join("submit.sh"))).stdout)
            .unwrap();
    printed
        .lines()
        .map(|l| {
            let (name, id) = l.split_once(" job ").expect("NAME job ID");
            (name.to_string(), id.to_string())
        })
        .unzip()
}

#[test]
fn slurm_runs_the_whole_pipeline_to_the_bytes_of_a_plain_run() {
    if !slurm_available() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let Some(input) = common::wolves_and_centaurs(dir.path()) else {
        return;
    };
    let slurm = Slurm::start(&dir.path().join("slurm"));
    let out = dir.path().join("out");
    // The settings of tests/pipeline.rs, whose plain run the golden digests record.
    run_ok(
        taco()
            .arg("-q")
            .arg("slurm")
            .arg(&input)
            .arg("-o")
            .arg(&out)
            .args(["--shards", "2", "--cpus-per-task", "1", "--mem", "400M"])
            .args(["--eval-options", "--geodesic-samples 300"])
            .arg("--match-options")
            .arg(format!(
                "--only '{ONLY}' --scalable-samples 1000 --lowres-samples 1000"
            ))
            .args(["--bench-options", "--eval-sample 500"])
            .arg("--taco")
            .arg(env!("CARGO_BIN_EXE_taco")),
    );
    let (names, ids) = submitted(&slurm, &out.join("slurm"));
    assert_eq!(
        names,
        [
            "build",
            "build-merge",
            "eval-shapes",
            "eval-pairs",
            "eval-merge",
            "match-fmaps",
            "match-zoomout",
            "match-scalable",
            "match-rematching",
            "match-merge",
            "bench",
            "bench-merge"
        ]
    );
    let ids: Vec<&str> = ids.iter().map(String::as_str).collect();
    slurm.wait_up_to(&ids, Duration::from_secs(900));
    let comp = std::fs::read_to_string(dir.path().join("slurm/log/jobcomp.txt")).unwrap();
    // 8 arrays of 2 tasks and 4 merges, every one completed.
    let jobs: Vec<&str> = comp.lines().collect();
    assert_eq!(jobs.len(), 20, "{comp}");
    assert!(
        jobs.iter().all(|l| l.contains("JobState=COMPLETED")),
        "{comp}"
    );
    // Timings aside (the records' seconds set to 0, Table 1 rewritten from the cached
    // scores), every file is the plain run's.
    zero_match_seconds(&out);
    run_ok(
        taco()
            .args(["-q", "bench"])
            .arg(&out)
            .args(["--merge", "--eval-sample", "500"])
            .args(["--methods", "fmaps,zoomout,scalable,rematching"]),
    );
    // Beside the plain run's files: the scripts and logs, and the build shards' parts.
    std::fs::remove_dir_all(out.join("slurm")).unwrap();
    std::fs::remove_dir_all(out.join("manifest.d")).unwrap();
    let diff = differing(&read_golden(&golden_path()), &digests(&out));
    assert!(
        diff.is_empty(),
        "the Slurm pipeline differs from the plain run:\n{}",
        diff.join("\n")
    );
}

/// `.ci/test-deps` installs Slurm and munge for this test only: none of their services is
/// left enabled at boot.
#[test]
fn test_packages_leave_no_service_enabled() {
    if !slurm_available() {
        return;
    }
    let Ok(o) = Command::new("systemctl")
        .args(["is-enabled", "munge", "slurmd", "slurmctld"])
        .output()
    else {
        assert!(
            !common::in_ci(),
            "systemctl is part of Debian 12: CI has it"
        );
        common::skipped("no systemctl here");
        return;
    };
    let states = String::from_utf8_lossy(&o.stdout).into_owned();
    let states: Vec<&str> = states.lines().collect();
    assert_eq!(states, ["disabled"; 3], "munge, slurmd, slurmctld");
}
