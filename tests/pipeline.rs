//! The whole pipeline's bytes are pinned: `build`, `eval`, `match` (all four methods) and
//! `bench` on wolf + centaur give, file by file, the sha256 recorded in
//! `tests/golden/wolf_centaur.sha256`. Refactors and speed-ups must keep every byte; a change
//! that means to alter results rewrites the file with `TACO_BLESS=1` and says why in its
//! commit.
//!
//! What is compared: every file of the build folder, except what records time or the code's
//! own fingerprint — `manifest.json` without its `seconds` fields and `versions`, match
//! records without their cache `key` (it digests the source) and with `seconds` set to 0
//! before scoring (so Table 1's time column is fixed too), and `cache/` (keyed by source).

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use common::{run_ok, strip_fields, taco, tree, wolves_and_centaurs};
use serde_json::Value;

const GOLDEN: &str = "tests/golden/wolf_centaur.sha256";

/// The pairs matched: wolf's three and centaur0 → centaur1, both datasets.
const ONLY: &str = "^(wolf[0-9]|centaur[01])$";

fn sha256(bytes: &[u8]) -> String {
    taco::io::sha256_hex(bytes)
}

fn json(bytes: &[u8]) -> Value {
    serde_json::from_slice(bytes).expect("JSON")
}

/// Sets `value.seconds` of every match record to 0 (the key stays valid: it does not
/// cover the seconds).
fn zero_match_seconds(out: &Path) {
    for (rel, bytes) in tree(&out.join("matches")) {
        if rel.extension().is_some_and(|e| e == "json") {
            let mut v = json(&bytes);
            v["value"]["seconds"] = Value::from(0.0);
            let path = out.join("matches").join(rel);
            std::fs::write(path, serde_json::to_vec(&v).unwrap()).unwrap();
        }
    }
}

/// (relative path → sha256) of the compared files, normalised as the module says.
fn digests(out: &Path) -> BTreeMap<PathBuf, String> {
    let mut d = BTreeMap::new();
    for (rel, bytes) in tree(out) {
        if rel.starts_with("cache") {
            continue;
        }
        let bytes = if rel.starts_with("matches") && rel.extension().is_some_and(|e| e == "json") {
            let mut v = json(&bytes);
            strip_fields(&mut v, &["key"]);
            serde_json::to_vec(&v).unwrap()
        } else {
            bytes
        };
        d.insert(rel, sha256(&bytes));
    }
    let mut manifest = json(&std::fs::read(out.join("manifest.json")).unwrap());
    strip_fields(&mut manifest, &["seconds", "versions"]);
    d.insert(
        PathBuf::from("manifest.json"),
        sha256(&serde_json::to_vec(&manifest).unwrap()),
    );
    d
}

fn read_golden(path: &Path) -> BTreeMap<PathBuf, String> {
    std::fs::read_to_string(path)
        .unwrap_or_default()
        .lines()
        .filter_map(|l| l.split_once("  "))
        .map(|(sha, p)| (PathBuf::from(p), sha.to_string()))
        .collect()
}

#[test]
fn build_eval_match_and_bench_keep_their_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let Some(input) = wolves_and_centaurs(dir.path()) else {
        return;
    };
    let out = dir.path().join("out");
    run_ok(taco().args(["-q", "build"]).arg(&input).arg("-o").arg(&out));
    run_ok(
        taco()
            .args(["-q", "eval"])
            .arg(&out)
            .args(["--geodesic-samples", "300"]),
    );
    for method in ["fmaps", "zoomout", "scalable", "rematching"] {
        run_ok(taco().args(["-q", "match"]).arg(&out).args([
            "--method",
            method,
            "--only",
            ONLY,
            "--scalable-samples",
            "1000",
            "--lowres-samples",
            "1000",
        ]));
    }
    zero_match_seconds(&out);
    run_ok(
        taco()
            .args(["-q", "bench"])
            .arg(&out)
            .args(["--eval-sample", "500"]),
    );
    let actual = digests(&out);
    let golden = Path::new(env!("CARGO_MANIFEST_DIR")).join(GOLDEN);
    if std::env::var("TACO_BLESS").is_ok_and(|v| v == "1") {
        let text: String = actual
            .iter()
            .map(|(p, sha)| format!("{sha}  {}\n", p.display()))
            .collect();
        std::fs::create_dir_all(golden.parent().unwrap()).unwrap();
        std::fs::write(&golden, text).unwrap();
        eprintln!("blessed {} ({} files)", golden.display(), actual.len());
        return;
    }
    let expected = read_golden(&golden);
    assert!(
        !expected.is_empty(),
        "{} is missing: run with TACO_BLESS=1",
        golden.display()
    );
    let differing: Vec<String> = expected
        .keys()
        .chain(actual.keys())
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .filter(|p| expected.get(*p) != actual.get(*p))
        .map(|p| {
            let state = match (expected.contains_key(p), actual.contains_key(p)) {
                (true, false) => "missing",
                (false, true) => "new",
                _ => "differs",
            };
            format!("  {} ({state})", p.display())
        })
        .collect();
    assert!(
        differing.is_empty(),
        "{} of {} files differ from {GOLDEN}:\n{}",
        differing.len(),
        expected.len(),
        differing.join("\n")
    );
}
