//! `taco eval` on a real build: rows, topology, MeshLab's Hausdorff, figures, determinism.

mod common;

use common::{run_ok, taco};

#[test]
fn eval_of_the_wolf_build() {
    let Some(tosca) = common::tosca_dir() else {
        return;
    };
    let Some(csv) = common::shared_file("reference/meshlab-2025.7/tosca_meshlab.csv") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let b = taco()
        .arg("-q")
        .arg("build")
        .arg(&tosca)
        .arg("-o")
        .arg(&out)
        .args(["--only", "^wolf"])
        .output()
        .unwrap();
    assert!(b.status.success());
    run_ok(taco().arg("-q").arg("eval").arg(&out).args(["--jobs", "1"]));
    let report = out.join("report");
    let quality = std::fs::read_to_string(report.join("quality.csv")).unwrap();
    let mut rows = quality.lines();
    let cols: Vec<&str> = rows.next().unwrap().split(',').collect();
    for c in [
        "name",
        "class",
        "V",
        "F",
        "V_remesh",
        "F_remesh",
        "manifold",
        "components",
        "boundaries",
        "remesh_manifold",
        "remesh_components",
        "remesh_boundaries",
        "hausdorff",
        "chamfer",
        "hausdorff_rel_diag",
    ] {
        assert!(cols.contains(&c), "quality.csv lacks {c}");
    }
    let at = |row: &[&str], c: &str| row[cols.iter().position(|x| *x == c).unwrap()].to_string();
    let meshlab = std::fs::read_to_string(csv).unwrap();
    let rows: Vec<Vec<&str>> = rows.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 3);
    for r in &rows {
        assert_eq!(
            (
                at(r, "remesh_manifold").as_str(),
                at(r, "remesh_components").as_str(),
                at(r, "remesh_boundaries").as_str()
            ),
            ("true", "1", "0")
        );
        let name = at(r, "name");
        let ml: f64 = meshlab
            .lines()
            .find(|l| l.starts_with(&format!("{name},")))
            .unwrap()
            .rsplit(',')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        let ours: f64 = at(r, "hausdorff_rel_diag").parse().unwrap();
        // The CSV keeps 4 significant digits.
        assert!(
            (ours / ml - 1.0).abs() < 5e-4,
            "{name}: {ours} vs MeshLab {ml}"
        );
        let h: f64 = at(r, "hausdorff").parse().unwrap();
        let c: f64 = at(r, "chamfer").parse().unwrap();
        assert!(
            h > 0.0 && h < 0.05 && c > 0.0 && c < h * h,
            "{name}: {h} {c}"
        );
    }
    for f in ["hausdorff", "chamfer", "degrees", "shared_edges"] {
        let png = std::fs::read(report.join(format!("{f}.png"))).unwrap();
        assert!(png.starts_with(b"\x89PNG") && png.len() > 5000, "{f}.png");
        let svg = std::fs::read_to_string(report.join(format!("{f}.svg"))).unwrap();
        assert!(svg.contains("<svg") && svg.contains("wolf"), "{f}.svg");
    }
    let summary = std::fs::read_to_string(report.join("summary.md")).unwrap();
    assert!(
        summary.contains("every remesh is manifold")
            && summary.contains("![")
            && summary.contains("| wolf | 3 |")
    );
    // Same bytes with two threads.
    let snapshot = || -> Vec<Vec<u8>> {
        [
            "quality.csv",
            "classes.csv",
            "summary.md",
            "hausdorff.png",
            "degrees.svg",
        ]
        .iter()
        .map(|f| std::fs::read(report.join(f)).unwrap())
        .collect()
    };
    let first = snapshot();
    let e = taco()
        .arg("-q")
        .arg("eval")
        .arg(&out)
        .args(["--jobs", "2"])
        .output()
        .unwrap();
    assert!(e.status.success());
    let second = snapshot();
    assert!(first == second, "eval output depends on the thread count");
}
