//! ReMatching's low-resolution remesher (`taco lowres`) on TOSCA shapes: the topology is
//! kept, every vertex is an input vertex, the weight map interpolates the projections, and
//! the vertex counts are those of the upstream binary (filthynobleman/rematching `Remesh`,
//! built outside the repository, whose vertex sets and oriented triangles taco's equal).

mod common;

use common::{run_ok, taco, tosca};
use taco::distance::TriangleTree;
use taco::lowres::lowres;
use taco::surface::check;

/// (shape, vertices of the upstream `Remesh SHAPE.obj 3000`, χ, boundary loops).
const CASES: [(&str, usize, i64, usize); 3] = [
    ("wolf0", 3000, 2, 0),
    ("cat0", 3000, 0, 2),
    ("michael0", 3099, -1, 3),
];

#[test]
fn tosca_shapes_keep_their_topology_at_3000_samples() {
    for (name, upstream_vertices, euler, loops) in CASES {
        let Some(mesh) = tosca(name) else { return };
        let input = check(&mesh).unwrap();
        assert_eq!(
            (input.euler, input.boundary_cycles),
            (euler, loops),
            "{name}"
        );
        let r = lowres(&mesh, 3000, input.manifold()).unwrap();
        let out = check(&r.mesh).unwrap();
        assert!(out.manifold(), "{name}: {out:?}");
        assert_eq!(
            (out.euler, out.boundary_cycles, out.components),
            (input.euler, input.boundary_cycles, input.components),
            "{name}: topology"
        );
        assert_eq!(r.mesh.n_vertices(), upstream_vertices, "{name}: vertices");
        assert_eq!(r.stats.samples, upstream_vertices);
        for (v, &o) in r.origin.iter().enumerate() {
            assert_eq!(
                r.mesh.positions[v], mesh.positions[o as usize],
                "{name}: vertex {v}"
            );
        }
        // Rows sum to 1 and U applied to the low-resolution coordinates gives each input
        // vertex's closest point on the low-resolution mesh.
        let closest = TriangleTree::new(&r.mesh)
            .unwrap()
            .closest(&mesh.positions)
            .unwrap();
        let coords: Vec<Vec<f64>> = (0..3)
            .map(|k| {
                let f: Vec<f64> = r.mesh.positions.iter().map(|p| p[k]).collect();
                r.weights.apply(&f)
            })
            .collect();
        let diag = mesh.bbox_diagonal();
        let mut worst = 0.0f64;
        for (i, row) in r.weights.rows.iter().enumerate() {
            let sum: f64 = row.iter().map(|e| e.1).sum();
            assert!((sum - 1.0).abs() < 1e-12, "{name}: row {i} sums to {sum}");
            for (k, c) in coords.iter().enumerate() {
                worst = worst.max((c[i] - closest.point[i][k]).abs() / diag);
            }
        }
        assert!(
            worst < 1e-12,
            "{name}: U misses a projection by {worst} of the diagonal"
        );
        let d = taco::eval::surface_distances(&mesh, &r.mesh).unwrap();
        assert!(
            d.hausdorff_rel_diag > 1e-3 && d.hausdorff_rel_diag < 1e-2,
            "{name}: Hausdorff {}",
            d.hausdorff_rel_diag
        );
    }
}

#[test]
fn lowres_command_writes_mesh_weights_and_origins_deterministically() {
    let Some(path) = common::shared_file("data/tosca/wolf0.off.gz") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let run = |tag: &str| {
        let (mesh, mtx, txt) = (
            dir.path().join(format!("{tag}.off")),
            dir.path().join(format!("{tag}.mtx")),
            dir.path().join(format!("{tag}.txt")),
        );
        let o = run_ok(
            taco()
                .arg("lowres")
                .arg(&path)
                .args(["-n", "1000", "-o"])
                .arg(&mesh)
                .arg("--weights")
                .arg(&mtx)
                .arg("--origin")
                .arg(&txt),
        );
        let out = String::from_utf8_lossy(&o.stdout).to_string();
        let bytes: Vec<Vec<u8>> = [mesh, mtx, txt]
            .iter()
            .map(|p| std::fs::read(p).unwrap())
            .collect();
        (out, bytes)
    };
    let (out, first) = run("a");
    assert!(
        out.contains("input:  χ 2 boundary loops 0 components 1"),
        "{out}"
    );
    assert!(
        out.contains("output: χ 2 boundary loops 0 components 1"),
        "{out}"
    );
    let mm = String::from_utf8_lossy(&first[1]).to_string();
    let mut lines = mm.lines().filter(|l| !l.starts_with('%'));
    let header: Vec<usize> = lines
        .next()
        .unwrap()
        .split(' ')
        .map(|x| x.parse().unwrap())
        .collect();
    let low = taco::io::read_mesh(&dir.path().join("a.off")).unwrap();
    assert_eq!(header, [4344, low.n_vertices(), 3 * 4344]);
    assert_eq!(lines.count(), 3 * 4344);
    let origin = String::from_utf8_lossy(&first[2]).lines().count();
    assert_eq!(origin, low.n_vertices());
    assert_eq!(run("b").1, first, "a second run wrote other bytes");

    // A bad file: exit 1, named.
    let bad = dir.path().join("bad.off");
    std::fs::write(&bad, "OFF\n3 1 0\n0 0 0\n1 0 0\n").unwrap();
    let o = taco()
        .arg("lowres")
        .arg(&bad)
        .args(["-o"])
        .arg(dir.path().join("x.off"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(
        common::stderr(&o).contains("bad.off"),
        "{}",
        common::stderr(&o)
    );
}
