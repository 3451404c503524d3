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
//! Then `report/` is deleted and `taco report` must write it again, byte for byte, from the
//! cache alone.

mod common;

use common::golden::{
    differing, digests, golden_path, read_golden, zero_match_seconds, GOLDEN, ONLY,
};
use common::{run_ok, taco, wolves_and_centaurs};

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
    // `taco report` writes the same report from the cache alone.
    std::fs::remove_dir_all(out.join("report")).unwrap();
    run_ok(taco().args(["-q", "report"]).arg(&out));
    let rewritten = digests(&out);
    let changed = differing(&actual, &rewritten);
    assert!(
        changed.is_empty(),
        "taco report wrote other bytes:\n{}",
        changed.join("\n")
    );
    let golden = golden_path();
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
    let differing = differing(&expected, &actual);
    assert!(
        differing.is_empty(),
        "{} of {} files differ from {GOLDEN}:\n{}",
        differing.len(),
        expected.len(),
        differing.join("\n")
    );
}
