//! Sharded builds: `taco build --shard K/N` as concurrent processes, then `taco merge`,
//! give the bytes of a plain `taco build`; a failed or missing shard is named by the merge,
//! and rerunning just that shard completes the dataset. The same for the evaluation
//! (`taco eval --shard`, `--merge`), matching (`taco match --shard`) and scoring
//! (`taco bench --shard`, `--merge`).

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Output};

use common::{
    build_files as outputs, linked_tosca, manifest_sans_timings, run_ok, taco, tree,
    wolves_and_centaurs,
};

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
    common::build_ok(&input, &plain, &["--jobs", "2"]);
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
    common::build_ok(&input, &plain, &[]);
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

/// `taco -q STAGE OUT ARGS…`, spawned.
fn stage(stage: &str, out: &Path, args: &[&str]) -> Child {
    taco()
        .arg("-q")
        .arg(stage)
        .arg(out)
        .args(args)
        .args(["--jobs", "1"])
        .spawn()
        .unwrap()
}

fn wait_ok(children: Vec<Child>) {
    for mut c in children {
        assert!(c.wait().unwrap().success());
    }
}

/// A merge that must fail: its stderr.
fn merge_fails(stage: &str, out: &Path, args: &[&str]) -> String {
    let o: Output = taco()
        .arg(stage)
        .arg(out)
        .arg("--merge")
        .args(args)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", common::stderr(&o));
    common::stderr(&o)
}

fn report(out: &Path) -> std::collections::BTreeMap<PathBuf, Vec<u8>> {
    tree(&out.join("report"))
}

#[test]
fn sharded_eval_match_and_bench_merge_to_the_reports_of_plain_runs() {
    let dir = tempfile::tempdir().unwrap();
    let Some(input) = linked_tosca(dir.path(), &["wolf"]) else {
        return;
    };
    let (plain, out) = (dir.path().join("plain"), dir.path().join("sharded"));
    common::build_ok(&input, &plain, &[]);
    common::build_ok(&input, &out, &[]);
    let eval = ["--geodesic-samples", "200"];
    run_ok(taco().arg("-q").arg("eval").arg(&plain).args(eval));

    // Evaluation: the shape stage by shape, then the pair stage by ordered pair.
    let err = merge_fails("eval", &out, &eval);
    assert!(
        err.contains("wolf1: distances, eigenbases, geodesic distortion not computed"),
        "{err}"
    );
    wait_ok(
        (0..2)
            .map(|k| {
                stage(
                    "eval",
                    &out,
                    &[&eval[..], &["--shard", &format!("{k}/2")]].concat(),
                )
            })
            .collect(),
    );
    let err = merge_fails("eval", &out, &eval);
    assert!(err.contains("fmaps wolf2 wolf1: not computed"), "{err}");
    assert!(!err.contains("wolf1: distances"), "{err}");
    for k in [0, 2] {
        wait_ok(vec![stage(
            "eval",
            &out,
            &["--shard", &format!("{k}/3"), "--stage", "pairs"],
        )]);
    }
    // Ordered pairs 01 02 10 12 20 21: shard 1 of 3 owns wolf0 → wolf2 and wolf2 → wolf0.
    let err = merge_fails("eval", &out, &eval);
    assert!(
        err.contains("fmaps wolf0 wolf2: not computed: its shard 1/3 has not finished"),
        "{err}"
    );
    assert!(
        err.contains("fmaps wolf2 wolf0: not computed: its shard 1/3"),
        "{err}"
    );
    assert_eq!(err.matches("fmaps ").count(), 2, "{err}");
    wait_ok(vec![stage(
        "eval",
        &out,
        &["--shard", "1/3", "--stage", "pairs"],
    )]);
    run_ok(
        taco()
            .arg("-q")
            .arg("eval")
            .arg(&out)
            .arg("--merge")
            .args(eval),
    );
    assert_eq!(
        report(&out),
        report(&plain),
        "merged evaluation report differs"
    );

    // Matching by pair: the same maps.
    run_ok(
        taco()
            .args(["-q", "match"])
            .arg(&plain)
            .args(["--method", "fmaps"]),
    );
    // Pairs wolf0/wolf1, wolf0/wolf2, wolf1/wolf2: shard 1 of 2 owns wolf0/wolf2, in both
    // datasets; before it ran, the merge names it.
    let fmaps = ["--method", "fmaps"];
    wait_ok(vec![stage(
        "match",
        &out,
        &[&fmaps[..], &["--shard", "0/2"]].concat(),
    )]);
    let err = merge_fails("match", &out, &fmaps);
    for dataset in ["tosca", "taco"] {
        assert!(
            err.contains(&format!(
                "{dataset} wolf0/wolf2: not computed: its shard 1/2 has not finished"
            )),
            "{err}"
        );
    }
    assert_eq!(err.matches("failed: ").count(), 2, "{err}");
    wait_ok(vec![stage(
        "match",
        &out,
        &[&fmaps[..], &["--shard", "1/2"]].concat(),
    )]);
    run_ok(
        taco()
            .args(["-q", "match"])
            .arg(&out)
            .args(fmaps)
            .arg("--merge"),
    );
    let maps = |o: &Path| {
        let mut t = tree(&o.join("matches"));
        t.retain(|p, _| p.extension().is_some_and(|e| e == "txt"));
        t
    };
    assert_eq!(maps(&out).len(), 6);
    assert_eq!(maps(&out), maps(&plain), "sharded matching changed a map");
    // The records hold each run's own seconds: give both benches the same ones.
    for (rel, bytes) in tree(&plain.join("matches")) {
        std::fs::write(out.join("matches").join(rel), bytes).unwrap();
    }

    // Scoring by target: targets wolf1 (shard 0 of 2), wolf2 (shard 1).
    let bench = ["--eval-sample", "500"];
    run_ok(taco().args(["-q", "bench"]).arg(&plain).args(bench));
    wait_ok(vec![stage(
        "bench",
        &out,
        &[&bench[..], &["--shard", "1/2"]].concat(),
    )]);
    let err = merge_fails("bench", &out, &bench);
    assert!(
        err.contains(
            "taco wolf1: fmaps wolf0/wolf1 not scored: not computed: its shard 0/2 has not finished"
        ),
        "{err}"
    );
    assert!(!err.contains("wolf2:"), "{err}");
    wait_ok(vec![stage(
        "bench",
        &out,
        &[&bench[..], &["--shard", "0/2"]].concat(),
    )]);
    run_ok(
        taco()
            .args(["-q", "bench"])
            .arg(&out)
            .arg("--merge")
            .args(bench),
    );
    assert_eq!(report(&out), report(&plain), "merged bench report differs");
}
