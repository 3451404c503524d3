//! Peak memory of `taco build` is bounded by the largest class, not the dataset: TOSCA
//! twice over (every file copied under a second class name, `cat0` → `xcat0`) against
//! TOSCA once, both measured in this run (the kernel's peak RSS of each child).
//!
//! `cargo bench --bench build_memory`

mod common;

use std::process::Command;

fn build(input: &std::path::Path, out: &std::path::Path) -> common::Measured {
    let m = common::run(
        Command::new(common::taco_bin())
            .args(["-q", "build"])
            .arg(input)
            .arg("-o")
            .arg(out),
    );
    assert!(m.success, "taco build {} failed", input.display());
    m
}

fn main() {
    let tosca = common::tosca_dir();
    let dir = tempfile::tempdir().unwrap();
    let twice = dir.path().join("tosca2");
    std::fs::create_dir(&twice).unwrap();
    let mut files = 0;
    for e in std::fs::read_dir(&tosca).unwrap().flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if name.ends_with(".off.gz") {
            std::fs::copy(e.path(), twice.join(&name)).unwrap();
            std::fs::copy(e.path(), twice.join(format!("x{name}"))).unwrap();
            files += 1;
        }
    }
    println!("TOSCA: {files} shapes; TOSCA x2: {} shapes", 2 * files);
    for run in 1..=2 {
        let once = build(&tosca, &dir.path().join(format!("once{run}")));
        let double = build(&twice, &dir.path().join(format!("twice{run}")));
        println!(
            "run {run}: TOSCA x1 {:.1} s, peak {:.0} MB; TOSCA x2 {:.1} s, peak {:.0} MB; peak ratio x2/x1 {:.3} (bound 1.15)",
            once.seconds,
            once.max_rss_mb,
            double.seconds,
            double.max_rss_mb,
            double.max_rss_mb / once.max_rss_mb
        );
    }
}
