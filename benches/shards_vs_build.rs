//! The cost of sharding: full TOSCA built by one `taco build --jobs 2` against N = 2
//! concurrent `taco build --shard K/2 --jobs 1` processes plus `taco merge`, both measured
//! in this run, and the two results compared byte for byte (manifest timings aside).
//! Expect a wall-time ratio near 1.0. Builds alternate (plain, sharded, plain, sharded) so
//! that other load on the machine falls on both.
//!
//! `cargo bench --bench shards_vs_build`

mod common;
#[path = "../tests/common/mod.rs"]
mod tests_common;

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Instant;

fn plain(tosca: &Path, out: &Path) -> f64 {
    let t = Instant::now();
    let ok = Command::new(common::taco_bin())
        .args(["-q", "build"])
        .arg(tosca)
        .arg("-o")
        .arg(out)
        .args(["--jobs", "2"])
        .status()
        .unwrap()
        .success();
    assert!(ok, "taco build failed");
    t.elapsed().as_secs_f64()
}

fn sharded(tosca: &Path, out: &Path) -> f64 {
    let t = Instant::now();
    let children: Vec<_> = (0..2)
        .map(|k| {
            Command::new(common::taco_bin())
                .args(["-q", "build"])
                .arg(tosca)
                .arg("-o")
                .arg(out)
                .args(["--shard", &format!("{k}/2"), "--jobs", "1"])
                .stdout(Stdio::null())
                .spawn()
                .unwrap()
        })
        .collect();
    for mut c in children {
        assert!(c.wait().unwrap().success(), "a shard failed");
    }
    let ok = Command::new(common::taco_bin())
        .args(["-q", "merge"])
        .arg(out)
        .status()
        .unwrap()
        .success();
    assert!(ok, "taco merge failed");
    t.elapsed().as_secs_f64()
}

fn main() {
    let tosca = common::tosca_dir();
    let dir = tempfile::tempdir().unwrap();
    let (mut p, mut s) = (Vec::new(), Vec::new());
    for round in 0..2 {
        let (a, b) = (
            dir.path().join(format!("plain{round}")),
            dir.path().join(format!("sharded{round}")),
        );
        p.push(plain(&tosca, &a));
        s.push(sharded(&tosca, &b));
        let (ca, cb) = (tests_common::build_files(&a), tests_common::build_files(&b));
        assert_eq!(ca.len(), cb.len(), "file counts differ");
        let mut differing: Vec<String> = ca
            .iter()
            .zip(&cb)
            .filter(|(x, y)| x != y)
            .map(|(x, _)| x.0.display().to_string())
            .collect();
        if tests_common::manifest_sans_timings(&a) != tests_common::manifest_sans_timings(&b) {
            differing.push("manifest.json (timings aside)".into());
        }
        println!(
            "round {round}: plain --jobs 2 {:.1} s, 2 shards + merge {:.1} s; {} files + manifest, {} differ{}",
            p[round],
            s[round],
            ca.len(),
            differing.len(),
            if differing.is_empty() { String::new() } else { format!(": {differing:?}") }
        );
        std::fs::remove_dir_all(&a).unwrap();
        std::fs::remove_dir_all(&b).unwrap();
    }
    let best = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
    println!(
        "full TOSCA: sharded / plain wall time (best of 2 each) = {:.2} ({:.1} s vs {:.1} s)",
        best(&s) / best(&p),
        best(&s),
        best(&p)
    );
}
