//! The point-cloud Laplacian (Sharp & Crane 2020): its tufted cover against the mesh on a
//! closed manifold, the sphere's spectrum from points alone, and robust_laplacian's
//! eigenvalues on wolf0's and centaur0's vertices (`../shared/reference/pointcloud`).

mod common;

use taco::geodesics::{orient, IntrinsicMesh};
use taco::pointcloud::{laplacian, local_triangles, Normals, PointCloudOptions};
use taco::spectral::{EigenSettings, Eigenbasis};

fn smallest_eigenvalues(lap: &taco::spectral::Laplacian, k: usize) -> Vec<f64> {
    let settings = EigenSettings {
        k,
        ..Default::default()
    };
    Eigenbasis::compute(lap, &settings).unwrap().values
}

#[test]
fn tufted_cover_of_a_closed_manifold_is_two_copies_of_it() {
    let sphere = taco::synth::icosphere(3, 1.0);
    let mut mesh = IntrinsicMesh::new(&sphere.positions, orient(&sphere).unwrap()).unwrap();
    mesh.flip_to_delaunay();
    let single = mesh.operators();
    // The soup in the input's own (unoriented) order: the cover needs no orientation.
    let mut cover = IntrinsicMesh::tufted_cover(&sphere.positions, &sphere.triangles, 0.0).unwrap();
    cover.flip_to_delaunay();
    let double = cover.operators();
    assert_eq!(cover.faces.len(), 2 * sphere.n_faces());
    for v in 0..sphere.n_vertices() {
        assert!((double.mass[v] - 2.0 * single.mass[v]).abs() < 1e-14);
    }
    let x: Vec<f64> = sphere.positions.iter().map(|p| p[0] + 0.3 * p[2]).collect();
    let (a, b) = (single.stiffness.mul_vec(&x), double.stiffness.mul_vec(&x));
    let worst = a
        .iter()
        .zip(&b)
        .map(|(a, b)| (b - 2.0 * a).abs())
        .fold(0.0, f64::max);
    assert!(
        worst < 1e-12,
        "cover stiffness ≠ 2 × mesh stiffness: {worst:e}"
    );
}

#[test]
fn a_soup_with_a_fin_and_a_duplicate_gets_a_closed_cover() {
    // Three triangles on one edge (a fin) and one triangle twice: every halfedge of the
    // cover has a twin, so flips and operators see a closed surface, with twice the area.
    let fin = taco::synth::fin();
    let mut soup = fin.triangles.clone();
    soup.push(soup[0]);
    let mut cover = IntrinsicMesh::tufted_cover(&fin.positions, &soup, 1e-5).unwrap();
    assert!(IntrinsicMesh::tufted_cover(&fin.positions, &[[0, 1, 9]], 1e-5).is_err());
    cover.flip_to_delaunay();
    let ops = cover.operators();
    let area: f64 = soup
        .iter()
        .map(|t| {
            let p = t.map(|v| fin.positions[v as usize]);
            0.5 * taco::mesh::norm(taco::mesh::cross(
                taco::mesh::sub(p[1], p[0]),
                taco::mesh::sub(p[2], p[0]),
            ))
        })
        .sum();
    let total: f64 = ops.mass.iter().sum();
    assert!(
        (total - 2.0 * area).abs() < 1e-3 * area,
        "{total} vs 2 × {area}"
    );
    let ones = vec![1.0; fin.n_vertices()];
    let worst = ops
        .stiffness
        .mul_vec(&ones)
        .iter()
        .fold(0.0f64, |m, x| m.max(x.abs()));
    assert!(worst < 1e-9, "constants are not in the kernel: {worst:e}");
}

#[test]
fn points_of_a_sphere_hear_its_spectrum() {
    // The unit sphere's vertices alone (no faces): l(l+1) = 2 (three times), 6 (five).
    let sphere = taco::synth::icosphere(4, 1.0);
    let lap = laplacian(&sphere.positions, &PointCloudOptions::default(), 1.0).unwrap();
    let total: f64 = lap.mass.row_sums().iter().sum();
    let area = 4.0 * std::f64::consts::PI;
    assert!(
        (total / area - 1.0).abs() < 0.01,
        "mass {total} vs area {area}"
    );
    let values = smallest_eigenvalues(&lap, 9);
    assert!(values[0].abs() < 1e-8);
    for (i, exact) in [(1, 2.0), (2, 2.0), (3, 2.0), (4, 6.0), (8, 6.0)] {
        let rel = values[i] / exact - 1.0;
        assert!(rel.abs() < 0.01, "λ{i} = {} vs {exact}", values[i]);
    }
}

#[test]
fn collinear_points_are_an_error_naming_the_point() {
    let line: Vec<[f64; 3]> = (0..40).map(|i| [i as f64, 0.0, 0.0]).collect();
    let options = PointCloudOptions::default();
    let e = local_triangles(&line, &options).unwrap_err();
    assert!(format!("{e:#}").contains("gets no triangle"), "{e:#}");
    let few: Vec<[f64; 3]> = line[..10].to_vec();
    let e = local_triangles(&few, &options).unwrap_err();
    assert!(
        format!("{e:#}").contains("needs more than 30 points"),
        "{e:#}"
    );
}

/// λ₁…λ₅₀ of `points` over `reference`'s.
fn ratios(points: &[[f64; 3]], normals: Normals, reference: &[f64]) -> Vec<f64> {
    let options = PointCloudOptions {
        normals,
        ..Default::default()
    };
    let lap = laplacian(points, &options, 1.0).unwrap();
    let values = smallest_eigenvalues(&lap, 51);
    (1..51).map(|i| values[i] / reference[i]).collect()
}

fn worst(ratios: &[f64]) -> f64 {
    ratios.iter().map(|r| (r - 1.0).abs()).fold(0.0, f64::max)
}

fn median(mut x: Vec<f64>) -> f64 {
    x.sort_by(f64::total_cmp);
    x[x.len() / 2]
}

#[test]
fn wolf0_and_centaur0_match_robust_laplacian_within_one_percent() {
    let Some(csv) = common::shared_file("reference/pointcloud/eigenvalues.csv") else {
        return;
    };
    let text = std::fs::read_to_string(csv).unwrap();
    for shape in ["wolf0", "centaur0"] {
        let Some(mesh) = common::tosca(shape) else {
            return;
        };
        let column = |c: usize| -> Vec<f64> {
            text.lines()
                .skip(1)
                .filter(|l| l.starts_with(&format!("{shape},")))
                .map(|l| l.split(',').nth(c).unwrap().parse().unwrap())
                .collect()
        };
        let (cloud, intrinsic) = (column(2), column(3));
        assert_eq!(cloud.len(), 51);
        // As the reference: points scaled to unit mesh area.
        let s = 1.0 / mesh.area().sqrt();
        let points: Vec<[f64; 3]> = mesh.positions.iter().map(|p| p.map(|x| x * s)).collect();
        // robust_laplacian's own normal fit: its eigenvalues.
        let same = ratios(&points, Normals::RobustLaplacian, &cloud);
        assert!(worst(&same) < 0.01, "{shape}: {same:?}");
        // The default fit does not depend on where the cloud is (up to rounding, which
        // may reorder neighbours at equal distances: 1.7e-4 on centaur0).
        let own = ratios(&points, Normals::Neighbourhood, &cloud);
        let moved: Vec<[f64; 3]> = points.iter().map(|p| [p[0] + 5.0, p[1], p[2]]).collect();
        let own_moved = ratios(&moved, Normals::Neighbourhood, &cloud);
        let shift = own
            .iter()
            .zip(&own_moved)
            .map(|(a, b)| (b / a - 1.0).abs())
            .fold(0.0, f64::max);
        assert!(
            shift < 1e-3,
            "{shape}: moving the cloud changes λ by {shift:e}"
        );
        let to_mesh = |r: &[f64]| {
            median(
                (0..50)
                    .map(|i| r[i] * cloud[i + 1] / intrinsic[i + 1])
                    .collect(),
            )
        };
        // The default normals bring the cloud's spectrum nearer the mesh's than
        // robust_laplacian's own fit does (median ratio to the mesh's λ, measured
        // 2026-12-22: wolf0 0.937 against 0.920, centaur0 1.001 against 0.963).
        let (theirs, ours) = (to_mesh(&same), to_mesh(&own));
        assert!(
            (ours - 1.0).abs() < (theirs - 1.0).abs(),
            "{shape}: {ours} vs {theirs}"
        );
        let measured = if shape == "wolf0" {
            (0.920, 0.937)
        } else {
            (0.963, 1.001)
        };
        assert!(
            (theirs / measured.0 - 1.0).abs() < 0.005,
            "{shape}: {theirs}"
        );
        assert!((ours / measured.1 - 1.0).abs() < 0.005, "{shape}: {ours}");
        eprintln!(
            "{shape}: λ1..50 / robust_laplacian: its normals worst {:.3} %, ours worst {:.1} %; \
             median over the mesh's: robust_laplacian {:.3}, its normals {:.3}, ours {:.3}; \
             ours moved by 5: {shift:.1e}",
            100.0 * worst(&same),
            100.0 * worst(&own),
            median((1..51).map(|i| cloud[i] / intrinsic[i]).collect()),
            to_mesh(&same),
            to_mesh(&own),
        );
    }
}

#[test]
fn taco_spectrum_reads_a_cloud_without_faces() {
    let dir = tempfile::tempdir().unwrap();
    let sphere = taco::synth::icosphere(4, 1.0);
    let mut off = format!("OFF\n{} 0 0\n", sphere.n_vertices());
    for p in &sphere.positions {
        off += &format!("{} {} {}\n", p[0], p[1], p[2]);
    }
    let file = dir.path().join("cloud.off");
    std::fs::write(&file, off).unwrap();
    let o = common::run_ok(common::taco().arg("spectrum").arg(&file).args([
        "-k",
        "4",
        "--point-cloud",
    ]));
    let values: Vec<f64> = String::from_utf8(o.stdout)
        .unwrap()
        .lines()
        .map(|l| l.parse().unwrap())
        .collect();
    // Unit mass: λ₁ = 2 × the area 4π.
    let exact = 8.0 * std::f64::consts::PI;
    assert_eq!(values.len(), 4);
    assert!((values[1] / exact - 1.0).abs() < 0.01, "{values:?}");
    // A mesh command needs faces; --mass is the mesh Laplacian's.
    let o = common::taco().arg("spectrum").arg(&file).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(
        common::stderr(&o).contains("cloud.off: no faces (a point cloud? --point-cloud"),
        "{}",
        common::stderr(&o)
    );
    let o = common::taco()
        .arg("spectrum")
        .arg(&file)
        .args(["--point-cloud", "--mass", "consistent"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
}
