//! Geodesic distances: the heat method on the intrinsic Delaunay triangulation against
//! analytic distances (flat grid, sphere) and CGAL's exact geodesics on TOSCA; FPS; eq. 4.

mod common;

use taco::geodesics::{farthest_point_samples, orient, HeatGeodesics, IntrinsicMesh};
use taco::mesh::{dist, dot, Mesh};

/// A flat n×n grid on [0, 1]², each square split along alternating diagonals.
fn grid(n: usize) -> Mesh {
    let mut p = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            p.push([i as f64 / n as f64, j as f64 / n as f64, 0.0]);
        }
    }
    let id = |i: usize, j: usize| (j * (n + 1) + i) as u32;
    let mut t = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            if (i + j) % 2 == 0 {
                t.extend([[a, b, c], [a, c, d]]);
            } else {
                t.extend([[a, b, d], [b, c, d]]);
            }
        }
    }
    Mesh::new(p, t)
}

/// Mean relative error of distances from `source` over vertices farther than `min_dist`.
fn mean_relative_error(d: &[f64], exact: impl Fn(usize) -> f64, min_dist: f64) -> f64 {
    let (mut s, mut n) = (0.0, 0);
    for (v, x) in d.iter().enumerate() {
        let e = exact(v);
        if e > min_dist {
            s += (x - e).abs() / e;
            n += 1;
        }
    }
    s / n as f64
}

#[test]
fn flat_grid_distances_are_euclidean_and_converge() {
    let mut previous = f64::INFINITY;
    for n in [16, 32, 64] {
        let g = grid(n);
        let centre = (n / 2 * (n + 1) + n / 2) as u32;
        let solver = HeatGeodesics::new(&g, 1.0).unwrap();
        let d = solver.distances(&[centre]).unwrap();
        assert_eq!(d[centre as usize], 0.0);
        let c = g.positions[centre as usize];
        let err = mean_relative_error(&d, |v| dist(g.positions[v], c), 0.1);
        eprintln!("grid {n}: mean relative error {err:.4}");
        assert!(err < previous, "grid {n}: {err} vs {previous}");
        previous = err;
    }
    assert!(previous < 0.02, "{previous}");
}

#[test]
fn blocks_solved_at_once_give_the_same_bytes_as_one_at_a_time() {
    // 150 sources: blocks of 64, 64 and 22, two of them solved at once on two threads.
    let g = grid(32);
    let solver = HeatGeodesics::new(&g, 1.0).unwrap();
    let sources: Vec<u32> = (0..150u32).map(|i| i * 7 % 1089).collect();
    let on = |threads: usize| {
        let pool = taco::runner::pool(threads).unwrap();
        pool.install(|| solver.distances(&sources).unwrap())
    };
    let (one, two) = (on(1), on(2));
    assert_eq!(one.len(), 150 * 1089);
    assert!(one
        .iter()
        .zip(&two)
        .all(|(a, b)| a.to_bits() == b.to_bits()));
    // Each block's fields are those of its sources alone.
    let alone = solver.distances(&sources[64..128]).unwrap();
    assert!(alone
        .iter()
        .zip(&one[64 * 1089..128 * 1089])
        .all(|(a, b)| a.to_bits() == b.to_bits()));
}

#[test]
fn distances_among_points_are_the_symmetrised_fields_on_any_thread_count() {
    // 130 points: three blocks; entry (i, j) is (φ_j(p_i) + φ_i(p_j))/2, clamped at 0.
    let g = grid(24);
    let solver = HeatGeodesics::new(&g, 2.0).unwrap();
    let points: Vec<u32> = (0..130u32).map(|i| i * 11 % 625).collect();
    let k = points.len();
    let on = |threads: usize| {
        let pool = taco::runner::pool(threads).unwrap();
        pool.install(|| solver.among(&points).unwrap())
    };
    let (one, two) = (on(1), on(2));
    assert!(one
        .iter()
        .zip(&two)
        .all(|(a, b)| a.to_bits() == b.to_bits()));
    let fields = solver.distances(&points).unwrap();
    let n = g.n_vertices();
    let phi = |j: usize, i: usize| fields[j * n + points[i] as usize];
    for i in 0..k {
        assert_eq!(one[i * k + i], 0.0);
        for j in (0..k).filter(|&j| j != i) {
            let expected = (0.5 * (phi(j, i) + phi(i, j))).max(0.0);
            assert_eq!(one[i * k + j].to_bits(), expected.to_bits(), "({i}, {j})");
        }
    }
    // On the unit square no two points are farther apart than √2, and these spread over it.
    let far = one.iter().copied().fold(0.0, f64::max);
    assert!(far > 1.0 && far < 2f64.sqrt() + 0.02, "{far}");
}

#[test]
fn sphere_distances_are_great_circles_and_converge() {
    let mut previous = f64::INFINITY;
    for level in [4, 5] {
        let s = taco::synth::icosphere(level, 1.0);
        let solver = HeatGeodesics::new(&s, 1.0).unwrap();
        let d = solver.distances(&[0]).unwrap();
        let p0 = s.positions[0];
        let err = mean_relative_error(&d, |v| dot(s.positions[v], p0).clamp(-1.0, 1.0).acos(), 0.2);
        eprintln!("icosphere {level}: mean relative error {err:.4}");
        assert!(err < previous);
        previous = err;
    }
    assert!(previous < 0.02, "{previous}");
}

#[test]
fn orientation_and_intrinsic_delaunay() {
    // Flip every other face of a sphere (face 0 kept): orient() repairs it.
    let mut s = taco::synth::icosphere(2, 1.0);
    let reference = orient(&s).unwrap();
    for t in s.triangles.iter_mut().skip(1).step_by(2) {
        t.swap(1, 2);
    }
    assert_eq!(orient(&s).unwrap(), reference);
    assert!(IntrinsicMesh::new(&s.positions, s.triangles.clone()).is_err());
    // A Möbius strip (a band of 5 quads closed with a half twist) cannot be oriented; three
    // faces on one edge are not a surface.
    let ring: Vec<[f64; 3]> = (0..10).map(|i| [i as f64, (i % 2) as f64, 0.0]).collect();
    let band: Vec<[u32; 3]> = (0..5u32)
        .flat_map(|q| {
            let (a, b) = (2 * q, 2 * q + 1);
            let (c, d) = if q == 4 {
                (1, 0)
            } else {
                (2 * q + 2, 2 * q + 3)
            };
            [[a, b, d], [a, d, c]]
        })
        .collect();
    let err = orient(&Mesh::new(ring, band)).unwrap_err().to_string();
    assert!(err.contains("not orientable"), "{err}");
    let fan = Mesh::new(
        vec![
            [0.0; 3],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, -1.0, 0.0],
        ],
        vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]],
    );
    let err = orient(&fan).unwrap_err().to_string();
    assert_eq!(err, "edge (0, 1) has 3 faces: not a manifold surface");
    // A rectangle split along a diagonal is Delaunay (opposite angles sum to π); a thin
    // rhombus split along its long diagonal is flipped once, to the short one.
    let q = Mesh::new(
        vec![
            [0.0, 0.0, 0.0],
            [4.0, 0.0, 0.0],
            [4.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ],
        vec![[0, 1, 2], [0, 2, 3]],
    );
    let mut m = IntrinsicMesh::new(&q.positions, q.triangles.clone()).unwrap();
    m.flip_to_delaunay();
    assert_eq!(
        m.flips, 0,
        "a 4×1 rectangle split along a diagonal is Delaunay"
    );
    let skew = Mesh::new(
        vec![
            [0.0, 0.0, 0.0],
            [1.0, -0.1, 0.0],
            [2.0, 0.0, 0.0],
            [1.0, 0.1, 0.0],
        ],
        vec![[0, 1, 2], [0, 2, 3]],
    );
    let mut m = IntrinsicMesh::new(&skew.positions, skew.triangles.clone()).unwrap();
    m.flip_to_delaunay();
    assert_eq!(m.flips, 1);
    assert!((m.lengths[0][2] - 0.2).abs() < 1e-12, "{:?}", m.lengths);
    assert_eq!(m.faces, vec![[1, 2, 3], [3, 0, 1]]);
}

#[test]
fn farthest_points_start_at_vertex_0_and_spread() {
    let g = grid(10);
    let s = farthest_point_samples(&g, 4);
    assert_eq!(s[0], 0);
    // The far corner of the unit square, then the two others.
    assert_eq!(s[1], 120);
    assert!(s[2..].contains(&10) && s[2..].contains(&110), "{s:?}");
    let all = farthest_point_samples(&g, 1000);
    assert_eq!(all.len(), 121);
}

#[test]
fn wolf0_distortion_matches_the_reference() {
    let Some(tosca) = common::tosca_dir() else {
        return;
    };
    let Some(csv) = common::shared_file("reference/geodesics/distortion.csv") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let r = common::build(&tosca, &out, &["--only", "^wolf0$"]);
    assert!(r.status.success(), "{}", common::stderr(&r));
    let orig = taco::io::read_mesh(&tosca.join("wolf0.off.gz")).unwrap();
    let remesh = taco::io::read_mesh(&out.join("shapes/wolf0.off")).unwrap();
    let map: Vec<u32> = std::fs::read_to_string(out.join("maps/wolf0.from_orig.txt"))
        .unwrap()
        .lines()
        .map(|l| l.parse().unwrap())
        .collect();
    let t = std::time::Instant::now();
    let a = HeatGeodesics::new(&orig, 2.0).unwrap();
    let b = HeatGeodesics::new(&remesh, 2.0).unwrap();
    let samples = farthest_point_samples(&orig, 5000);
    assert_eq!(samples.len(), 4344, "wolf0 samples every vertex");
    let (d, delta, unique) = taco::geodesics::distortion(&a, &b, &samples, &map).unwrap();
    eprintln!(
        "wolf0: distortion {d:.6}, delta {delta:.6}, unique {unique}, {} + {} flips, {:.1} s",
        a.flips,
        b.flips,
        t.elapsed().as_secs_f64()
    );
    let text = std::fs::read_to_string(csv).unwrap();
    let row: Vec<&str> = text
        .lines()
        .find(|l| l.starts_with("wolf0,"))
        .unwrap()
        .split(',')
        .collect();
    let (want_d, want_delta, want_unique): (f64, f64, usize) = (
        row[2].parse().unwrap(),
        row[3].parse().unwrap(),
        row[7].parse().unwrap(),
    );
    assert_eq!(unique, want_unique);
    assert!(
        (delta / want_delta - 1.0).abs() < 1e-6,
        "{delta} vs {want_delta}"
    );
    // The reference prints 6 decimals (4 digits): equal at its precision.
    assert_eq!(format!("{d:.6}"), row[2], "{d} vs {want_d}");
}

#[test]
fn heat_distances_on_wolf0_are_within_3_percent_of_exact_geodesics() {
    // 50 exact solves: about 20 s.
    let Some(wolf) = common::tosca("wolf0") else {
        return;
    };
    let n = wolf.n_vertices();
    // The reference's 50 sources: numpy.random.default_rng(0).choice(4344, 50, replace=False).
    let sources: Vec<u32> = vec![
        323, 122, 3661, 3653, 3144, 3703, 386, 2196, 348, 1159, 2169, 3500, 2344, 1196, 3306, 1702,
        176, 95, 2795, 2910, 71, 4329, 3521, 2736, 2810, 1117, 2613, 23, 754, 3930, 539, 145, 11,
        4033, 1323, 759, 4182, 2673, 1748, 3735, 2395, 1831, 3155, 2725, 35, 1298, 2281, 2896,
        2414, 2084,
    ];
    let exact = taco::geodesics::exact_distances(&wolf, &sources).unwrap();
    let heat = HeatGeodesics::new(&wolf, 1.0)
        .unwrap()
        .distances(&sources)
        .unwrap();
    for (j, &s) in sources.iter().enumerate() {
        assert_eq!(exact[j * n + s as usize], 0.0);
    }
    let (mean, worst) = taco::geodesics::field_errors(&exact, &heat, n, &sources);
    eprintln!(
        "wolf0, 50 sources, c = 1: mean relative error {mean:.4}, max error / diameter {worst:.4}"
    );
    // The reference implementation: 2.74 % / 5.7 % (../shared/docs/geodesics.md, table 3).
    assert!(mean < 0.03 && worst < 0.06, "{mean} {worst}");
}
