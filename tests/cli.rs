//! The `taco` binary end to end.

mod common;

use common::{run_ok, taco};

#[test]
fn info_on_tosca_reports_topology() {
    let Some(dir) = common::tosca_dir() else {
        return;
    };
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.to_string_lossy().ends_with(".off.gz"))
        .collect();
    files.sort();
    assert_eq!(files.len(), 76, "the TOSCA folder holds 76 shapes");
    let out = run_ok(taco().arg("-q").arg("info").arg("--json").args(&files));
    let rows: Vec<serde_json::Value> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(rows.len(), 76);
    for r in rows {
        let name = r["name"].as_str().unwrap();
        let class = name.trim_end_matches(|c: char| c.is_ascii_digit());
        let loops = match class {
            "cat" | "dog" => 2,
            "david" | "michael" | "victoria" => 3,
            _ => 0,
        };
        assert_eq!(r["manifold"], true, "{name}");
        assert_eq!(r["components"], 1, "{name}");
        assert_eq!(r["genus"], 0, "{name}");
        assert_eq!(r["boundary_cycles"], loops, "{name}");
        assert!(r["vertices"].as_u64().unwrap() > 4000 && r["faces"].as_u64().unwrap() > 8000);
    }
    // A folder stands for its shapes.
    let out = run_ok(taco().arg("-q").arg("info").arg("--json").arg(&dir));
    assert_eq!(String::from_utf8(out.stdout).unwrap().lines().count(), 76);
}

#[test]
fn info_names_bad_files_and_fails() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.off");
    std::fs::write(&good, "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n").unwrap();
    let bad = dir.path().join("bad.off");
    std::fs::write(&bad, "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 5\n").unwrap();
    let out = taco()
        .args(["info", "--json"])
        .arg(&good)
        .arg(&bad)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains(&format!("{}:6:", bad.display())),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("\"name\":\"good\"") && stdout.contains("\"boundary_cycles\":1"),
        "{stdout}"
    );
}

#[test]
fn remesh_writes_the_result_and_reports_counts() {
    let Some(wolf) = common::shared_file("data/tosca/wolf0.off.gz") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out_path = dir.path().join("w.ply");
    let out = run_ok(taco().arg("remesh").arg(&wolf).arg("-o").arg(&out_path));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("LS3 V 18947") && stdout.contains("-> V 4344 F 8684"),
        "{stdout}"
    );
    let m = taco::io::read_mesh(&out_path).unwrap();
    assert_eq!((m.n_vertices(), m.n_faces()), (4344, 8684));
    // A bad parameter is an error naming it.
    let out = taco()
        .arg("remesh")
        .arg(&wolf)
        .args(["-o", "x.off", "--threshold", "abc"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("is not a threshold"));
}

#[test]
fn exit_codes_are_0_1_2() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in");
    common::write_finger_class(&input);
    let out = dir.path().join("out");
    assert_eq!(common::build(&input, &out, &[]).status.code(), Some(0));
    // 1: an input failed, the others are done.
    std::fs::write(input.join("finger9.off"), "OFF\n3 1 0\n0 0 0\n").unwrap();
    let r = common::build(&input, &out, &[]);
    assert_eq!(r.status.code(), Some(1));
    assert!(common::stderr(&r).contains("finger9.off:2: counts 3 vertices / 1 faces cannot fit"));
    std::fs::remove_file(input.join("finger9.off")).unwrap();
    // 2: fatal errors.
    let r = common::build(&dir.path().join("nowhere"), &out, &[]);
    assert_eq!(r.status.code(), Some(2));
    assert!(
        common::stderr(&r).contains("cannot list dataset folder"),
        "{}",
        common::stderr(&r)
    );
    let file = dir.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    let r = common::build(&input, &file.join("out"), &[]);
    assert_eq!(r.status.code(), Some(2));
    assert!(
        common::stderr(&r).contains("cannot create"),
        "{}",
        common::stderr(&r)
    );
    let r = taco().args(["eval"]).arg(&input).output().unwrap();
    assert_eq!(r.status.code(), Some(2));
    assert!(common::stderr(&r).contains("is not a taco build folder"));
    // 2: usage errors.
    let r = taco().args(["build", "--no-such-option"]).output().unwrap();
    assert_eq!(r.status.code(), Some(2));
    let help = run_ok(taco().args(["build", "--help"]));
    assert!(String::from_utf8_lossy(&help.stdout)
        .contains("Exit codes: 0 success; 1 some inputs failed"));
}

#[test]
fn bad_parameters_are_usage_errors_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in");
    common::write_finger_class(&input);
    let out = dir.path().join("out");
    for (args, message) in [
        (
            &["--iterations", "7"][..],
            "at most 6: each LS3 Loop iteration can multiply the face count by 4",
        ),
        (
            &["--iterations=-1"][..],
            "'-1' is not a number of iterations",
        ),
        (&["--quality", "1.5"][..], "1.5 is outside [0, 1]"),
        (&["--quality", "NaN"][..], "'NaN' is not a finite number"),
        (&["--boundary-weight=-2"][..], "-2 is negative"),
        (
            &["--planar-weight", "inf"][..],
            "'inf' is not a finite number",
        ),
        (&["--threshold", "nan%"][..], "'nan%' is not a threshold"),
        (&["--threshold=-1"][..], "'-1' is not a threshold"),
        (&["--target-fraction", "0"][..], "0 is not positive"),
        (&["--target-faces", "0"][..], "'0' is not a positive count"),
    ] {
        let r = common::build(&input, &out, args);
        assert_eq!(r.status.code(), Some(2), "{args:?}");
        let e = common::stderr(&r);
        assert!(e.contains(message), "{args:?}: {e}");
        assert!(!out.exists(), "{args:?}: work started");
    }
}

#[test]
fn quiet_is_silent_verbose_tells_each_stage_and_a_closed_stdout_is_fine() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in");
    common::write_finger_class(&input);
    let out = dir.path().join("out");
    let r = common::build(&input, &out, &[]); // -q
    assert!(r.status.success());
    assert_eq!(
        (r.stdout.len(), r.stderr.len()),
        (0, 0),
        "-q prints nothing"
    );
    let r = taco()
        .env("TACO_PROGRESS_SECONDS", "0")
        .arg("-q")
        .arg("eval")
        .arg(&out)
        .output()
        .unwrap();
    assert!(r.status.success());
    assert_eq!(
        (r.stdout.len(), r.stderr.len()),
        (0, 0),
        "-q prints nothing"
    );
    // Progress where stderr is not a terminal (a log): plain lines, here one per shape
    // (interval 0 s); none in a run shorter than the default minute.
    let shape_lines = |r: &std::process::Output| {
        common::stderr(r)
            .lines()
            .filter(|l| l.starts_with("shapes: "))
            .map(str::to_string)
            .collect::<Vec<_>>()
    };
    let r = run_ok(
        taco()
            .env("TACO_PROGRESS_SECONDS", "0")
            .arg("build")
            .arg(&input)
            .arg("-o")
            .arg(dir.path().join("logged")),
    );
    let lines = shape_lines(&r);
    assert_eq!(lines.len(), 5, "{lines:?}");
    assert!(lines[0].starts_with("shapes: 1/5 (20 %) in "), "{lines:?}");
    assert!(lines[0].contains(" left; last finger"), "{lines:?}");
    assert!(lines[4].starts_with("shapes: 5/5 (100 %) in "), "{lines:?}");
    let r = taco()
        .arg("-v")
        .arg("build")
        .arg(&input)
        .arg("-o")
        .arg(dir.path().join("v"))
        .output()
        .unwrap();
    assert!(shape_lines(&r).is_empty());
    let e = common::stderr(&r);
    for stage in [
        "finger2: read 3602 vertices",
        "finger2: LS3 Loop ->",
        "finger2: nearest-neighbour maps (",
        "finger2: written (",
    ] {
        assert!(e.contains(stage), "-v lacks '{stage}': {e}");
    }
    // stdout closed before taco writes anything (the strictest `| head -1`).
    let mut child = taco()
        .arg("build")
        .arg(&input)
        .arg("-o")
        .arg(&out)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let r = child.wait_with_output().unwrap();
    assert_eq!(r.status.code(), Some(0), "{}", common::stderr(&r));
    assert!(!common::stderr(&r).contains("panicked"));
    // And through a real pipe.
    let r = std::process::Command::new("bash")
        .arg("-c")
        .arg(format!(
            "set -o pipefail; '{}' build '{}' -o '{}' | head -1",
            env!("CARGO_BIN_EXE_taco"),
            input.display(),
            out.display()
        ))
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(0), "{}", common::stderr(&r));
    assert_eq!(
        String::from_utf8_lossy(&r.stdout).lines().count(),
        1,
        "head kept one line"
    );
}

/// An input entry named like a mesh that cannot be opened (here a dangling symbolic link)
/// is a failure naming it, in `info`, `build` and `eval`; the other shapes complete.
#[test]
fn dangling_links_are_failures_that_name_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let input = common::finger_input(dir.path());
    let gone = dir.path().join("gone.off.gz");
    std::os::unix::fs::symlink(&gone, input.join("horse1.off.gz")).unwrap();

    let info = taco().arg("-q").arg("info").arg(&input).output().unwrap();
    assert_eq!(info.status.code(), Some(1), "{}", common::stderr(&info));
    let err = common::stderr(&info);
    assert!(
        err.contains("horse1.off.gz") && err.contains("dangling symbolic link"),
        "{err}"
    );
    assert_eq!(
        String::from_utf8_lossy(&info.stdout).lines().count(),
        6,
        "header + 5 fingers"
    );

    let out = dir.path().join("out");
    let build = common::build(&input, &out, &[]);
    assert_eq!(build.status.code(), Some(1), "{}", common::stderr(&build));
    let err = common::stderr(&build);
    assert!(
        err.contains("horse1") && err.contains("dangling symbolic link"),
        "{err}"
    );
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["shapes"].as_array().unwrap().len(), 5);
    assert_eq!(manifest["failures"][0]["name"], "horse1");

    // An original that became a dangling link after the build: eval names it.
    let finger = input.join("finger2.off");
    std::fs::rename(&finger, dir.path().join("finger2.off")).unwrap();
    std::os::unix::fs::symlink(&gone, &finger).unwrap();
    let eval = taco()
        .args(["-q", "eval"])
        .arg(&out)
        .args(["--metrics", "distances"])
        .output()
        .unwrap();
    assert_eq!(eval.status.code(), Some(1), "{}", common::stderr(&eval));
    let err = common::stderr(&eval);
    assert!(err.contains("finger2.off: cannot read"), "{err}");
    let quality = std::fs::read_to_string(out.join("report/quality.csv")).unwrap();
    assert_eq!(quality.lines().count(), 5, "header + the 4 other fingers");
}

/// `taco bench --methods` with a method that has no maps is a usage error naming it and
/// the methods there are; a map that cannot be read or parsed is a failure naming its file.
#[test]
fn bench_names_unknown_methods_and_unreadable_maps() {
    let dir = tempfile::tempdir().unwrap();
    let input = common::finger_input(dir.path());
    let out = dir.path().join("out");
    assert!(common::build(&input, &out, &[]).status.success());
    let bench = |args: &[&str]| taco().arg("bench").arg(&out).args(args).output().unwrap();

    let typo = bench(&["--methods", "zoomuot"]);
    assert_eq!(typo.status.code(), Some(2));
    let err = common::stderr(&typo);
    assert!(
        err.contains("--methods zoomuot: no maps in") && err.contains("it holds: nothing"),
        "{err}"
    );

    let maps = out.join("matches/fmaps/tosca/finger0");
    std::fs::create_dir_all(maps.join("finger2.txt")).unwrap(); // a folder, not a file
    std::fs::write(maps.join("finger1.txt"), "0\n1\n").unwrap(); // too short
    let typo = bench(&["--methods", "fmaps,zoomuot"]);
    assert_eq!(typo.status.code(), Some(2));
    assert!(common::stderr(&typo).contains("it holds: fmaps"));
    let bad = bench(&["--methods", "fmaps", "--eval-sample", "50"]);
    assert_eq!(bad.status.code(), Some(1), "{}", common::stderr(&bad));
    let err = common::stderr(&bad);
    assert!(err.contains("finger0/finger1.txt:"), "{err}");
    assert!(err.contains("finger0/finger2.txt:"), "{err}");
}

/// `taco slurm` checks every stage's options before writing a script: what the scripts set
/// themselves (--shard, --merge, --jobs) and options the stage does not take are usage
/// errors naming them, and nothing is written.
#[test]
fn slurm_refuses_options_the_scripts_set_or_the_stage_does_not_take() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in");
    common::write_finger_class(&input);
    let out = dir.path().join("out");
    for (args, message) in [
        (
            &["--", "--jobs", "8"][..],
            "the build options after `--`: --jobs is set by the scripts; leave it out",
        ),
        (
            &["--", "-j8"][..],
            "the build options after `--`: -j is set by the scripts; leave it out",
        ),
        (
            &["--match-options", "--nn approx --shard 1/2"][..],
            "--shard is set by the scripts; leave it out",
        ),
        (
            &["--bench-options=--merge"][..],
            "--merge is set by the scripts; leave it out",
        ),
        (
            &["--eval-options", "--metrics nonsense"][..],
            "are not those of `taco eval`",
        ),
        (
            &["--match-options", "--nn 'approx"][..],
            "unbalanced quotes",
        ),
    ] {
        let r = taco()
            .arg("slurm")
            .arg(&input)
            .arg("-o")
            .arg(&out)
            .args(["--shards", "2"])
            .args(args)
            .output()
            .unwrap();
        assert_eq!(r.status.code(), Some(2), "{args:?}");
        let e = common::stderr(&r);
        assert!(e.contains(message), "{args:?}: {e}");
        assert!(!out.exists(), "{args:?}: scripts written");
    }
}

/// `taco --version` names the source fingerprint that a build's manifest records (and
/// that keys every cached result).
#[test]
fn version_names_the_source_fingerprint_of_the_manifest() {
    let dir = tempfile::tempdir().unwrap();
    let input = common::finger_input(dir.path());
    let out = dir.path().join("out");
    assert!(common::build(&input, &out, &["--only", "^finger[01]$"])
        .status
        .success());
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("manifest.json")).unwrap()).unwrap();
    let source = manifest["versions"]["source"].as_str().unwrap();
    assert_eq!(source.len(), 64, "{source}");
    let text = String::from_utf8(run_ok(taco().arg("--version")).stdout).unwrap();
    assert!(
        text.lines()
            .any(|l| l.starts_with(&format!("source {source} "))),
        "{text}"
    );
    // What else the fingerprint covers is recorded beside it: the eigensolver's
    // instruction set (native: the flags `-march=native` expanded to).
    let target = manifest["versions"]["cpp_target"].as_str().unwrap();
    assert!(
        text.lines()
            .any(|l| l == format!("eigensolver compiled for: {target}")),
        "{target}: {text}"
    );
    assert!(
        target == "portable" || target.starts_with("native -march="),
        "{target}"
    );
}

#[test]
fn geodesics_writes_the_fields_of_the_library_for_any_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let sphere = taco::synth::icosphere(3, 1.0);
    let mesh = dir.path().join("sphere.off");
    taco::io::write_mesh(&mesh, &sphere).unwrap();
    // 70 sources: two blocks (64 + 6).
    let sources: Vec<u32> = (0..70u32).map(|i| i * 9 % 642).collect();
    let list = sources
        .iter()
        .map(u32::to_string)
        .collect::<Vec<_>>()
        .join(",");
    let expected = taco::geodesics::HeatGeodesics::new(&sphere, 1.0)
        .unwrap()
        .distances(&sources)
        .unwrap();
    let mut bytes = Vec::new();
    for jobs in ["1", "2"] {
        let out = dir.path().join(format!("d{jobs}.npy"));
        run_ok(
            taco()
                .args(["-q", "geodesics", "--from", &list, "-j", jobs])
                .arg(&mesh)
                .arg("-o")
                .arg(&out),
        );
        let file = std::fs::read(&out).unwrap();
        let npy = npyz::NpyFile::new(&file[..]).unwrap();
        assert_eq!(npy.shape(), [70, 642]);
        assert_eq!(npy.into_vec::<f64>().unwrap(), expected);
        bytes.push(file);
    }
    assert_eq!(bytes[0], bytes[1]);
    // A source out of range is a usage error naming the mesh's vertex count; an unwritable
    // output is fatal; neither leaves a file.
    let out = taco()
        .args(["geodesics", "--from", "642"])
        .arg(&mesh)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(
        common::stderr(&out).contains("642 vertices"),
        "{}",
        common::stderr(&out)
    );
    std::fs::write(dir.path().join("file"), "").unwrap();
    let blocked = dir.path().join("file/d.npy");
    let out = taco()
        .args(["geodesics", "--from", "0"])
        .arg(&mesh)
        .arg("-o")
        .arg(&blocked)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", common::stderr(&out));
    assert!(
        common::stderr(&out).contains("writing ") && common::stderr(&out).contains("file/d.npy"),
        "{}",
        common::stderr(&out)
    );
}
