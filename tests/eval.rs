//! `taco eval` on a real build: rows, topology, MeshLab's Hausdorff, figures, determinism.

mod common;

use common::{run_ok, taco};

use std::collections::BTreeMap;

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
    // One class: its bar stands in the middle of the plot, 1 % of the picture or more.
    for f in ["hausdorff", "chamfer", "shared_edges"] {
        let (share, x) = common::single_bar(&report.join(format!("{f}.png")));
        assert!(
            share > 0.01 && (0.4..0.65).contains(&x),
            "{f}.png: bar covers {share}, at {x}"
        );
    }
    let (blue, orange) = common::series_shares(&report.join("degrees.png"));
    assert!(
        blue > 0.005 && orange > 0.005,
        "degrees.png: {blue} {orange}"
    );
    for f in ["hausdorff", "chamfer", "degrees", "shared_edges"] {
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

fn csv_rows(path: &std::path::Path) -> Vec<BTreeMap<String, String>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    lines
        .map(|l| {
            header
                .iter()
                .cloned()
                .zip(l.split(',').map(String::from))
                .collect()
        })
        .collect()
}

/// Rounds to 6 significant digits, as the reference CSVs print.
fn g6(x: f64) -> f64 {
    format!("{x:.5e}").parse().unwrap()
}

#[test]
fn spectral_and_fmaps_stages_match_scipy_and_are_cached() {
    let (Some(tosca), Some(lumped), Some(consistent), Some(fmap_csv)) = (
        common::tosca_dir(),
        common::reference_eigenvalues("eigenvalues_lumped.csv"),
        common::reference_eigenvalues("eigenvalues_consistent.csv"),
        common::shared_file("reference/spectral/fmap_pairs.csv"),
    ) else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let r = common::build(&tosca, &out, &["--only", "^(wolf|centaur)"]);
    assert!(r.status.success());
    let eval = |extra: &[&str]| {
        run_ok(taco().arg("-q").arg("eval").arg(&out).args(extra));
    };
    let report = out.join("report");
    // Distances only: no eigenbasis is computed, the spectral columns are empty.
    eval(&["--metrics", "distances"]);
    assert!(!out.join("cache/eigen").exists());
    let rows = csv_rows(&report.join("quality.csv"));
    assert_eq!(rows.len(), 9);
    assert!(rows
        .iter()
        .all(|r| r["offsets_d1"].is_empty() && !r["hausdorff"].is_empty()));

    // The spectral stages: offsets equal those of scipy's eigenvalues, fmaps scipy's values.
    let spectral = ["--metrics", "distances,spectral,fmaps"];
    eval(&spectral);
    let check_offsets = |reference: &BTreeMap<(String, String), Vec<f64>>, mass: &str| {
        for r in csv_rows(&report.join("quality.csv")) {
            let n = &r["name"];
            let d = taco::spectral::offset_differences(
                &reference[&(n.clone(), "orig".into())],
                &reference[&(n.clone(), "remesh".into())],
            );
            for (col, want) in [
                ("offsets_d1", d.d1),
                ("offsets_d2", d.d2),
                ("offsets_d3", d.d3),
                ("offsets_d4", d.d4),
            ] {
                let got: f64 = r[col].parse().unwrap();
                assert!(
                    (got / want - 1.0).abs() < 1e-6,
                    "{mass} {n} {col}: {got} vs scipy's {want}"
                );
            }
        }
    };
    check_offsets(&lumped, "lumped");
    let classes = csv_rows(&report.join("classes.csv"));
    let wolf: f64 = classes[1]["offsets_d1_mean"].parse().unwrap();
    assert_eq!(g6(wolf), 0.602136, "wolf's D1, the paper's largest");
    let reference_fmaps: BTreeMap<(String, String, String, String), (f64, f64)> =
        csv_rows(&fmap_csv)
            .into_iter()
            .map(|r| {
                (
                    (
                        r["M1"].clone(),
                        r["M2"].clone(),
                        r["gt"].clone(),
                        r["k"].clone(),
                    ),
                    (r["comm_F"].parse().unwrap(), r["orth_F"].parse().unwrap()),
                )
            })
            .collect();
    let fmaps = csv_rows(&report.join("fmaps.csv"));
    assert_eq!(fmaps.len(), (6 * 5 + 3 * 2) * 2 * 3);
    for r in &fmaps {
        let want = reference_fmaps[&(
            r["m1"].clone(),
            r["m2"].clone(),
            r["dataset"].clone(),
            r["k"].clone(),
        )];
        let got: (f64, f64) = (r["comm"].parse().unwrap(), r["orth"].parse().unwrap());
        assert_eq!((g6(got.0), g6(got.1)), want, "{r:?}");
    }
    let (share, x) = common::single_bar(&report.join("offsets.png"));
    assert!(
        share > 0.01 && (0.4..0.65).contains(&x),
        "offsets.png: {share} at {x}"
    );
    // Both datasets' histograms are drawn.
    for f in ["fmaps_comm", "fmaps_orth"] {
        let (tosca, taco) = common::series_shares(&report.join(format!("{f}.png")));
        assert!(tosca > 0.005 && taco > 0.005, "{f}.png: {tosca} {taco}");
    }
    let summary = std::fs::read_to_string(report.join("summary.md")).unwrap();
    assert!(summary.contains("| wolf | 3 | 0.602 [") && summary.contains("![Fig. 7"));

    // A rerun recomputes nothing and gives the same bytes; a lost eigenbasis is redone alone.
    let snapshot = |dir: &std::path::Path| common::tree(dir);
    let (cache, before) = (out.join("cache"), snapshot(&report));
    let cached = snapshot(&cache);
    let lost = std::path::Path::new("eigen/wolf1.remesh.npz");
    std::fs::remove_file(cache.join(lost)).unwrap();
    let stamp = |p: &std::path::Path| {
        std::fs::metadata(cache.join(p))
            .unwrap()
            .modified()
            .unwrap()
    };
    let untouched = std::path::Path::new("eigen/centaur2.orig.npz");
    let t0 = stamp(untouched);
    eval(&spectral);
    assert!(
        snapshot(&report) == before,
        "same report after a resumed evaluation"
    );
    // Everything but the solver timings in the eigenbasis records is identical.
    let strip = |t: BTreeMap<std::path::PathBuf, Vec<u8>>| -> Vec<(std::path::PathBuf, Vec<u8>)> {
        t.into_iter()
            .map(|(p, b)| {
                if p.extension().is_some_and(|e| e == "json") && p.starts_with("eigen") {
                    let mut v: serde_json::Value = serde_json::from_slice(&b).unwrap();
                    v["value"]["checks"]["seconds"] = 0.into();
                    (p, serde_json::to_vec(&v).unwrap())
                } else {
                    (p, b)
                }
            })
            .collect()
    };
    assert!(
        strip(snapshot(&cache)) == strip(cached),
        "the lost eigenbasis is recomputed bit for bit"
    );
    assert_eq!(stamp(untouched), t0, "the others are reused");

    // The consistent mass: its own cache entries, scipy's consistent eigenvalues.
    eval(&["--mass", "consistent", "--metrics", "spectral"]);
    check_offsets(&consistent, "consistent");
    assert!(std::fs::read_to_string(report.join("summary.md"))
        .unwrap()
        .contains("consistent (linear FEM) mass"));
}

#[test]
fn geodesic_distortion_of_wolf_matches_the_reference() {
    let (Some(tosca), Some(csv)) = (
        common::tosca_dir(),
        common::shared_file("reference/geodesics/distortion.csv"),
    ) else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    assert!(common::build(&tosca, &out, &["--only", "^wolf"])
        .status
        .success());
    run_ok(
        taco()
            .args(["-q", "eval", "--metrics", "geodesic"])
            .arg(&out),
    );
    let reference: BTreeMap<String, BTreeMap<String, String>> = csv_rows(&csv)
        .into_iter()
        .map(|r| (r["name"].clone(), r))
        .collect();
    let rows = csv_rows(&out.join("report/quality.csv"));
    assert_eq!(rows.len(), 3);
    for r in rows {
        let want = &reference[&r["name"]];
        let num = |m: &BTreeMap<String, String>, c: &str| -> f64 { m[c].parse().unwrap() };
        // distortion.csv keeps 4 significant digits, the diameter 6 decimals.
        assert_eq!(
            format!("{:.6}", num(&r, "geodesic_distortion")),
            want["distortion"],
            "{}",
            r["name"]
        );
        let (d, wd) = (num(&r, "geodesic_diameter"), num(want, "diameter"));
        assert!((d / wd - 1.0).abs() < 1e-6, "{}: δ {d} vs {wd}", r["name"]);
        assert_eq!(r["geodesic_unique_images"], want["unique_images"]);
        assert!(r["hausdorff"].is_empty(), "distances not selected");
    }
    let (share, x) = common::single_bar(&out.join("report/geodesic.png"));
    assert!(
        share > 0.01 && (0.4..0.65).contains(&x),
        "geodesic.png: {share} at {x}"
    );
    let (shapes, none) = common::series_shares(&out.join("report/geodesic_hist.png"));
    assert!(
        shapes > 0.005 && none == 0.0,
        "geodesic_hist.png: {shapes} {none}"
    );
    // Three shapes: a count axis with whole ticks only, each once.
    let ticks = common::svg_y_tick_labels(&out.join("report/geodesic_hist.svg"));
    let counts: Vec<u32> = ticks
        .iter()
        .map(|t| {
            t.parse()
                .unwrap_or_else(|_| panic!("tick {t:?} of {ticks:?}"))
        })
        .collect();
    assert!(
        counts.len() >= 2 && counts.windows(2).all(|w| w[0] != w[1]),
        "geodesic_hist.svg ticks {ticks:?}"
    );
    let summary = std::fs::read_to_string(out.join("report/summary.md")).unwrap();
    assert!(
        summary
            .contains("3 of 3 shapes are below the paper's 2.2 %; the largest is wolf1 (0.414 %)"),
        "{summary}"
    );
    // A result gone from the cache: `taco report` leaves it out and names it, exit 0.
    std::fs::remove_file(out.join("cache/geodesic/wolf2.json")).unwrap();
    let o = taco().arg("report").arg(&out).output().unwrap();
    let err = common::stderr(&o);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(
        err.contains("no geodesic distortion in the cache for 1 shape (wolf2)")
            && err.contains("--metrics geodesic"),
        "{err}"
    );
    let rows = csv_rows(&out.join("report/quality.csv"));
    let names: Vec<&str> = rows.iter().map(|r| r["name"].as_str()).collect();
    assert_eq!(names, ["wolf0", "wolf1"], "wolf2 had nothing else to show");
}
