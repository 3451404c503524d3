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

#[test]
fn eval_is_bound_to_the_files_of_its_build() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("data/in");
    let class = common::write_finger_class(&input);
    let out = dir.path().join("runs/out");
    let r = common::build(&input, &out, &[]);
    assert!(r.status.success(), "{}", common::stderr(&r));
    let m = taco::manifest::Manifest::read(&out).unwrap();
    assert_eq!(
        m.input, "../../data/in",
        "stored relative to the build folder"
    );
    let eval = |extra: &[&str], out: &std::path::Path| {
        taco()
            .arg("-q")
            .arg("eval")
            .arg(out)
            .args(extra)
            .output()
            .unwrap()
    };
    assert!(eval(&[], &out).status.success());

    // An original scaled by 1.1 after the build is refused, by name; the others are evaluated.
    let mut big = class[2].1.clone();
    big.positions
        .iter_mut()
        .for_each(|p| *p = p.map(|x| 1.1 * x));
    let changed = input.join("finger2.off");
    let before = std::fs::read(&changed).unwrap();
    taco::io::write_mesh(&changed, &big).unwrap();
    let r = eval(&[], &out);
    assert_eq!(r.status.code(), Some(1));
    let e = common::stderr(&r);
    assert!(
        e.contains(&format!(
            "{}: the original changed since the build",
            out.join("../../data/in/finger2.off").display()
        )),
        "{e}"
    );
    let quality = std::fs::read_to_string(out.join("report/quality.csv")).unwrap();
    assert_eq!(quality.lines().count(), 1 + 4, "finger2 has no row");
    assert!(!quality.contains("finger2,"));
    std::fs::write(&changed, &before).unwrap();
    // A changed remesh, likewise.
    let remesh = out.join("shapes/finger1.off");
    let bytes = std::fs::read(&remesh).unwrap();
    std::fs::write(&remesh, [&bytes[..], b"\n"].concat()).unwrap();
    let e = common::stderr(&eval(&[], &out));
    assert!(
        e.contains("finger1.off: the remesh changed since the build"),
        "{e}"
    );
    std::fs::write(&remesh, &bytes).unwrap();

    // Moving input and build together keeps them bound (relative path).
    let moved = dir.path().join("elsewhere");
    std::fs::rename(dir.path().join("data"), dir.path().join("data2")).unwrap();
    std::fs::create_dir_all(moved.join("x")).unwrap();
    std::fs::rename(dir.path().join("data2"), moved.join("data")).unwrap();
    std::fs::rename(dir.path().join("runs"), moved.join("runs")).unwrap();
    let out = moved.join("runs/out");
    assert!(eval(&[], &out).status.success());
    // Moving the input alone: a fatal error that says what to do, then --input.
    std::fs::rename(moved.join("data/in"), moved.join("x/in")).unwrap();
    let r = eval(&[], &out);
    assert_eq!(r.status.code(), Some(2));
    assert!(common::stderr(&r).contains("give it with --input DIR"));
    let new_input = moved.join("x/in");
    let r = eval(&["--input", new_input.to_str().unwrap()], &out);
    assert!(r.status.success(), "{}", common::stderr(&r));
    assert_eq!(
        std::fs::read_to_string(out.join("report/quality.csv"))
            .unwrap()
            .lines()
            .count(),
        6
    );
}
