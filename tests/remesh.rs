//! Remeshing: analytic cases on synthetic meshes, and fidelity to MeshLab's own output.

mod common;

use taco::remesh::{
    ls3_loop, qecd, remesh, Ls3Params, Preset, QecdParams, QuadricWeight, RemeshParams, Target,
    Threshold,
};
use taco::surface::check;
use taco::synth;
use taco::Mesh;

fn uniform(iterations: u32) -> Ls3Params {
    Ls3Params {
        iterations,
        threshold: Threshold::Relative(0.0),
    }
}

#[test]
fn uniform_ls3_multiplies_faces_by_four() {
    let s = synth::icosphere(1, 1.0);
    for it in 0..3 {
        let out = ls3_loop(&s, &uniform(it)).unwrap();
        assert_eq!(out.n_faces(), s.n_faces() * 4usize.pow(it));
        assert_eq!(
            out.n_vertices(),
            out.n_faces() / 2 + 2,
            "closed genus 0: V = F/2 + 2"
        );
    }
    let t = synth::torus(12, 8, 2.0, 0.5);
    let out = ls3_loop(&t, &uniform(2)).unwrap();
    assert_eq!(out.n_faces(), 16 * t.n_faces());
    assert_eq!(out.n_vertices(), out.n_faces() / 2, "torus: V = F/2");
}

#[test]
fn ls3_reproduces_a_sphere() {
    // Vertices on a sphere with their normals pointing outward: the fitted spheres are the
    // sphere itself, so new vertices stay on it.
    let s = synth::icosphere(2, 1.0);
    let out = ls3_loop(&s, &uniform(2)).unwrap();
    let worst = out
        .positions
        .iter()
        .map(|p| (taco::mesh::norm(*p) - 1.0).abs())
        .fold(0.0, f64::max);
    assert!(worst < 2e-3, "max deviation from the unit sphere {worst}");
    // Plain Loop on the same mesh shrinks it by ~1%; LS3 must do much better on average.
    let mean = out
        .positions
        .iter()
        .map(|p| (taco::mesh::norm(*p) - 1.0).abs())
        .sum::<f64>()
        / out.n_vertices() as f64;
    assert!(mean < 5e-4, "mean deviation {mean}");
}

#[test]
fn ls3_threshold_splits_only_long_edges() {
    let s = synth::icosphere(2, 1.0);
    // Longer than every edge: no split, only the even rule moves vertices.
    let out = ls3_loop(
        &s,
        &Ls3Params {
            iterations: 1,
            threshold: Threshold::Absolute(10.0),
        },
    )
    .unwrap();
    assert_eq!(out.triangles, s.triangles);
    assert_ne!(out.positions, s.positions);
    // Between two edge lengths (in the middle of the widest gap below the median): one
    // new vertex per longer edge, and a triangle with j such edges becomes 1 + j.
    let mut edges = std::collections::BTreeMap::new();
    for t in &s.triangles {
        for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            let length = taco::mesh::norm(taco::mesh::sub(
                s.positions[a as usize],
                s.positions[b as usize],
            ));
            edges.insert((a.min(b), a.max(b)), length);
        }
    }
    let mut lengths: Vec<f64> = edges.values().copied().collect();
    lengths.sort_by(f64::total_cmp);
    let below_median = &lengths[..lengths.len() / 2 + 1];
    let (gap, at) = below_median
        .windows(2)
        .map(|w| (w[1] - w[0], 0.5 * (w[0] + w[1])))
        .fold((0.0, 0.0), |best, g| if g.0 > best.0 { g } else { best });
    assert!(gap > 1e-3 * at, "icosphere edges: no gap ({gap} at {at})");
    let long = |a: u32, b: u32| edges[&(a.min(b), a.max(b))] > at;
    let split = edges.values().filter(|&&l| l > at).count();
    assert!(split > 0 && split < edges.len());
    let out = ls3_loop(
        &s,
        &Ls3Params {
            iterations: 1,
            threshold: Threshold::Absolute(at),
        },
    )
    .unwrap();
    assert_eq!(out.n_vertices(), s.n_vertices() + split);
    let faces: usize = s
        .triangles
        .iter()
        .map(|t| {
            1 + [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])]
                .iter()
                .filter(|e| long(e.0, e.1))
                .count()
        })
        .sum();
    assert_eq!(out.n_faces(), faces);
}

fn topology(m: &Mesh) -> (bool, usize, usize, i64, Option<i64>) {
    let r = check(m).unwrap();
    (
        r.manifold(),
        r.components,
        r.boundary_cycles,
        r.euler,
        r.genus,
    )
}

#[test]
fn topology_is_preserved() {
    let params = RemeshParams::preset(Preset::Paper);
    for mesh in [
        synth::torus(24, 12, 2.0, 0.6),
        synth::open_cylinder(24, 12, 1.0, 3.0),
        synth::finger(synth::FINGER_POSES[3], 30, 16),
    ] {
        let before = topology(&mesh);
        let ls3 = ls3_loop(&mesh, &uniform(1)).unwrap();
        assert_eq!(topology(&ls3), before, "LS3");
        let r = remesh(&mesh, &params).unwrap();
        assert_eq!(topology(&r.mesh), before, "remesh");
    }
}

#[test]
fn qecd_reaches_the_target_exactly_on_closed_meshes() {
    let s = ls3_loop(&synth::icosphere(3, 1.0), &uniform(1)).unwrap();
    for target in [5000, 1280, 400, 101] {
        let (out, stats) = qecd(
            &s,
            &QecdParams {
                target: Target::Faces(target),
                ..Default::default()
            },
            0,
        )
        .unwrap();
        // Closed: every collapse removes 2 faces, so an odd target ends one below.
        assert_eq!(out.n_faces(), target - target % 2);
        assert_eq!(out.n_vertices(), out.n_faces() / 2 + 2);
        assert_eq!(stats.collapses, (s.n_faces() - out.n_faces()) / 2);
        assert!(check(&out).unwrap().manifold());
    }
    let (out, _) = qecd(
        &s,
        &QecdParams {
            target: Target::Vertices(300),
            ..Default::default()
        },
        0,
    )
    .unwrap();
    assert_eq!(out.n_vertices(), 300);
}

#[test]
fn open_mesh_keeps_its_boundary_loops() {
    let c = synth::open_cylinder(40, 30, 1.0, 3.0);
    for preserve_boundary in [false, true] {
        let p = QecdParams {
            target: Target::Fraction(0.3),
            preserve_boundary,
            ..Default::default()
        };
        let (out, _) = qecd(&c, &p, c.n_faces()).unwrap();
        let r = check(&out).unwrap();
        assert_eq!((r.boundary_cycles, r.components, r.genus), (2, 1, Some(0)));
        if preserve_boundary {
            // No boundary vertex moved: both rims are intact.
            let rim = |z: f64| out.positions.iter().filter(|p| p[2] == z).count();
            assert_eq!((rim(0.0), rim(3.0)), (40, 40));
        }
    }
}

#[test]
fn non_manifold_input_is_a_clear_error() {
    let fin = synth::fin();
    let e = format!("{:#}", ls3_loop(&fin, &uniform(1)).unwrap_err());
    assert!(e.contains("more than two faces"), "{e}");
}

/// Share of `a`'s vertices within `tol` of some vertex of `b` (brute force over a kd-tree).
fn near_share(a: &Mesh, b: &Mesh, tol: f64) -> f64 {
    let nn = taco::nn::KdTree::new(&b.positions)
        .unwrap()
        .nearest(&a.positions)
        .unwrap();
    nn.sq_dist.iter().filter(|&&d| d.sqrt() <= tol).count() as f64 / a.n_vertices() as f64
}

fn paper() -> RemeshParams {
    RemeshParams::preset(Preset::Paper)
}

/// LS3 equal to MeshLab's to 1e-9 × diagonal (in practice bit for bit), and the remesh's
/// vertices within 1e-6 × diagonal of MeshLab's, both directions, for at least `share`.
fn fidelity(name: &str, share: f64) {
    let (Some(orig), Some(ls3_ref), Some(out_ref)) = (
        common::tosca(name),
        common::reference("2025.7", &format!("{name}.ls3.off.gz")),
        common::reference("2025.7", &format!("{name}.remesh.off.gz")),
    ) else {
        return;
    };
    let diag = orig.bbox_diagonal();
    let r = remesh(&orig, &paper()).unwrap();
    assert_eq!(r.ls3.triangles, ls3_ref.triangles, "{name}: LS3 faces");
    let worst = r
        .ls3
        .positions
        .iter()
        .zip(&ls3_ref.positions)
        .map(|(a, b)| taco::mesh::dist(*a, *b))
        .fold(0.0, f64::max);
    assert!(
        worst <= 1e-9 * diag,
        "{name}: LS3 vertex off by {:.3e} diag",
        worst / diag
    );
    assert_eq!(
        (r.mesh.n_vertices(), r.mesh.n_faces()),
        (out_ref.n_vertices(), out_ref.n_faces()),
        "{name}"
    );
    let (ab, ba) = (
        near_share(&r.mesh, &out_ref, 1e-6 * diag),
        near_share(&out_ref, &r.mesh, 1e-6 * diag),
    );
    assert!(
        ab >= share && ba >= share,
        "{name}: {ab:.5} / {ba:.5} of vertices match"
    );
}

#[test]
fn fidelity_closed_wolf() {
    for name in ["wolf0", "wolf1", "wolf2"] {
        fidelity(name, 1.0);
        // Bit for bit, vertex order included.
        let (Some(orig), Some(out_ref)) = (
            common::tosca(name),
            common::reference("2025.7", &format!("{name}.remesh.off.gz")),
        ) else {
            return;
        };
        assert_eq!(remesh(&orig, &paper()).unwrap().mesh, out_ref, "{name}");
    }
}

#[test]
fn fidelity_centaur_and_horse() {
    // centaur0: MeshLab performs one collapse that breaks the link condition, which OpenMesh
    // refuses; the rest follows.
    fidelity("centaur0", 0.998);
    fidelity("horse0", 1.0);
}

#[test]
fn fidelity_with_boundaries() {
    for name in ["cat0", "dog0", "michael0", "victoria0"] {
        fidelity(name, 1.0);
    }
    let (Some(dog), Some(dog_ref)) = (
        common::tosca("dog0"),
        common::reference("2025.7", "dog0.remesh.off.gz"),
    ) else {
        return;
    };
    let out = remesh(&dog, &paper()).unwrap().mesh;
    assert_eq!(out, dog_ref);
    assert_eq!(
        out.n_vertices(),
        25286,
        "boundary collapses remove vertices without faces"
    );
}

#[test]
fn older_meshlab_weighted_by_area_squared() {
    let mut p = paper();
    p.decimate.as_mut().unwrap().quadric_weight = QuadricWeight::AreaSquared;
    for name in ["wolf0", "cat0", "dog0"] {
        let (Some(orig), Some(out_ref)) = (
            common::tosca(name),
            common::reference("2023.12", &format!("{name}.remesh.off.gz")),
        ) else {
            return;
        };
        let out = remesh(&orig, &p).unwrap().mesh;
        assert_eq!(
            (out.n_vertices(), out.n_faces()),
            (out_ref.n_vertices(), out_ref.n_faces())
        );
        let diag = orig.bbox_diagonal();
        assert!(
            near_share(&out, &out_ref, 1e-6 * diag) >= 0.99
                && near_share(&out_ref, &out, 1e-6 * diag) >= 0.99,
            "{name}"
        );
    }
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(3000))]
    /// Any triangle soup: the C++ side answers with a mesh or an error, never a crash or a
    /// hang; a soup that is a consistently oriented manifold (CGAL's verdict) without
    /// zero-area triangles is remeshed, and what comes back is a valid mesh.
    #[test]
    fn arbitrary_soups_never_crash(
        points in proptest::collection::vec(proptest::array::uniform3(-3i8..3), 3..9),
        tris in proptest::collection::vec(proptest::array::uniform3(0u32..9), 1..14),
    ) {
        let positions: Vec<[f64; 3]> = points.iter().map(|p| p.map(f64::from)).collect();
        let n = positions.len() as u32;
        let mesh = Mesh::new(positions, tris.iter().map(|t| t.map(|v| v % n)).collect());
        let report = check(&mesh);
        proptest::prop_assert!(report.is_ok(), "CGAL checks any soup: {:?}", report.err());
        let report = report.unwrap();
        // A consistently oriented manifold without zero-area triangles (coincident points)
        // and without two faces on the same three points (their normals cancel, whether
        // the faces share the vertices or only their positions): what the remesher must
        // accept.
        let area = |t: &[u32; 3]| {
            let [a, b, c] = t.map(|v| mesh.positions[v as usize]);
            let (u, w) = ([b[0] - a[0], b[1] - a[1], b[2] - a[2]], [c[0] - a[0], c[1] - a[1], c[2] - a[2]]);
            let n = [u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]];
            n.iter().map(|x| x * x).sum::<f64>()
        };
        let mut vertex_sets: Vec<[[u64; 3]; 3]> = mesh
            .triangles
            .iter()
            .map(|t| {
                let mut s = t.map(|v| mesh.positions[v as usize].map(f64::to_bits));
                s.sort();
                s
            })
            .collect();
        vertex_sets.sort();
        let doubled = vertex_sets.windows(2).any(|w| w[0] == w[1]);
        let manifold = report.polygon_mesh
            && report.manifold()
            && mesh.triangles.iter().all(|t| area(t) > 0.0)
            && !doubled;
        match ls3_loop(&mesh, &uniform(1)) {
            Ok(out) => {
                // Zero-length edges are not split (the rule is length > threshold).
                proptest::prop_assert!(out.n_faces() <= 4 * mesh.n_faces() && out.n_faces() >= mesh.n_faces());
                proptest::prop_assert!(out.positions.iter().flatten().all(|x| x.is_finite()));
            }
            Err(e) => proptest::prop_assert!(!manifold, "a manifold soup must subdivide: {e:#}"),
        }
        let p = QecdParams { target: Target::Faces(1), ..Default::default() };
        match qecd(&mesh, &p, 0) {
            Ok((out, _)) => {
                proptest::prop_assert!(out.triangles.iter().flatten().all(|&v| (v as usize) < out.n_vertices()));
                proptest::prop_assert!(out.n_faces() <= mesh.n_faces());
            }
            Err(e) => proptest::prop_assert!(!manifold, "a manifold soup must decimate: {e:#}"),
        }
    }
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(40))]
    /// Every QECD option on closed and open meshes: the result stays a manifold with the
    /// input's topology, and stops at the target (or earlier when nothing can collapse).
    #[test]
    fn qecd_options_keep_topology(
        open in proptest::bool::ANY,
        fraction in 0.1f64..0.9,
        quality in 0.0f64..0.9,
        preserve_boundary in proptest::bool::ANY,
        preserve_normal in proptest::bool::ANY,
        planar_quadric in proptest::bool::ANY,
        optimal_placement in proptest::bool::ANY,
        area_squared in proptest::bool::ANY,
    ) {
        let mesh = if open { synth::open_cylinder(16, 10, 1.0, 2.0) } else { synth::icosphere(2, 1.0) };
        let p = QecdParams {
            target: Target::Fraction(fraction),
            quality_threshold: quality,
            preserve_boundary,
            preserve_normal,
            planar_quadric,
            optimal_placement,
            quadric_weight: if area_squared { QuadricWeight::AreaSquared } else { QuadricWeight::Area },
            ..Default::default()
        };
        let (out, _) = qecd(&mesh, &p, mesh.n_faces()).unwrap();
        let target = (fraction * mesh.n_faces() as f64).round() as usize;
        // Without protected boundaries every edge is a candidate: it stops at the target
        // (one or two faces below it, as a collapse removes one or two).
        if !preserve_boundary {
            proptest::prop_assert!(out.n_faces() <= target && out.n_faces() + 2 >= target, "{} faces for target {target}", out.n_faces());
        }
        proptest::prop_assert_eq!(topology(&out), topology(&mesh));
    }
}
