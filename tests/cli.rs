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
