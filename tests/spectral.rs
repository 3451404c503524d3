//! Spectra: the cotangent Laplacian's eigenpairs against analytic values on the sphere and
//! scipy's reference eigenvalues on TOSCA (originals and taco remeshes), and `taco spectrum`.

mod common;

use std::collections::BTreeMap;

use taco::io::read_mesh;
use taco::spectral::{EigenSettings, Eigenbasis, Laplacian, MassKind};

fn eigenvalues(mesh: &taco::Mesh, area_scale: f64, k: usize) -> Eigenbasis {
    let lap = Laplacian::new(mesh, MassKind::Lumped, area_scale);
    let settings = EigenSettings {
        k,
        ..Default::default()
    };
    Eigenbasis::compute(&lap, &settings).unwrap()
}

#[test]
fn unit_sphere_spectrum_is_l_times_l_plus_1_and_converges() {
    // l = 0…5: 36 eigenvalues, l(l+1) with multiplicity 2l+1 (raw units: radius 1).
    let mut previous_error = f64::INFINITY;
    for level in [3, 4, 5] {
        let sphere = taco::synth::icosphere(level, 1.0);
        let b = eigenvalues(&sphere, 1.0, 36);
        let mut start = 0;
        let mut worst = 0.0f64;
        for l in 0..=5usize {
            let exact = (l * (l + 1)) as f64;
            for i in start..start + 2 * l + 1 {
                let e = if l == 0 {
                    b.values[i].abs()
                } else {
                    (b.values[i] / exact - 1.0).abs()
                };
                worst = worst.max(e);
            }
            start += 2 * l + 1;
        }
        assert!(
            b.checks.orthonormality_error < 1e-10 && b.checks.relative_residual < 1e-9,
            "{:?}",
            b.checks
        );
        // Discretisation error, shrinking by about 4x per level (level 5: 0.28 %).
        eprintln!("icosphere level {level}: max relative error {worst:.2e}");
        assert!(
            worst < previous_error / 3.0,
            "level {level}: {worst} vs {previous_error}"
        );
        if level == 5 {
            assert!(worst < 3e-3, "level 5: {worst}");
        }
        previous_error = worst;
    }
}

/// `eigenvalues_lumped.csv`: (name, mesh) → λ₀…λ₁₀₀ at unit area.
fn reference() -> Option<BTreeMap<(String, String), Vec<f64>>> {
    common::reference_eigenvalues("eigenvalues_lumped.csv")
}

fn assert_matches(name: &str, ours: &[f64], theirs: &[f64]) {
    assert_eq!(ours.len(), 101);
    let worst = (1..101)
        .map(|i| (ours[i] / theirs[i] - 1.0).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-8, "{name}: λ₁…λ₁₀₀ off by {worst:e} relative");
    assert_eq!(ours[0], 0.0, "{name}: λ₀ clamped");
}

#[test]
fn wolf_and_centaur_match_scipy_originals_and_remeshes() {
    let (Some(tosca), Some(reference)) = (common::tosca_dir(), reference()) else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let r = common::build(
        &tosca,
        &out,
        &["--only", "^(wolf|centaur)", "--pairs", "none"],
    );
    assert!(r.status.success(), "{}", common::stderr(&r));
    let names: Vec<String> = (0..3)
        .map(|i| format!("wolf{i}"))
        .chain((0..6).map(|i| format!("centaur{i}")))
        .collect();
    for name in &names {
        let orig = read_mesh(&tosca.join(format!("{name}.off.gz"))).unwrap();
        let remesh = read_mesh(&out.join(format!("shapes/{name}.off"))).unwrap();
        let scale = 1.0 / orig.area();
        for (mesh, label) in [(&orig, "orig"), (&remesh, "remesh")] {
            let b = eigenvalues(mesh, scale, 101);
            assert!(
                b.checks.orthonormality_error <= 1e-8 && b.checks.relative_residual <= 1e-9,
                "{name} {label}: {:?}",
                b.checks
            );
            assert_matches(
                &format!("{name} {label}"),
                &b.values,
                &reference[&(name.clone(), label.to_string())],
            );
        }
    }
}

#[test]
fn spectrum_command_prints_and_writes_numpy_files() {
    let Some(wolf) = common::shared_file("data/tosca/wolf0.off.gz") else {
        return;
    };
    let Some(reference) = reference() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let npz = dir.path().join("wolf0.npz");
    let out = common::run_ok(
        common::taco()
            .arg("spectrum")
            .arg(&wolf)
            .arg("-o")
            .arg(&npz),
    );
    let printed: Vec<f64> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| l.parse().unwrap())
        .collect();
    assert_matches(
        "wolf0 (taco spectrum)",
        &printed,
        &reference[&("wolf0".to_string(), "orig".to_string())],
    );
    let basis = Eigenbasis::from_npz(&std::fs::read(&npz).unwrap()).unwrap();
    assert_eq!(basis.values, printed);
    assert_eq!((basis.n(), basis.k()), (4344, 101));
    let mass: f64 = basis.mass.row_sums().iter().sum();
    assert!((mass - 1.0).abs() < 1e-12, "unit area: total mass {mass}");
    // The same eigenbasis twice: same bytes.
    let again = dir.path().join("again.npz");
    common::run_ok(
        common::taco()
            .arg("-q")
            .arg("spectrum")
            .arg(&wolf)
            .arg("-o")
            .arg(&again),
    );
    assert!(std::fs::read(&npz).unwrap() == std::fs::read(&again).unwrap());
    // .npy: the eigenvectors alone.
    let npy = dir.path().join("wolf0.npy");
    common::run_ok(
        common::taco()
            .args(["-q", "spectrum", "-k", "20"])
            .arg(&wolf)
            .arg("-o")
            .arg(&npy),
    );
    let bytes = std::fs::read(&npy).unwrap();
    let file = npyz::NpyFile::new(&bytes[..]).unwrap();
    assert_eq!(file.shape(), &[4344, 20]);
    // A bad mesh: exit 1, named.
    let bad = dir.path().join("bad.off");
    std::fs::write(&bad, "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 9\n").unwrap();
    let r = common::taco().arg("spectrum").arg(&bad).output().unwrap();
    assert_eq!(r.status.code(), Some(1));
    assert!(
        common::stderr(&r).contains("bad.off:6:"),
        "{}",
        common::stderr(&r)
    );
}
