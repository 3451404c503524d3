//! Geodesics, measured in this run:
//! 1. per-source cost on michael0 (52 565 vertices, c = 1): taco's `HeatGeodesics` (iDT, two
//!    CHOLMOD factorisations, blocks of 64) against potpourri3d's
//!    `MeshHeatMethodDistanceSolver` (geometry-central, robust mode), one thread each;
//! 2. accuracy against CGAL's exact geodesics: centaur0, 100 sources (c = 1);
//! 3. eq. 4 on wolf0 with exact geodesics against the heat method, on its first 500 FPS
//!    samples (exact solves cost ~0.4 s each);
//! 4. the whole Fig. 6 on full TOSCA (`taco eval --metrics geodesic`, 152 meshes × up to
//!    5000 sources, all cores): wall time, peak memory, and the values against
//!    `../shared/reference/geodesics/distortion.csv`.
//!
//! `cargo bench --bench geodesics_vs_potpourri [-- --quick]` (needs `pip install
//! potpourri3d`; `--quick` skips step 4, about 10 minutes on 2 cores).

mod common;

use std::process::Command;
use std::time::Instant;

use taco::geodesics::{
    distortion_with, exact_among, exact_distances, farthest_point_samples, field_errors,
    HeatGeodesics,
};
use taco::io::read_mesh;

const POTPOURRI: &str = r#"
import gzip, sys, time, numpy as np, potpourri3d as pp3d
rows = [l.split() for l in gzip.open(sys.argv[1], 'rt') if l.strip() and not l.startswith('#')]
nv, nf = int(rows[1][0]), int(rows[1][1])
V = np.array(rows[2:2 + nv], float); F = np.array([r[1:4] for r in rows[2 + nv:2 + nv + nf]], np.int64)
t = time.perf_counter(); s = pp3d.MeshHeatMethodDistanceSolver(V, F, t_coef=1.0, use_robust=True); setup = time.perf_counter() - t
t = time.perf_counter()
for i in range(50): s.compute_distance(i * 997 % nv)
print(setup, (time.perf_counter() - t) / 50)
"#;

fn main() {
    let tosca = common::tosca_dir();

    // 1. Per-source cost on michael0.
    let michael = read_mesh(&tosca.join("michael0.off.gz")).unwrap();
    let t = Instant::now();
    let solver = HeatGeodesics::new(&michael, 1.0).unwrap();
    let setup = t.elapsed().as_secs_f64();
    let sources: Vec<u32> = (0..512u32).map(|i| i * 97 % 52565).collect();
    let t = Instant::now();
    solver.distances(&sources).unwrap();
    let per_source = t.elapsed().as_secs_f64() / sources.len() as f64;
    let out = Command::new("python3")
        .arg("-c")
        .arg(POTPOURRI)
        .arg(tosca.join("michael0.off.gz"))
        .env("OMP_NUM_THREADS", "1")
        .env("OPENBLAS_NUM_THREADS", "1")
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    match text.split_whitespace().collect::<Vec<_>>()[..] {
        [pp_setup, pp_source] => {
            let (pp_setup, pp_source): (f64, f64) =
                (pp_setup.parse().unwrap(), pp_source.parse().unwrap());
            println!(
                "michael0, c = 1, one thread: taco setup {setup:.2} s, {:.1} ms per source (512 in blocks of 64); potpourri3d robust setup {pp_setup:.2} s, {:.1} ms per source; ratio {:.3} (target <= 0.5)",
                1e3 * per_source,
                1e3 * pp_source,
                per_source / pp_source
            );
        }
        _ => println!(
            "michael0: taco setup {setup:.2} s, {:.1} ms per source (potpourri3d unavailable: pip install potpourri3d; {})",
            1e3 * per_source,
            String::from_utf8_lossy(&out.stderr).lines().last().unwrap_or("")
        ),
    }

    // 2. Accuracy against exact geodesics on a denser shape.
    let centaur = read_mesh(&tosca.join("centaur0.off.gz")).unwrap();
    let n = centaur.n_vertices();
    let sources: Vec<u32> = (0..100u32).map(|i| i * 157 % n as u32).collect();
    let t = Instant::now();
    let exact = exact_distances(&centaur, &sources).unwrap();
    let exact_seconds = t.elapsed().as_secs_f64();
    let heat = HeatGeodesics::new(&centaur, 1.0)
        .unwrap()
        .distances(&sources)
        .unwrap();
    let (mean, worst) = field_errors(&exact, &heat, n, &sources);
    println!(
        "centaur0 ({n} vertices), 100 sources, c = 1: heat vs exact mean relative error {:.2}%, max error {:.2}% of the diameter (exact: {:.1} s per source)",
        100.0 * mean,
        100.0 * worst,
        exact_seconds / 100.0
    );

    // 3. Eq. 4 on wolf0: exact vs heat on the first 500 FPS samples.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("wolf");
    let b = common::run(
        Command::new(common::taco_bin())
            .args(["-q", "build", "--only", "^wolf0$"])
            .arg(&tosca)
            .arg("-o")
            .arg(&out),
    );
    assert!(b.success);
    let wolf = read_mesh(&tosca.join("wolf0.off.gz")).unwrap();
    let remesh = read_mesh(&out.join("shapes/wolf0.off")).unwrap();
    let map: Vec<u32> = std::fs::read_to_string(out.join("maps/wolf0.from_orig.txt"))
        .unwrap()
        .lines()
        .map(|l| l.parse().unwrap())
        .collect();
    let samples = farthest_point_samples(&wolf, 500);
    let (a, r) = (
        HeatGeodesics::new(&wolf, 2.0).unwrap(),
        HeatGeodesics::new(&remesh, 2.0).unwrap(),
    );
    let (heat_d, heat_delta, _) =
        distortion_with(&samples, &map, |p| a.among(p), |p| r.among(p)).unwrap();
    let (exact_d, exact_delta, unique) = distortion_with(
        &samples,
        &map,
        |p| exact_among(&wolf, p),
        |p| exact_among(&remesh, p),
    )
    .unwrap();
    println!(
        "wolf0 eq. 4 over 500 FPS samples ({unique} distinct images): exact {:.4}% (δ {exact_delta:.3}), heat c = 2 {:.4}% (δ {heat_delta:.3}), heat / exact {:.3}",
        100.0 * exact_d,
        100.0 * heat_d,
        heat_d / exact_d
    );

    // 4. Fig. 6 on full TOSCA.
    if std::env::args().any(|a| a == "--quick") {
        return;
    }
    let full = dir.path().join("tosca");
    let b = common::run(
        Command::new(common::taco_bin())
            .args(["-q", "build"])
            .arg(&tosca)
            .arg("-o")
            .arg(&full),
    );
    assert!(b.success);
    let e = common::run(
        Command::new(common::taco_bin())
            .args(["-q", "eval", "--metrics", "geodesic"])
            .arg(&full),
    );
    assert!(e.success);
    println!(
        "taco eval --metrics geodesic on full TOSCA (76 shapes, 152 meshes, all {} cores): {:.0} s wall, peak {:.0} MB",
        std::thread::available_parallelism().map_or(1, |n| n.get()),
        e.seconds,
        e.max_rss_mb
    );
    let reference =
        std::fs::read_to_string(common::shared().join("reference/geodesics/distortion.csv"))
            .unwrap();
    let quality = std::fs::read_to_string(full.join("report/quality.csv")).unwrap();
    let col = |header: &str, name: &str| header.split(',').position(|c| c == name).unwrap();
    let qh = quality.lines().next().unwrap();
    let (qd, qdelta) = (col(qh, "geodesic_distortion"), col(qh, "geodesic_diameter"));
    let (mut worst_d, mut worst_delta, mut max_d, mut matched) = (0.0f64, 0.0f64, 0.0f64, 0);
    for line in quality.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let (d, delta): (f64, f64) = (f[qd].parse().unwrap(), f[qdelta].parse().unwrap());
        max_d = max_d.max(d);
        if let Some(r) = reference
            .lines()
            .find(|l| l.starts_with(&format!("{},", f[0])))
        {
            let g: Vec<&str> = r.split(',').collect();
            let (rd, rdelta): (f64, f64) = (g[2].parse().unwrap(), g[3].parse().unwrap());
            worst_d = worst_d.max((d / rd - 1.0).abs());
            worst_delta = worst_delta.max((delta / rdelta - 1.0).abs());
            matched += 1;
        }
    }
    println!(
        "Fig. 6: max distortion {:.3}% (paper's bound 2.2%); against distortion.csv on {matched} shapes: distortion within {:.1e} relative (4 significant digits there), δ within {:.1e}",
        100.0 * max_d,
        worst_d,
        worst_delta
    );
}
