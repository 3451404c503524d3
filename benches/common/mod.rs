//! Shared by the benchmarks: data paths, and running a command with its wall time and
//! peak memory (from the kernel's rusage of that child).
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

pub fn shared() -> PathBuf {
    std::env::var_os("TACO_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared"))
}

pub fn tosca_dir() -> PathBuf {
    let d = shared().join("data/tosca");
    assert!(
        d.is_dir(),
        "{} is missing: the benchmarks need TOSCA",
        d.display()
    );
    d
}

pub fn anchor() -> PathBuf {
    shared().join("anchors/meshlab_taco.py")
}

pub fn taco_bin() -> PathBuf {
    // The benchmark binary lives in target/release/deps; taco in target/release.
    let exe = std::env::current_exe().unwrap();
    let bin = exe.parent().unwrap().parent().unwrap().join("taco");
    assert!(
        bin.exists(),
        "{} is missing: run `cargo build --release` first",
        bin.display()
    );
    bin
}

pub struct Measured {
    pub seconds: f64,
    pub max_rss_mb: f64,
    pub stdout: String,
    pub success: bool,
}

/// Runs `cmd` to completion; wall time and the child's peak resident set size.
// The child is reaped by `wait4`, which also returns its rusage.
#[allow(clippy::zombie_processes)]
pub fn run(cmd: &mut Command) -> Measured {
    let start = Instant::now();
    let child = cmd
        .stdout(std::process::Stdio::piped())
        .spawn()
        .expect("command starts");
    let pid = child.id() as libc::pid_t;
    let stdout = child.stdout.map(|mut s| {
        let mut buf = String::new();
        std::io::Read::read_to_string(&mut s, &mut buf).ok();
        buf
    });
    let mut status = 0;
    // SAFETY: plain FFI call; `usage` is a valid out-pointer for the whole call.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let r = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
    assert_eq!(r, pid, "wait4 failed");
    Measured {
        seconds: start.elapsed().as_secs_f64(),
        max_rss_mb: usage.ru_maxrss as f64 / 1024.0,
        stdout: stdout.unwrap_or_default(),
        success: libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0,
    }
}

/// Whether pymeshlab and scipy can be imported (the anchor's needs).
pub fn anchor_available() -> bool {
    Command::new("python3")
        .args(["-c", "import pymeshlab, scipy"])
        .output()
        .is_ok_and(|o| o.status.success())
}

/// The anchor's per-mesh CSV rows (after its header line), as maps column → value.
pub fn anchor_rows(stdout: &str) -> Vec<std::collections::BTreeMap<String, String>> {
    let mut lines = stdout.lines().filter(|l| !l.starts_with('#'));
    let Some(header) = lines.next() else {
        return Vec::new();
    };
    let cols: Vec<&str> = header.split(',').collect();
    lines
        .map(|l| {
            cols.iter()
                .map(|c| c.to_string())
                .zip(l.split(',').map(str::to_string))
                .collect()
        })
        .collect()
}
