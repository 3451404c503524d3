//! Sharded builds: `taco build --shard K/N` as concurrent processes, then `taco merge`,
//! give the bytes of a plain `taco build`; a failed or missing shard is named by the merge,
//! and rerunning just that shard completes the dataset.

mod common;

use std::path::Path;
use std::process::Child;

use common::{build_files as outputs, manifest_sans_timings, run_ok, taco, wolves_and_centaurs};

fn shard(input: &Path, out: &Path, k: usize, n: usize) -> Child {
    taco()
        .arg("-q")
        .arg("build")
        .arg(input)
        .arg("-o")
        .arg(out)
        .args(["--shard", &format!("{k}/{n}"), "--jobs", "1"])
        .spawn()
        .unwrap()
}

#[test]
fn concurrent_shards_merge_to_the_bytes_of_a_plain_build() {
    let dir = tempfile::tempdir().unwrap();
    let Some(input) = wolves_and_centaurs(dir.path()) else {
        return;
    };
    let plain = dir.path().join("plain");
    common::build(&input, &plain, &["--jobs", "2"]);
    let out = dir.path().join("sharded");
    let children: Vec<Child> = (0..4).map(|k| shard(&input, &out, k, 4)).collect();
    for mut c in children {
        assert!(c.wait().unwrap().success());
    }
    assert!(
        !out.join("manifest.json").exists(),
        "shards never write manifest.json"
    );
    for k in 0..4 {
        assert!(out
            .join(format!("manifest.d/shapes-{k}-of-4.json"))
            .is_file());
    }
    run_ok(taco().arg("-q").arg("merge").arg(&out));
    assert_eq!(
        outputs(&out),
        outputs(&plain),
        "merged files differ from the plain build's"
    );
    assert_eq!(manifest_sans_timings(&out), manifest_sans_timings(&plain));
    let first = std::fs::read(out.join("manifest.json")).unwrap();
    run_ok(taco().arg("-q").arg("merge").arg(&out));
    assert_eq!(
        std::fs::read(out.join("manifest.json")).unwrap(),
        first,
        "merging twice changed the manifest"
    );
}

#[test]
fn merge_names_the_missing_shapes_and_their_shard_and_a_rerun_completes() {
    let dir = tempfile::tempdir().unwrap();
    let Some(input) = wolves_and_centaurs(dir.path()) else {
        return;
    };
    // Sorted shapes: centaur0..5, wolf0..2; with N = 4, shard 1 owns centaur1, centaur5.
    let broken = input.join("centaur5.off.gz");
    let original = std::fs::read_link(&broken).unwrap();
    std::fs::remove_file(&broken).unwrap();
    std::fs::write(&broken, b"not a gzip stream").unwrap();
    let out = dir.path().join("sharded");
    for k in 0..4 {
        let status = shard(&input, &out, k, 4).wait().unwrap();
        assert_eq!(status.code(), Some(if k == 1 { 1 } else { 0 }), "shard {k}");
    }
    let merged = taco().arg("merge").arg(&out).output().unwrap();
    assert_eq!(merged.status.code(), Some(1));
    let err = common::stderr(&merged);
    assert!(err.contains("1 shape is missing"), "{err}");
    assert!(err.contains("centaur5: shard 1/4 (failed: "), "{err}");
    assert!(!out.join("manifest.json").exists());

    // Fix the file, rerun only shard 1: the dataset completes, as a plain build.
    std::fs::remove_file(&broken).unwrap();
    std::os::unix::fs::symlink(original, &broken).unwrap();
    assert!(shard(&input, &out, 1, 4).wait().unwrap().success());
    run_ok(taco().arg("-q").arg("merge").arg(&out));
    let plain = dir.path().join("plain");
    common::build(&input, &plain, &[]);
    assert_eq!(outputs(&out), outputs(&plain));
    assert_eq!(manifest_sans_timings(&out), manifest_sans_timings(&plain));

    // A shard count that does not match the parts' is refused by name.
    let bad = taco()
        .arg("build")
        .arg(&input)
        .arg("-o")
        .arg(&out)
        .args(["--shard", "4/4"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(common::stderr(&bad).contains("shard '4/4' is not K/N with 0 <= K < N"));
}
