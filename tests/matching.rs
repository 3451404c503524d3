//! `taco match` and `taco bench`: the scores of known maps, agreement with the pyFM
//! reference on wolf, resumption and determinism.

mod common;

use std::collections::BTreeMap;
use std::path::Path;

use common::{build, run_ok, taco};
use taco::io::write_mesh;
use taco::Mesh;

/// An n×n flat grid of side 1 (vertex (i, j) = i + n·j).
fn grid(n: u32) -> Mesh {
    let h = 1.0 / (n - 1) as f64;
    let positions = (0..n * n)
        .map(|v| [(v % n) as f64 * h, (v / n) as f64 * h, 0.0])
        .collect();
    let mut triangles = Vec::new();
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            let v = i + n * j;
            triangles.push([v, v + 1, v + n + 1]);
            triangles.push([v, v + n + 1, v + n]);
        }
    }
    Mesh {
        positions,
        triangles,
        normals: None,
    }
}

fn write_map(path: &Path, map: &[u32]) {
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(path, taco::maps::to_text(map)).unwrap();
}

/// `matching.csv` as (method, dataset, source, target) → column → value.
fn rows(out: &Path) -> BTreeMap<(String, String, String, String), BTreeMap<String, String>> {
    let text = std::fs::read_to_string(out.join("report/matching.csv")).unwrap();
    let mut lines = text.lines();
    let cols: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    lines
        .map(|l| {
            let row: BTreeMap<String, String> = cols
                .iter()
                .cloned()
                .zip(l.split(',').map(String::from))
                .collect();
            let k = (
                row["method"].clone(),
                row["dataset"].clone(),
                row["source"].clone(),
                row["target"].clone(),
            );
            (k, row)
        })
        .collect()
}

fn num(row: &BTreeMap<String, String>, c: &str) -> f64 {
    row[c]
        .parse()
        .unwrap_or_else(|_| panic!("{c} = {}", row[c]))
}

/// The ground truth scores AGE 0 and the maximal AUC on both datasets; a map shifted by a
/// known distance on a flat grid scores that distance over the diagonal.
#[test]
fn known_maps_score_what_they_should() {
    let dir = tempfile::tempdir().unwrap();
    let (input, out) = (dir.path().join("in"), dir.path().join("out"));
    std::fs::create_dir_all(&input).unwrap();
    let n = 33u32;
    for name in ["grid0", "grid1"] {
        write_mesh(&input.join(format!("{name}.off")), &grid(n)).unwrap();
    }
    assert!(build(&input, &out, &[]).status.success());
    let ext = dir.path().join("ext");
    let identity: Vec<u32> = (0..n * n).collect();
    write_map(&ext.join("truth/tosca/grid0/grid1.txt"), &identity);
    let pairs = std::fs::read(out.join("pairs/grid0/grid1.txt")).unwrap();
    std::fs::create_dir_all(ext.join("truth/taco/grid0")).unwrap();
    std::fs::write(ext.join("truth/taco/grid0/grid1.txt"), pairs).unwrap();
    // MIXED (original grid0 → remesh of grid1): π_BB̂, the remesh vertex nearest to each.
    let from_orig = std::fs::read(out.join("maps/grid1.from_orig.txt")).unwrap();
    std::fs::create_dir_all(ext.join("truth/mixed/grid0")).unwrap();
    std::fs::write(ext.join("truth/mixed/grid0/grid1.txt"), from_orig).unwrap();
    // Every vertex moved s columns to the right (clamped at the border): long enough for
    // the heat method (it underestimates distances of a few edges by ~10%).
    let s = 12;
    let shifted: Vec<u32> = identity
        .iter()
        .map(|&v| (v % n + s).min(n - 1) + n * (v / n))
        .collect();
    let h = 1.0 / (n - 1) as f64;
    let expected: f64 = identity
        .iter()
        .zip(&shifted)
        .map(|(&a, &b)| (b % n - a % n) as f64 * h)
        .sum::<f64>()
        / (n * n) as f64;
    write_map(&ext.join("shift/tosca/grid0/grid1.txt"), &shifted);
    run_ok(
        taco()
            .args(["-q", "bench"])
            .arg(&out)
            .args(["--eval-sample", "0"])
            .arg(format!("--external=truth={}", ext.join("truth").display()))
            .arg(format!("--external=shift={}", ext.join("shift").display())),
    );
    let r = rows(&out);
    assert_eq!(r.len(), 4, "{:?}", r.keys());
    for d in ["tosca", "taco", "mixed"] {
        let t = &r[&("truth".into(), d.into(), "grid0".into(), "grid1".into())];
        assert_eq!(num(t, "age"), 0.0, "{d}");
        assert_eq!(num(t, "acc0"), 100.0, "{d}");
        assert!((num(t, "auc") - 50.1).abs() < 1e-9, "{d}: {}", t["auc"]);
        assert!((num(t, "auc_trapz") - 50.0).abs() < 1e-9, "{d}");
        assert_eq!(t["n_evaluated"], t["n_source"]);
    }
    let sh = &r[&(
        "shift".into(),
        "tosca".into(),
        "grid0".into(),
        "grid1".into(),
    )];
    let diam = num(sh, "diam");
    // The heat method overestimates long distances near the border by ~2%.
    assert!(
        (diam / 2f64.sqrt() - 1.0).abs() < 0.03,
        "diameter {diam} vs √2"
    );
    let age = num(sh, "age") * diam;
    // The heat method (t = h²) runs ~4% short on this grid.
    assert!(
        (age / expected - 1.0).abs() < 0.05,
        "mean error {age} vs the shift's {expected}"
    );
    // Shifted vertices all have the same error: the curve jumps there.
    assert!(num(sh, "acc0") > 0.0 && num(sh, "acc0") < 100.0 * (s as f64 + 1.0) / n as f64 + 1e-9);
    let md = std::fs::read_to_string(out.join("report/summary.md")).unwrap();
    assert!(
        md.contains("| truth | 0.00 / 50.10 | 0.00 / 50.10 | — | 0/1 | 1 | 0.00 / 50.10 | — |"),
        "{md}"
    );
    assert!(out.join("report/matching_curves.png").is_file());
}

/// Table 1's AUC against its AGE. An error e ≤ 0.5 counts at the thresholds i/1000 ≥ e,
/// 501 − k(e) of them (k(e) = ⌈1000 e⌉), so AUC = 50.1 − 0.1·mean k(e) exactly; with the
/// fractional parts of 1000 e spread evenly, mean k(e) ≈ 1000·AGE + ½·(1 − acc(0)/100), the
/// rectangle rule AUC ≈ 100·(0.5 − AGE) + 0.05·(1 + acc(0)/100). Checked on taco's scores;
/// every cell of the paper's Table 1 lies in the band [0.05, 0.10] above 100·(0.5 − AGE)
/// that this allows (to its rounding, ±0.01), so the paper's AUC is this one.
#[test]
fn table_1_auc_is_the_rectangle_sum_of_its_age() {
    // Exact: k = 0, 0, 13, 201, 500.
    let s = taco::bench::score::scores(&[0.0, 0.0, 0.0125, 0.2004, 0.4999]);
    assert!(
        (s.auc - (50.1 - 0.1 * 714.0 / 5.0)).abs() < 1e-9,
        "{}",
        s.auc
    );
    // The rule, on 20 000 errors in (0, 0.5) and 5 000 zeros.
    let mut errors: Vec<f64> = (1..=20_000)
        .map(|j| (j as f64 * 0.618_033_988_749_895).fract() * 0.5)
        .collect();
    errors.extend([0.0; 5000]);
    let s = taco::bench::score::scores(&errors);
    let rule = 100.0 * (0.5 - s.age) + 0.05 * (1.0 + s.acc0 / 100.0);
    assert_eq!(s.acc0, 20.0);
    assert!(
        (s.auc - rule).abs() < 0.005,
        "AUC {} against the rule's {rule}",
        s.auc
    );
    let paper = [
        (3.01, 47.06),
        (2.33, 47.77),
        (2.50, 47.58),
        (1.85, 48.22),
        (2.24, 47.85),
        (1.72, 48.34),
        (2.25, 47.79),
        (2.34, 47.77),
    ];
    for (age, auc) in paper {
        let excess = auc - 100.0 * (0.5 - age / 100.0);
        assert!(
            (0.04 - 1e-9..=0.11 + 1e-9).contains(&excess),
            "AGE {age}: AUC {auc}, excess {excess}"
        );
    }
}

/// FMaps and ZoomOut on wolf, both datasets, every source vertex scored: per pair AGE
/// close to pyFM's (`../shared/reference/matching/`), the same TOSCA-vs-TACO ordering, the
/// AUC in its band; a rerun computes nothing (or only a deleted map), and one thread
/// writes the same maps.
#[test]
fn wolf_matches_agree_with_pyfm() {
    let Some(tosca) = common::tosca_dir() else {
        return;
    };
    let Some(reference) = common::shared_file("reference/matching/pyfm_wolf_centaur.csv") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    assert!(build(&tosca, &out, &["--only", "^wolf"]).status.success());
    let matched = |method: &str, jobs: &str| {
        let o = run_ok(
            taco()
                .arg("match")
                .arg(&out)
                .args(["--method", method, "--jobs", jobs]),
        );
        String::from_utf8(o.stdout).unwrap()
    };
    matched("zoomout", "2");
    assert!(matched("zoomout", "2").contains("0 pairs computed, 6 already done"));
    // A class with one map missing: only that pair runs again.
    std::fs::remove_file(out.join("matches/zoomout/taco/wolf0/wolf1.txt")).unwrap();
    assert!(matched("zoomout", "2").contains("1 pairs computed, 5 already done"));
    // The maps (not the records, which hold timings).
    let maps = || {
        let mut t = common::tree(&out.join("matches"));
        t.retain(|p, _| p.extension().is_some_and(|e| e == "txt"));
        assert_eq!(t.len(), 12, "fmaps and zoomout, 3 pairs × 2 datasets");
        t
    };
    let two = maps();
    std::fs::remove_dir_all(out.join("matches")).unwrap();
    matched("zoomout", "1");
    assert!(two == maps(), "maps differ between 1 and 2 threads");
    run_ok(
        taco()
            .args(["-q", "bench"])
            .arg(&out)
            .args(["--eval-sample", "0"]),
    );
    let ours = rows(&out);
    // Per-pair AGE as it was before FMaps' operators became one GEMM (50a30df): engines may
    // change their arithmetic, not the results (issue 25: within 0.5 %).
    let pairs = [
        ("tosca", "wolf0", "wolf1"),
        ("tosca", "wolf0", "wolf2"),
        ("tosca", "wolf1", "wolf2"),
        ("taco", "wolf0", "wolf1"),
        ("taco", "wolf0", "wolf2"),
        ("taco", "wolf1", "wolf2"),
    ];
    for (method, ages) in [
        (
            "fmaps",
            [
                1.307081e-2,
                1.473041e-2,
                1.336143e-2,
                1.506613e-2,
                1.563105e-2,
                1.505039e-2,
            ],
        ),
        (
            "zoomout",
            [
                1.663759e-3,
                3.173758e-3,
                2.826737e-3,
                7.374715e-3,
                8.876545e-3,
                9.197407e-3,
            ],
        ),
    ] {
        for ((dataset, source, target), before) in pairs.into_iter().zip(ages) {
            let k = (method.into(), dataset.into(), source.into(), target.into());
            let age = num(&ours[&k], "age");
            assert!(
                (age / before - 1.0).abs() <= 0.005,
                "{k:?}: AGE {age}, before {before}"
            );
        }
    }
    let text = std::fs::read_to_string(reference).unwrap();
    let mut lines = text.lines();
    let cols: Vec<&str> = lines.next().unwrap().split(',').collect();
    let mut rel: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    let mut means: BTreeMap<(String, String), (f64, f64)> = BTreeMap::new();
    for l in lines {
        let v: BTreeMap<&str, &str> = cols.iter().copied().zip(l.split(',')).collect();
        let method = match v["method"] {
            "FMaps" => "fmaps",
            "ZoomOut" => "zoomout",
            _ => continue,
        };
        let dataset = v["dataset"].to_lowercase();
        let k = (
            method.to_string(),
            dataset.clone(),
            v["source"].to_string(),
            v["target"].to_string(),
        );
        let Some(row) = ours.get(&k) else {
            continue;
        };
        let (a, b) = (num(row, "age"), v["AGE"].parse::<f64>().unwrap());
        rel.entry(method.into())
            .or_default()
            .push((a - b).abs() / b);
        let m = means.entry((method.into(), dataset)).or_default();
        m.0 += a;
        m.1 += b;
        let excess = num(row, "auc") - 100.0 * (0.5 - a);
        assert!(
            (0.05 - 1e-9..=0.10 + 1e-9).contains(&excess),
            "{k:?}: AUC excess {excess}"
        );
    }
    for (method, mut r) in rel {
        assert_eq!(r.len(), 6, "{method}: 3 pairs × 2 datasets");
        r.sort_by(f64::total_cmp);
        let median = r[r.len() / 2];
        assert!(
            median <= 0.10,
            "{method}: median relative AGE difference {median}"
        );
        let (taco, tosca) = (
            means[&(method.clone(), "taco".into())],
            means[&(method.clone(), "tosca".into())],
        );
        assert_eq!(
            taco.0 > tosca.0,
            taco.1 > tosca.1,
            "{method}: TACO vs TOSCA ordering differs from pyFM's"
        );
    }
}

#[test]
fn wolf_rematching_keeps_its_measured_age_and_is_deterministic() {
    let Some(tosca) = common::tosca_dir() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    assert!(build(&tosca, &out, &["--only", "^wolf"]).status.success());
    let matched = |jobs: &str| {
        run_ok(taco().args(["-q", "match"]).arg(&out).args([
            "--method",
            "rematching",
            "--jobs",
            jobs,
        ]));
        let mut t = common::tree(&out.join("matches"));
        t.retain(|p, _| p.extension().is_some_and(|e| e == "txt"));
        t
    };
    let two = matched("2");
    assert_eq!(two.len(), 6, "3 pairs × 2 datasets");
    std::fs::remove_dir_all(out.join("matches")).unwrap();
    assert!(two == matched("1"), "maps differ between 1 and 2 threads");
    run_ok(taco().args(["-q", "bench"]).arg(&out));
    let rows = rows(&out);
    let mut mean: BTreeMap<String, f64> = BTreeMap::new();
    for ((method, dataset, _, _), row) in &rows {
        assert_eq!(method, "rematching");
        *mean.entry(dataset.clone()).or_default() += num(row, "age") / 3.0;
    }
    // wolf: ZoomOut's AGE is 0.26 (TOSCA) and 0.85 (TACO) ×10⁻² at this setting;
    // ReMatching's, measured 2026-12-22 (1edbc66), held to 0.5 %: 0.339 and 0.880.
    for (dataset, measured) in [("tosca", 0.003_392_726), ("taco", 0.008_803_896)] {
        let age = mean[dataset];
        assert!(
            (age / measured - 1.0).abs() < 0.005,
            "{dataset} AGE {age}, measured {measured}"
        );
    }
    let record =
        std::fs::read_to_string(out.join("matches/rematching/taco/wolf0/wolf1.json")).unwrap();
    assert!(
        record.contains("\"rematching\":{\"samples\":3000}"),
        "{record}"
    );
}

#[test]
fn scalable_reduced_eigenvalues_approximate_the_full_ones_and_wolf_matches() {
    // (shape, largest relative error of λ_1…λ_50): measured 0.67 % and 5.6 %.
    for (name, bound) in [("wolf0", 0.01), ("michael0", 0.07)] {
        let Some(mesh) = common::tosca(name) else {
            return;
        };
        let r = taco::matching::scalable::reduce(&mesh, &Default::default()).unwrap();
        let area = mesh.area();
        let lap =
            taco::spectral::Laplacian::new(&mesh, taco::spectral::MassKind::Lumped, 1.0 / area);
        let full = taco::spectral::Eigenbasis::compute(&lap, &Default::default()).unwrap();
        for i in 1..=50 {
            let rel = (r.basis.values[i] - full.values[i]) / full.values[i];
            // Rayleigh–Ritz in the span of the hat functions: upper bounds, close ones.
            assert!(
                (-1e-9..bound).contains(&rel),
                "{name} λ_{i}: relative error {rel}"
            );
        }
        for row in &r.u {
            let sum: f64 = row.iter().map(|e| e.1).sum();
            assert!((sum - 1.0).abs() < 1e-12, "partition of unity: {sum}");
        }
        // U Φ̄ (the extended basis the dense ZoomOut steps use) is orthonormal in the
        // mesh's lumped mass, which the reduced shape carries: Ā = Uᵀ M U.
        let mass = lap.mass.as_diagonal().unwrap();
        let low = r.into_low_shape(&mesh).unwrap();
        let Some(extended_mass @ taco::matching::ShapeMass::Lumped(m)) = &low.extended_mass else {
            panic!("{name}: the reduced shape carries no lumped mass");
        };
        assert_eq!(m, &mass, "{name}: the reduced shape's masses");
        let gram = low.extended.transpose() * extended_mass.times(low.extended.clone());
        let k = gram.nrows();
        let off = (gram - nalgebra::DMatrix::<f64>::identity(k, k)).amax();
        assert!(off < 1e-8, "{name}: (U Φ̄)ᵀ M U Φ̄ differs from I by {off}");
    }
    let Some(tosca) = common::tosca_dir() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    assert!(build(&tosca, &out, &["--only", "^wolf"]).status.success());
    run_ok(
        taco()
            .args(["-q", "match"])
            .arg(&out)
            .args(["--method", "scalable"]),
    );
    run_ok(taco().args(["-q", "bench"]).arg(&out));
    let mut mean: BTreeMap<String, f64> = BTreeMap::new();
    for ((_, dataset, _, _), row) in &rows(&out) {
        *mean.entry(dataset.clone()).or_default() += num(row, "age") / 3.0;
    }
    // ZoomOut: 0.26 (TOSCA), 0.85 (TACO) ×10⁻²; Scalable FMaps 0.28, 0.91 (0.51, 1.03
    // without the dense steps), measured 2026-12-22 (1edbc66), held to 0.5 %.
    for (dataset, measured) in [("tosca", 0.002_838_718), ("taco", 0.009_141_257)] {
        let age = mean[dataset];
        assert!(
            (age / measured - 1.0).abs() < 0.005,
            "{dataset} AGE {age}, measured {measured}"
        );
    }
}
