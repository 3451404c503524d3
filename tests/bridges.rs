//! The FLANN and CGAL bridges against brute force and hand-made meshes with known answers.

mod common;

use proptest::prelude::*;
use taco::distance::TriangleTree;
use taco::mesh::{dot, sub};
use taco::nn::{KdTree, NdIndex, NnSearch};
use taco::surface::check;
use taco::synth;
use taco::Mesh;

fn brute_nearest(data: &[[f64; 3]], q: [f64; 3]) -> (u32, f64) {
    let mut best = (0u32, f64::INFINITY);
    for (i, p) in data.iter().enumerate() {
        let d = dot(sub(*p, q), sub(*p, q));
        if d < best.1 {
            best = (i as u32, d);
        }
    }
    best
}

/// Squared distance from p to triangle abc (Ericson, Real-Time Collision Detection §5.1.5).
fn point_triangle_sq(p: [f64; 3], a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> f64 {
    let (ab, ac, ap) = (sub(b, a), sub(c, a), sub(p, a));
    let at = |u: f64, v: f64| {
        [
            a[0] + u * ab[0] + v * ac[0],
            a[1] + u * ab[1] + v * ac[1],
            a[2] + u * ab[2] + v * ac[2],
        ]
    };
    let sq = |x: [f64; 3]| dot(sub(p, x), sub(p, x));
    let (d1, d2) = (dot(ab, ap), dot(ac, ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return sq(a);
    }
    let bp = sub(p, b);
    let (d3, d4) = (dot(ab, bp), dot(ac, bp));
    if d3 >= 0.0 && d4 <= d3 {
        return sq(b);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return sq(at(d1 / (d1 - d3), 0.0));
    }
    let cp = sub(p, c);
    let (d5, d6) = (dot(ab, cp), dot(ac, cp));
    if d6 >= 0.0 && d5 <= d6 {
        return sq(c);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return sq(at(0.0, d2 / (d2 - d6)));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return sq([
            b[0] + w * (c[0] - b[0]),
            b[1] + w * (c[1] - b[1]),
            b[2] + w * (c[2] - b[2]),
        ]);
    }
    let denom = 1.0 / (va + vb + vc);
    sq(at(vb * denom, vc * denom))
}

/// `n` deterministic pseudo-random numbers in [-1, 1) (SplitMix64).
fn numbers(seed: u64, n: usize) -> Vec<f64> {
    let mut s = seed;
    (0..n)
        .map(|_| {
            s = s.wrapping_add(0x9e3779b97f4a7c15);
            let mut z = s;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d049bb133111eb);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        })
        .collect()
}

fn cloud(seed: u64, n: usize) -> Vec<[f64; 3]> {
    numbers(seed, 3 * n)
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect()
}

/// Index of the least squared distance (summed in coordinate order) among packed rows of
/// dimension `dim`, ties to the lowest index.
fn brute_nearest_nd(data: &[f64], dim: usize, q: &[f64]) -> u32 {
    let mut best = (0u32, f64::INFINITY);
    for (i, x) in data.chunks_exact(dim).enumerate() {
        let d: f64 = x.iter().zip(q).map(|(a, b)| (a - b) * (a - b)).sum();
        if d < best.1 {
            best = (i as u32, d);
        }
    }
    best.0
}

fn nearest_nd(data: &[f64], dim: usize, search: NnSearch, queries: &[f64]) -> Vec<u32> {
    NdIndex::new(data, dim, search, 7)
        .unwrap()
        .nearest(queries)
        .unwrap()
}

/// `n` points of a torus embedded in `dim` dimensions by waves of decaying amplitude (a
/// 2-D manifold, like a spectral embedding), packed row-major.
fn torus_embedding(n: usize, dim: usize) -> Vec<f64> {
    let uv = numbers(dim as u64, 2 * n);
    uv.chunks_exact(2)
        .flat_map(|c| {
            let (u, v) = (c[0] * std::f64::consts::PI, c[1] * std::f64::consts::PI);
            (0..dim).map(move |i| {
                let (a, b) = ((i / 2 % 3) as f64 + 1.0, (i / 6) as f64);
                let phase = a * u + b * v;
                (if i % 2 == 0 { phase.cos() } else { phase.sin() }) / (1.0 + i as f64 / 8.0)
            })
        })
        .collect()
}

#[test]
fn every_exact_engine_in_any_dimension_equals_brute_force() {
    // Queried near the data (the tree prunes) and far from it (the tree visits nearly
    // everything).
    for (dim, n, m) in [(1, 300, 50), (7, 3000, 500), (40, 3000, 500)] {
        let data = torus_embedding(n, dim);
        let near: Vec<f64> = (0..m)
            .flat_map(|i| data[(i * 5 % n) * dim..][..dim].to_vec())
            .zip(numbers(90 + dim as u64, m * dim))
            .map(|(x, e)| x + 1e-3 * e)
            .collect();
        let far: Vec<f64> = numbers(70 + dim as u64, m * dim)
            .iter()
            .map(|x| 6.0 * x)
            .collect();
        for (queries, what) in [(&near, "near"), (&far, "far")] {
            let expected: Vec<u32> = queries
                .chunks_exact(dim)
                .map(|q| brute_nearest_nd(&data, dim, q))
                .collect();
            for search in [NnSearch::Exact, NnSearch::Kdtree, NnSearch::Scan] {
                assert_eq!(
                    nearest_nd(&data, dim, search, queries),
                    expected,
                    "{search:?}, {what} queries, dimension {dim}"
                );
            }
        }
        if dim == 40 {
            let index = NdIndex::new(&data, dim, NnSearch::Exact, 0).unwrap();
            assert_eq!(
                index.engine(&near, false).unwrap(),
                NnSearch::Kdtree,
                "near queries: the tree prunes"
            );
            assert_eq!(
                index.engine(&far, false).unwrap(),
                NnSearch::Scan,
                "far queries: the scan is cheaper"
            );
        }
    }
}

#[test]
fn exact_engines_resolve_ties_and_near_ties_to_the_lowest_index() {
    // Every point three times, the last copy displaced by a few ulps (a near-tie that the
    // tree's and the scan's roundings could order either way): every engine returns the
    // least distance summed in coordinate order, exact ties to the lowest index.
    let dim = 12;
    let base = numbers(5, 400 * dim);
    let mut data = Vec::new();
    for copy in 0..3 {
        data.extend(
            base.iter()
                .map(|x| if copy == 2 { x * (1.0 + 1e-15) } else { *x }),
        );
    }
    let queries: Vec<f64> = base[..50 * dim].iter().map(|x| x + 1e-4).collect();
    let expected: Vec<u32> = queries
        .chunks_exact(dim)
        .map(|q| brute_nearest_nd(&data, dim, q))
        .collect();
    assert!(
        expected.iter().all(|j| !(400..800).contains(j)),
        "copy 1 never wins over copy 0"
    );
    for search in [NnSearch::Exact, NnSearch::Kdtree, NnSearch::Scan] {
        assert_eq!(
            nearest_nd(&data, dim, search, &queries),
            expected,
            "{search:?}"
        );
    }
}

#[test]
fn the_single_precision_scan_never_misorders_what_f64_tells_apart() {
    // Every point twice, the copy moved by ~1e-7 of its norm: closer than f32 resolves,
    // apart in f64. At any magnitude (the scan scales by a power of two), the scan and the
    // automatic choice return f64's nearest, as brute force does.
    let dim = 30;
    let base = torus_embedding(1500, dim);
    let nudges = numbers(21, 1500 * dim);
    for magnitude in [1.0, 1e-20, 1e25] {
        let mut data: Vec<f64> = base.iter().map(|x| x * magnitude).collect();
        data.extend(
            base.iter()
                .zip(&nudges)
                .map(|(x, e)| (x + 1e-7 * e) * magnitude),
        );
        // Halfway between a point and its copy, then nudged by 1e-9: either may win.
        let queries: Vec<f64> = base[..300 * dim]
            .iter()
            .zip(&nudges)
            .zip(numbers(22, 300 * dim))
            .map(|((x, e), f)| (x + 0.5e-7 * e + 1e-9 * f) * magnitude)
            .collect();
        let expected: Vec<u32> = queries
            .chunks_exact(dim)
            .map(|q| brute_nearest_nd(&data, dim, q))
            .collect();
        assert!(
            (100..200).contains(&expected.iter().filter(|&&j| j >= 1500).count()),
            "the copies win often enough to matter"
        );
        for search in [NnSearch::Exact, NnSearch::Scan] {
            assert_eq!(
                nearest_nd(&data, dim, search, &queries),
                expected,
                "{search:?} at magnitude {magnitude:e}"
            );
        }
    }
}

#[test]
fn approximate_search_is_seeded_and_mostly_right() {
    // Uniform points in 20 dimensions: too many for 32 checks to always find the nearest.
    let dim = 20;
    let data = numbers(11, 4000 * dim);
    let queries = numbers(12, 1000 * dim);
    let exact = nearest_nd(&data, dim, NnSearch::Exact, &queries);
    let approx = nearest_nd(&data, dim, NnSearch::Approx, &queries);
    assert_eq!(
        approx,
        nearest_nd(&data, dim, NnSearch::Approx, &queries),
        "same seed, same answers"
    );
    let other_seed = NdIndex::new(&data, dim, NnSearch::Approx, 8)
        .unwrap()
        .nearest(&queries)
        .unwrap();
    assert_ne!(approx, other_seed, "the seed draws the trees");
    let right = approx.iter().zip(&exact).filter(|(a, b)| a == b).count();
    assert!(
        (300..1000).contains(&right),
        "{right} of 1000 approximate answers exact"
    );
}

#[test]
fn flann_equals_brute_force_on_random_clouds() {
    for (seed, n, m) in [(1, 1, 50), (2, 10, 200), (3, 5000, 2000)] {
        let data = cloud(seed, n);
        let queries = cloud(seed + 100, m);
        let got = KdTree::new(&data).unwrap().nearest(&queries).unwrap();
        for (k, q) in queries.iter().enumerate() {
            let (i, d) = brute_nearest(&data, *q);
            assert_eq!(got.index[k], i, "query {k}");
            assert_eq!(got.sq_dist[k], d);
        }
    }
}

#[test]
fn flann_k_nearest_equals_a_sorted_brute_force() {
    let data = cloud(7, 3000);
    let queries = cloud(8, 500);
    let k = 31;
    let got = KdTree::new(&data).unwrap().k_nearest(&queries, k).unwrap();
    assert_eq!(got.len(), queries.len() * k);
    for (i, q) in queries.iter().enumerate() {
        let mut all: Vec<(f64, u32)> = data
            .iter()
            .enumerate()
            .map(|(j, p)| {
                let d = [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
                (d[0] * d[0] + d[1] * d[1] + d[2] * d[2], j as u32)
            })
            .collect();
        all.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let want: Vec<u32> = all[..k].iter().map(|x| x.1).collect();
        assert_eq!(&got[i * k..(i + 1) * k], &want[..], "query {i}");
    }
    let tree = KdTree::new(&data[..5]).unwrap();
    assert!(tree.k_nearest(&queries, 6).is_err());
    assert!(tree.k_nearest(&queries, 0).is_err());
}

#[test]
fn flann_ties_resolve_to_the_lowest_index() {
    // A grid with every point present three times, queried at cell centres: 8 equidistant
    // grid points, each duplicated; the answer must be the lowest index among them.
    let mut grid = Vec::new();
    for _copy in 0..3 {
        for x in 0..6 {
            for y in 0..6 {
                for z in 0..6 {
                    grid.push([x as f64, y as f64, z as f64]);
                }
            }
        }
    }
    grid.reverse();
    let queries: Vec<[f64; 3]> = (0..5)
        .map(|i| [i as f64 + 0.5, 2.5, 1.5])
        .chain([[2.0, 2.0, 2.0]])
        .collect();
    let got = KdTree::new(&grid).unwrap().nearest(&queries).unwrap();
    for (k, q) in queries.iter().enumerate() {
        let best = grid
            .iter()
            .map(|p| dot(sub(*p, *q), sub(*p, *q)))
            .fold(f64::INFINITY, f64::min);
        let lowest = grid
            .iter()
            .position(|p| dot(sub(*p, *q), sub(*p, *q)) == best)
            .unwrap() as u32;
        assert_eq!(got.index[k], lowest, "query {q:?}");
    }
}

#[test]
fn flann_on_tosca_vertices() {
    let (Some(a), Some(b)) = (common::tosca("wolf0"), common::tosca("wolf1")) else {
        return;
    };
    let tree = KdTree::new(&a.positions).unwrap();
    // Every vertex finds itself.
    let own = tree.nearest(&a.positions).unwrap();
    assert!(own.sq_dist.iter().all(|&d| d == 0.0));
    assert!(own
        .index
        .iter()
        .enumerate()
        .all(|(i, &j)| a.positions[j as usize] == a.positions[i]));
    // Another pose against brute force on a sample.
    let got = tree.nearest(&b.positions).unwrap();
    for k in (0..b.n_vertices()).step_by(7) {
        assert_eq!(got.index[k], brute_nearest(&a.positions, b.positions[k]).0);
    }
}

fn surface(m: &Mesh) -> (bool, usize, usize, usize, usize, Option<i64>) {
    let r = check(m).unwrap();
    (
        r.manifold(),
        r.non_manifold_vertices,
        r.non_manifold_edges,
        r.components,
        r.boundary_cycles,
        r.genus,
    )
}

#[test]
fn cgal_surface_checks_on_known_meshes() {
    assert_eq!(surface(&synth::cube()), (true, 0, 0, 1, 0, Some(0)));
    assert_eq!(
        surface(&synth::icosphere(3, 1.0)),
        (true, 0, 0, 1, 0, Some(0))
    );
    assert_eq!(
        surface(&synth::torus(16, 9, 2.0, 0.5)),
        (true, 0, 0, 1, 0, Some(1))
    );
    let two = synth::union(&synth::icosphere(1, 1.0), &synth::cube());
    assert_eq!(surface(&two), (true, 0, 0, 2, 0, Some(0)));
    assert_eq!(
        surface(&synth::open_cylinder(12, 5, 1.0, 2.0)),
        (true, 0, 0, 1, 2, Some(0))
    );
    // Bow-tie: one pinched vertex; CGAL splits it, leaving two triangles.
    assert_eq!(surface(&synth::bow_tie()), (false, 1, 0, 2, 2, None));
    // Three triangles on one edge.
    let fin = synth::fin();
    let r = check(&fin).unwrap();
    assert_eq!(r.non_manifold_edges, 1);
    assert!(!r.manifold() && r.genus.is_none());
    // A flipped face is oriented by CGAL, not reported as non-manifold.
    let mut cube = synth::cube();
    cube.triangles[3].swap(0, 1);
    let r = check(&cube).unwrap();
    assert!(!r.polygon_mesh && r.manifold() && r.genus == Some(0));
}

#[test]
fn aabb_distances_equal_brute_force() {
    for mesh in [
        synth::icosphere(2, 1.0),
        synth::torus(10, 6, 1.0, 0.4),
        synth::open_cylinder(8, 4, 0.7, 1.5),
    ] {
        let queries = cloud(7, 500)
            .into_iter()
            .map(|p| p.map(|x| 2.0 * x))
            .collect::<Vec<_>>();
        let got = TriangleTree::new(&mesh).unwrap().closest(&queries).unwrap();
        for (k, q) in queries.iter().enumerate() {
            let brute = mesh
                .triangles
                .iter()
                .map(|t| {
                    point_triangle_sq(
                        *q,
                        mesh.positions[t[0] as usize],
                        mesh.positions[t[1] as usize],
                        mesh.positions[t[2] as usize],
                    )
                })
                .fold(f64::INFINITY, f64::min);
            assert!(
                (got.sq_dist[k] - brute).abs() <= 1e-12 * (1.0 + brute),
                "{} vs {brute}",
                got.sq_dist[k]
            );
            // The closest point lies on the reported triangle at the reported distance.
            let t = mesh.triangles[got.triangle[k] as usize];
            let on = point_triangle_sq(
                got.point[k],
                mesh.positions[t[0] as usize],
                mesh.positions[t[1] as usize],
                mesh.positions[t[2] as usize],
            );
            assert!(on < 1e-20, "closest point off its triangle by {on}");
        }
    }
}

#[test]
fn aabb_on_vertices_of_the_mesh_itself_is_zero() {
    let Some(wolf) = common::tosca("wolf0") else {
        return;
    };
    let d = TriangleTree::new(&wolf)
        .unwrap()
        .sq_distances(&wolf.positions)
        .unwrap();
    assert!(d.iter().all(|&x| x < 1e-20));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn flann_matches_brute_force_on_any_cloud(points in prop::collection::vec(prop::array::uniform3(-10i32..10), 1..60),
                                               queries in prop::collection::vec(prop::array::uniform3(-12i32..12), 1..20)) {
        // Integer coordinates make ties frequent.
        let data: Vec<[f64; 3]> = points.iter().map(|p| p.map(f64::from)).collect();
        let qs: Vec<[f64; 3]> = queries.iter().map(|p| p.map(f64::from)).collect();
        let got = KdTree::new(&data).unwrap().nearest(&qs).unwrap();
        for (k, q) in qs.iter().enumerate() {
            prop_assert_eq!(got.index[k], brute_nearest(&data, *q).0);
        }
    }

    #[test]
    fn tree_and_scan_agree_on_any_integer_cloud(points in prop::collection::vec(prop::array::uniform6(-3i32..3), 1..80),
                                               queries in prop::collection::vec(prop::array::uniform6(-4i32..4), 1..20)) {
        // Six integer coordinates: many exact ties.
        let data: Vec<f64> = points.iter().flatten().map(|&v| f64::from(v)).collect();
        let qs: Vec<f64> = queries.iter().flatten().map(|&v| f64::from(v)).collect();
        let expected: Vec<u32> = qs.chunks_exact(6).map(|q| brute_nearest_nd(&data, 6, q)).collect();
        for search in [NnSearch::Kdtree, NnSearch::Scan] {
            prop_assert_eq!(&nearest_nd(&data, 6, search, &qs), &expected);
        }
    }
}
