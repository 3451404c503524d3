//! Remeshing speed against MeshLab (pymeshlab), measured in the same run on the same
//! machine: wolf, centaur and horse (17 shapes), one thread.
//!
//! `cargo bench --bench remesh_speed` (needs `pip install pymeshlab scipy` for the anchor).

mod common;

use std::process::Command;
use std::time::Instant;

use taco::io::read_mesh;
use taco::remesh::{remesh, RemeshParams};

const ONLY: &str = "^(wolf|centaur|horse)[0-9]+$";

fn main() {
    let tosca = common::tosca_dir();
    let re = regex_lite::Regex::new(ONLY).unwrap();
    let mut files: Vec<_> = std::fs::read_dir(&tosca)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| taco::io::mesh_stem(p).is_some_and(|s| re.is_match(&s)))
        .collect();
    files.sort();
    println!(
        "remesh_speed: {} shapes ({ONLY}), paper preset, single thread",
        files.len()
    );

    // taco in-process: the two filters alone, as the anchor reports them.
    let params = RemeshParams::default();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let (mut ls3, mut qecd) = (0.0, 0.0);
    let t = Instant::now();
    pool.install(|| {
        for f in &files {
            let m = read_mesh(f).unwrap();
            let r = remesh(&m, &params).unwrap();
            ls3 += r.stats.ls3_seconds;
            qecd += r.stats.qecd_seconds;
        }
    });
    let taco_inproc = t.elapsed().as_secs_f64();

    // Whole jobs: read, remesh, nearest-neighbour maps, write (no pairs), one thread.
    let out = tempfile::tempdir().unwrap();
    let taco_job = common::run(
        Command::new(common::taco_bin())
            .args(["-q", "build"])
            .arg(&tosca)
            .arg("-o")
            .arg(out.path().join("taco"))
            .args(["--only", ONLY, "--pairs", "none", "--jobs", "1"]),
    );
    assert!(taco_job.success);
    println!("taco    filters {:.2} s (LS3 {ls3:.2} + QECD {qecd:.2}); in-process with I/O {taco_inproc:.2} s", ls3 + qecd);
    println!(
        "taco    job (remesh + maps + files, --jobs 1): {:.2} s, peak {:.0} MB",
        taco_job.seconds, taco_job.max_rss_mb
    );

    if !common::anchor_available() {
        println!("anchor  skipped: pymeshlab/scipy not importable (pip install pymeshlab scipy)");
        return;
    }
    let anchor = common::run(
        Command::new("python3")
            .arg(common::anchor())
            .arg(&tosca)
            .arg(out.path().join("meshlab"))
            .args(["--only", ONLY, "--no-pairs"])
            .env("OMP_NUM_THREADS", "1"),
    );
    assert!(anchor.success, "the anchor failed");
    let rows = common::anchor_rows(&anchor.stdout);
    let sum = |k: &str| {
        rows.iter()
            .map(|r| r[k].parse::<f64>().unwrap())
            .sum::<f64>()
    };
    let (a_ls3, a_qecd) = (sum("t_ls3"), sum("t_qecd"));
    println!(
        "meshlab filters {:.2} s (LS3 {a_ls3:.2} + QECD {a_qecd:.2}), {} shapes",
        a_ls3 + a_qecd,
        rows.len()
    );
    println!(
        "meshlab job (anchor --no-pairs): {:.2} s, peak {:.0} MB",
        anchor.seconds, anchor.max_rss_mb
    );
    println!(
        "ratio taco/meshlab: filters {:.3} (LS3 {:.3}, QECD {:.3}); whole job {:.3}; peak memory {:.3}",
        (ls3 + qecd) / (a_ls3 + a_qecd),
        ls3 / a_ls3,
        qecd / a_qecd,
        taco_job.seconds / anchor.seconds,
        taco_job.max_rss_mb / anchor.max_rss_mb
    );
}
