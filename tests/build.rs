//! `taco build`: determinism across thread counts, crash safety and resume, bad inputs,
//! and agreement of the maps with an independent recomputation.

mod common;

use common::{build, read_map, run_ok, taco, tree};

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Stdio;
use std::time::{Duration, Instant};

use taco::io::read_mesh;
use taco::mesh::{dot, sub};

const ONLY: &[&str] = &["--only", "^(wolf|centaur)"];

#[test]
fn same_bytes_for_any_job_count_and_after_a_kill() {
    let Some(tosca) = common::tosca_dir() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let (one, two, killed) = (
        dir.path().join("one"),
        dir.path().join("two"),
        dir.path().join("killed"),
    );
    let a = build(&tosca, &one, &[ONLY, &["--jobs", "1"]].concat());
    assert!(a.status.success(), "{}", String::from_utf8_lossy(&a.stderr));
    let b = build(&tosca, &two, &[ONLY, &["--jobs", "2"]].concat());
    assert!(b.status.success());
    let clean = tree(&one);
    assert_eq!(clean.keys().filter(|p| p.starts_with("shapes")).count(), 9);
    assert_eq!(
        clean.keys().filter(|p| p.starts_with("pairs")).count(),
        6 * 5 + 3 * 2
    );
    assert!(clean == tree(&two), "--jobs 1 and --jobs 2 differ");
    // The manifests differ at most in timings.
    let strip = |p: &Path| {
        let mut m: serde_json::Value =
            serde_json::from_slice(&std::fs::read(p.join("manifest.json")).unwrap()).unwrap();
        m["seconds"] = 0.into();
        for s in m["shapes"].as_array_mut().unwrap() {
            s["stats"]["ls3_seconds"] = 0.into();
            s["stats"]["qecd_seconds"] = 0.into();
            s["maps_seconds"] = 0.into();
        }
        m
    };
    assert_eq!(strip(&one), strip(&two));

    // Kill runs mid-way (SIGKILL once the checkpoint lists at least k of the 9 shapes, each
    // run resuming the previous one): every file present is complete, and a rerun ends
    // with the clean bytes.
    let checkpointed = || -> usize {
        std::fs::read(killed.join("manifest.json")).map_or(0, |b| {
            let m: serde_json::Value = serde_json::from_slice(&b).unwrap();
            m["shapes"].as_array().unwrap().len()
        })
    };
    for k in [1usize, 4, 7] {
        let mut child = taco()
            .arg("-q")
            .arg("build")
            .arg(&tosca)
            .arg("-o")
            .arg(&killed)
            .args(ONLY)
            .args(["--jobs", "1"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let t = Instant::now();
        while checkpointed() < k && child.try_wait().unwrap().is_none() {
            assert!(t.elapsed() < Duration::from_secs(60), "no checkpoint");
            std::thread::sleep(Duration::from_millis(2));
        }
        child.kill().unwrap(); // SIGKILL
        let status = child.wait().unwrap();
        let done = checkpointed();
        assert!(
            status.code().is_none() && (k..9).contains(&done),
            "the kill must land mid-run: {status:?}, {done} of 9 shapes done (k = {k})"
        );
        for (p, bytes) in tree(&killed) {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            if name.starts_with(".taco-") {
                continue; // a temporary file, never read by anyone
            }
            assert_eq!(
                clean.get(&p),
                Some(&bytes),
                "{} is partial or wrong after a kill with {done} shapes done",
                p.display()
            );
        }
    }
    let r = build(&tosca, &killed, &[ONLY, &["--jobs", "1"]].concat());
    assert!(r.status.success());
    let resumed = tree(&killed);
    assert!(resumed.keys().all(|p| !p
        .file_name()
        .unwrap()
        .to_string_lossy()
        .starts_with(".taco-")));
    assert!(clean == resumed, "resumed build differs from a clean one");
    // A second rerun reuses every shape.
    let out = taco()
        .arg("build")
        .arg(&tosca)
        .arg("-o")
        .arg(&killed)
        .args(ONLY)
        .output()
        .unwrap();
    assert!(
        String::from_utf8_lossy(&out.stdout).contains("(0 built, 9 reused)"),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
}

#[test]
fn a_corrupt_file_fails_alone() {
    let Some(tosca) = common::tosca_dir() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in");
    std::fs::create_dir(&input).unwrap();
    for n in ["wolf0", "wolf1"] {
        std::fs::copy(
            tosca.join(format!("{n}.off.gz")),
            input.join(format!("{n}.off.gz")),
        )
        .unwrap();
    }
    std::fs::write(input.join("wolf2.off"), "OFF\n3 1 0\n0 0 0\n1 0 0\n").unwrap();
    let out = dir.path().join("out");
    let r = build(&input, &out, &[]);
    assert_eq!(r.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(
        stderr.contains("wolf2.off:4:") && stderr.contains("ends after 2 of 3 vertices"),
        "{stderr}"
    );
    assert!(out.join("shapes/wolf0.off").exists() && out.join("shapes/wolf1.off").exists());
    assert!(
        out.join("pairs/wolf0/wolf1.txt").exists() && out.join("pairs/wolf1/wolf0.txt").exists()
    );
    let m = taco::manifest::Manifest::read(&out).unwrap();
    assert_eq!(m.failures.len(), 1);
    assert_eq!(m.failures[0].name, "wolf2");
    assert_eq!(m.shapes.len(), 2);
}

#[test]
fn mismatched_class_is_reported_with_two_names() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in");
    taco::io::write_mesh(&input.join("ball1.off"), &taco::synth::icosphere(2, 1.0)).unwrap();
    taco::io::write_mesh(&input.join("ball2.off"), &taco::synth::icosphere(3, 1.0)).unwrap();
    let r = build(&input, &dir.path().join("out"), &[]);
    assert_eq!(r.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(
        stderr.contains("ball1") && stderr.contains("ball2") && stderr.contains("vertices"),
        "{stderr}"
    );
}

fn brute_nearest(data: &[[f64; 3]], q: [f64; 3]) -> (f64, Vec<u32>) {
    let d: Vec<f64> = data.iter().map(|p| dot(sub(*p, q), sub(*p, q))).collect();
    let best = d.iter().copied().fold(f64::INFINITY, f64::min);
    (
        best,
        d.iter()
            .enumerate()
            .filter(|(_, &x)| x == best)
            .map(|(i, _)| i as u32)
            .collect(),
    )
}

#[test]
fn maps_agree_with_an_independent_recomputation() {
    let Some(tosca) = common::tosca_dir() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    assert!(build(&tosca, &out, &["--only", "^wolf"]).status.success());
    let names = ["wolf0", "wolf1", "wolf2"];
    let mut maps = BTreeMap::new();
    for n in names {
        let orig = read_mesh(&tosca.join(format!("{n}.off.gz"))).unwrap();
        let remesh = read_mesh(&out.join(format!("shapes/{n}.off"))).unwrap();
        let to_orig = read_map(&out.join(format!("maps/{n}.to_orig.txt")));
        let from_orig = read_map(&out.join(format!("maps/{n}.from_orig.txt")));
        assert_eq!(
            (to_orig.len(), from_orig.len()),
            (remesh.n_vertices(), orig.n_vertices())
        );
        for (i, &j) in to_orig.iter().enumerate() {
            let (_, best) = brute_nearest(&orig.positions, remesh.positions[i]);
            assert!(
                best.contains(&j),
                "{n}: to_orig[{i}] = {j}, nearest {best:?}"
            );
        }
        for (i, &j) in from_orig.iter().enumerate().step_by(3) {
            let (_, best) = brute_nearest(&remesh.positions, orig.positions[i]);
            assert!(
                best.contains(&j),
                "{n}: from_orig[{i}] = {j}, nearest {best:?}"
            );
        }
        maps.insert(n, (to_orig, from_orig));
    }
    for a in names {
        for b in names.iter().filter(|b| **b != a) {
            let pi = read_map(&out.join(format!("pairs/{a}/{b}.txt")));
            let expect: Vec<u32> = maps[a].0.iter().map(|&v| maps[*b].1[v as usize]).collect();
            assert_eq!(pi, expect, "{a} -> {b}");
        }
    }
    let m = taco::manifest::Manifest::read(&out).unwrap();
    let wolf = &m.classes[0];
    let r = wolf.shared_edge_ratio.as_ref().unwrap();
    // MeshLab's own output gives 0.465 on wolf (../shared/docs/evaluation.md §2).
    assert!(
        (r.mean - 0.465).abs() < 0.01,
        "wolf shared-edge ratio {}",
        r.mean
    );
}

#[test]
fn demo_builds_the_synthetic_class() {
    let dir = tempfile::tempdir().unwrap();
    run_ok(taco().arg("-q").arg("demo").arg("-o").arg(dir.path()));
    let m = taco::manifest::Manifest::read(&dir.path().join("build")).unwrap();
    assert_eq!(m.shapes.len(), 5);
    assert_eq!(m.classes[0].pairs, 20);
    let r = m.classes[0].shared_edge_ratio.as_ref().unwrap();
    assert!(
        r.mean > 0.3 && r.mean < 0.95,
        "demo changes connectivity: {}",
        r.mean
    );
    for s in &m.shapes {
        assert_eq!(
            (s.remesh_vertices, s.remesh_faces),
            (s.vertices, s.faces),
            "{}",
            s.name
        );
    }
    // The whole pipeline: four methods × two datasets × 10 pairs scored, in Table 1.
    let report = dir.path().join("build/report");
    let csv = std::fs::read_to_string(report.join("matching.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 4 * 2 * 10, "{csv}");
    let table = std::fs::read_to_string(report.join("matching.md")).unwrap();
    for method in ["fmaps", "zoomout", "scalable", "rematching"] {
        assert!(
            table.contains(method),
            "{method} missing from Table 1:\n{table}"
        );
    }
    // The finger has no rotational symmetry, so no eigenvalue offset is near zero and D1
    // stays small (2.41; it was 9226 for a round tube); the floored variant is 1.57.
    let classes = std::fs::read_to_string(report.join("classes.csv")).unwrap();
    let mut rows = classes.lines().map(|l| l.split(',').collect::<Vec<_>>());
    let header = rows.next().unwrap();
    let row = rows.next().unwrap();
    let column = |name: &str| -> f64 {
        let i = header.iter().position(|h| *h == name).unwrap();
        row[i].parse().unwrap()
    };
    let (d1, floored) = (column("offsets_d1_mean"), column("offsets_d1_floored_mean"));
    assert!((2.0..3.0).contains(&d1), "demo D1 {d1}");
    assert!((1.2..2.0).contains(&floored), "demo D1 floored {floored}");
}

#[test]
fn a_sequence_in_mixed_formats_builds() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("seq");
    for (i, (_, mesh)) in taco::synth::finger_class().into_iter().take(3).enumerate() {
        let ext = ["ply", "obj", "off"][i];
        taco::io::write_mesh(&input.join(format!("walk-{:02}.{ext}", i + 1)), &mesh).unwrap();
    }
    let out = dir.path().join("out");
    let r = build(&input, &out, &[]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let m = taco::manifest::Manifest::read(&out).unwrap();
    assert_eq!(m.classes.len(), 1);
    assert_eq!(
        (m.classes[0].name.as_str(), m.classes[0].pairs),
        ("walk", 6)
    );
    assert!(out.join("pairs/walk-01/walk-03.txt").exists());
}

#[test]
fn demo_runs_on_a_given_folder() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("data");
    for (name, mesh) in taco::synth::finger_class().into_iter().skip(2) {
        taco::io::write_mesh(&input.join(format!("{name}.ply")), &mesh).unwrap();
    }
    let out = dir.path().join("out");
    run_ok(taco().arg("-q").arg("demo").arg(&input).arg("-o").arg(&out));
    assert!(
        !out.join("input").exists(),
        "no synthetic class is generated"
    );
    let m = taco::manifest::Manifest::read(&out.join("build")).unwrap();
    assert_eq!((m.shapes.len(), m.classes[0].pairs), (3, 6));
    assert!(out.join("build/report/summary.md").exists());
    // With two tracks (the main build cached): each built into OUT/NAME and scored by
    // every method that applies (point clouds: FMaps and ZoomOut), on its 3 pairs, beside
    // the main build in its tracks table.
    run_ok(
        taco()
            .arg("-q")
            .arg("demo")
            .arg(&input)
            .arg("-o")
            .arg(&out)
            .args(["--tracks", "strong", "pointcloud:density=0.4"]),
    );
    let csv = std::fs::read_to_string(out.join("build/report/tracks.csv")).unwrap();
    let rows: Vec<(&str, &str, &str)> = csv
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[0], f[1], f[2])
        })
        .collect();
    let mut expected = Vec::new();
    for method in ["fmaps", "zoomout", "scalable", "rematching"] {
        expected.push((method, "paper", "3"));
        expected.push((method, "strong", "3"));
        if !matches!(method, "scalable" | "rematching") {
            expected.push((method, "pointcloud", "3"));
        }
    }
    assert_eq!(rows, expected, "{csv}");
    let cloud = taco::manifest::Manifest::read(&out.join("pointcloud")).unwrap();
    assert_eq!(cloud.track, "pointcloud:density=0.4".parse().unwrap());
    // Refused before any work (exit 2): a track twice (it would share its folder), the
    // main build's track again, options a track overrides. A track none of whose shapes
    // can be made is that track's failure (exit 1): its ground-truth row says so.
    for (options, code, message) in [
        (
            &["--tracks", "noise:sigma=0.1", "noise:sigma=0.5"][..],
            2,
            "--tracks: noise is given twice",
        ),
        (
            &["--tracks", "paper"][..],
            2,
            "--tracks paper: the demo's main build is that track already",
        ),
        (
            &["--iterations", "2", "--tracks", "strong"][..],
            2,
            "--tracks strong: track strong sets LS3 Loop",
        ),
        (
            &["--tracks", "partial:keep=0.01"][..],
            1,
            "failed: track partial: no maps to score",
        ),
    ] {
        let o = taco()
            .arg("demo")
            .arg(&input)
            .arg("-o")
            .arg(&out)
            .args(options)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(code), "{options:?}");
        let stderr = common::stderr(&o);
        assert!(stderr.contains(message), "{stderr}");
    }
    let tracks = std::fs::read_to_string(out.join("build/report/tracks.md")).unwrap();
    assert!(tracks.contains("| partial | 0 | 3 | — |"), "{tracks}");
}
