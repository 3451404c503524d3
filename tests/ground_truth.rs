//! Ground truth is earned: identity only for classes whose originals share their triangle
//! arrays, explicit `.vts` correspondences otherwise; nothing stale survives a rebuild.

mod common;

use common::{build, read_map, stderr, tree, write_finger_class};

use std::path::Path;

use taco::io::{read_mesh, write_mesh};
use taco::manifest::{ClassGroundTruth, Manifest};
use taco::mesh::{dot, sub};
use taco::Mesh;

/// A permutation of 0..n that we know: vertex i of the shuffled mesh is vertex
/// `perm[i]` of the original (a fixed stride walk, co-prime to n).
fn permutation(n: usize) -> Vec<u32> {
    let stride = (1..)
        .map(|k| 7919 * k + 1)
        .find(|s| gcd(*s, n) == 1)
        .unwrap();
    (0..n).map(|i| ((i * stride + 13) % n) as u32).collect()
}

fn gcd(a: usize, b: usize) -> usize {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

/// Same positions, permuted; faces re-indexed: the same surface, another vertex order.
fn shuffled(m: &Mesh, perm: &[u32]) -> Mesh {
    let mut inverse = vec![0u32; perm.len()];
    for (i, &p) in perm.iter().enumerate() {
        inverse[p as usize] = i as u32;
    }
    Mesh::new(
        perm.iter().map(|&p| m.positions[p as usize]).collect(),
        m.triangles
            .iter()
            .map(|t| t.map(|v| inverse[v as usize]))
            .collect(),
    )
}

fn nearest(points: &[[f64; 3]], q: [f64; 3]) -> u32 {
    let d = |p: &[f64; 3]| dot(sub(*p, q), sub(*p, q));
    (0..points.len())
        .min_by(|&a, &b| d(&points[a]).total_cmp(&d(&points[b])).then(a.cmp(&b)))
        .unwrap() as u32
}

#[test]
fn a_shuffled_pose_is_refused_unless_vts_gives_its_correspondence() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in");
    let class = write_finger_class(&input);
    // A second class that must build whatever happens to the first.
    for (i, r) in [1.0, 1.2].iter().enumerate() {
        let mut ball = taco::synth::icosphere(3, 1.0);
        ball.positions.iter_mut().for_each(|p| p[0] *= r);
        write_mesh(&input.join(format!("ball{i}.off")), &ball).unwrap();
    }
    let original = &class[3].1;
    let perm = permutation(original.n_vertices());
    write_mesh(&input.join("finger3.off"), &shuffled(original, &perm)).unwrap();

    let out = dir.path().join("out");
    let r = build(&input, &out, &[]);
    assert_eq!(r.status.code(), Some(1), "{}", stderr(&r));
    let err = stderr(&r);
    assert!(
        err.contains("class 'finger'")
            && err.contains("finger3 does not share the triangulation of finger0")
            && err.contains("first difference at face 0"),
        "{err}"
    );
    let m = Manifest::read(&out).unwrap();
    let finger = m.classes.iter().find(|c| c.name == "finger").unwrap();
    assert_eq!(finger.ground_truth, ClassGroundTruth::Refused);
    assert_eq!(finger.pairs, 0);
    assert!(!out.join("pairs/finger0").exists() && !out.join("vts/finger0.vts").exists());
    assert!(out.join("pairs/ball0/ball1.txt").exists() && out.join("vts/ball1.vts").exists());
    assert_eq!(m.failures.len(), 1);
    assert_eq!(m.failures[0].name, "finger");

    // With .vts files (template = the unshuffled vertex order) the class builds.
    let vts = dir.path().join("vts");
    std::fs::create_dir(&vts).unwrap();
    for (name, mesh) in &class {
        let text: String = if name == "finger3" {
            // Template point t is vertex t of the unshuffled pose = vertex inverse[t] here.
            let mut inverse = vec![0u32; perm.len()];
            for (i, &p) in perm.iter().enumerate() {
                inverse[p as usize] = i as u32;
            }
            inverse.iter().map(|v| format!("{}\n", v + 1)).collect()
        } else {
            (1..=mesh.n_vertices()).map(|v| format!("{v}\n")).collect()
        };
        std::fs::write(vts.join(format!("{name}.vts")), text).unwrap();
    }
    let r = build(&input, &out, &["--vts", vts.to_str().unwrap()]);
    assert!(r.status.success(), "{}", stderr(&r));
    let m = Manifest::read(&out).unwrap();
    let finger = m.classes.iter().find(|c| c.name == "finger").unwrap();
    match &finger.ground_truth {
        ClassGroundTruth::Vts {
            template_points,
            inputs,
        } => {
            assert_eq!(*template_points, original.n_vertices());
            assert_eq!(inputs.len(), 5);
        }
        g => panic!("finger: {g:?}"),
    }
    assert_eq!(finger.pairs, 0);
    assert!(
        !out.join("pairs/finger0").exists(),
        "no pairs for a vts class"
    );
    let ball = m.classes.iter().find(|c| c.name == "ball").unwrap();
    assert_eq!(
        (&ball.ground_truth, ball.pairs),
        (&ClassGroundTruth::Identity, 2)
    );
    // Independently: template point t of every pose lies at the unshuffled pose's vertex t;
    // its image in the remesh is the remesh vertex nearest to that position.
    for (name, mesh) in &class {
        let remesh = read_mesh(&out.join(format!("shapes/{name}.off"))).unwrap();
        let got = read_map(&out.join(format!("vts/{name}.vts")));
        assert_eq!(got.len(), mesh.n_vertices());
        for (t, &v) in got.iter().enumerate().step_by(7) {
            let want = nearest(&remesh.positions, mesh.positions[t]) + 1;
            assert_eq!(v, want, "{name}: template point {t}");
        }
    }
    // A class with some shapes lacking a .vts is refused, naming them.
    std::fs::remove_file(vts.join("finger4.vts")).unwrap();
    let r = build(&input, &out, &["--vts", vts.to_str().unwrap()]);
    assert_eq!(r.status.code(), Some(1));
    assert!(
        stderr(&r).contains("class 'finger': no .vts file for finger4"),
        "{}",
        stderr(&r)
    );
    assert!(
        !out.join("vts/finger0.vts").exists(),
        "a refused class keeps no vts/"
    );
    // Malformed .vts files are named with their line.
    let n = original.n_vertices();
    std::fs::write(vts.join("finger4.vts"), format!("1\n2\n{}\n", n + 1)).unwrap();
    let r = build(&input, &out, &["--vts", vts.to_str().unwrap()]);
    assert_eq!(r.status.code(), Some(1));
    let e = stderr(&r);
    assert!(
        e.contains(&format!("finger4.vts:3: vertex {} out of range", n + 1)),
        "{e}"
    );
    std::fs::write(vts.join("finger4.vts"), "1\ntwo\n").unwrap();
    let e = stderr(&build(&input, &out, &["--vts", vts.to_str().unwrap()]));
    assert!(
        e.contains("finger4.vts:2: 'two' is not a 1-based vertex index"),
        "{e}"
    );
    std::fs::write(vts.join("finger4.vts"), "1\n2\n").unwrap();
    let e = stderr(&build(&input, &out, &["--vts", vts.to_str().unwrap()]));
    assert!(
        e.contains("finger4.vts:3: 2 template points, but finger0.vts of the same class has"),
        "{e}"
    );
}

#[test]
fn identity_vts_of_every_tosca_shape_is_one_plus_from_orig() {
    let Some(tosca) = common::tosca_dir() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let r = build(&tosca, &out, &["--pairs", "none"]);
    assert!(r.status.success(), "{}", stderr(&r));
    let m = Manifest::read(&out).unwrap();
    assert_eq!(m.shapes.len(), 76);
    assert_eq!(m.vts.len(), 76);
    // 14 TOSCA poses wind some faces the other way round; connectivity is still shared.
    assert!(m
        .classes
        .iter()
        .all(|c| c.ground_truth == ClassGroundTruth::Identity));
    for s in &m.shapes {
        let vts = read_map(&out.join(format!("vts/{}.vts", s.name)));
        let from = read_map(&out.join(format!("maps/{}.from_orig.txt", s.name)));
        assert_eq!(vts.len(), s.vertices, "{}", s.name);
        assert!(
            vts.iter().zip(&from).all(|(v, f)| *v == f + 1),
            "{}",
            s.name
        );
    }
    assert!(!out.join("pairs").exists(), "--pairs none writes no pairs");
    assert_eq!(m.pairs.len(), 0);
}

#[test]
fn a_rebuild_leaves_exactly_the_files_of_its_manifest() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in");
    write_finger_class(&input);
    let out = dir.path().join("out");
    let listed = |out: &Path| -> Vec<String> {
        let m = Manifest::read(out).unwrap();
        let mut v: Vec<String> = m.files().map(|(p, _)| p.clone()).collect();
        v.sort();
        v
    };
    let present = |out: &Path| -> Vec<String> {
        tree(out)
            .keys()
            .map(|p| p.to_string_lossy().into_owned())
            .filter(|p| !p.starts_with("report"))
            .collect()
    };
    assert!(build(&input, &out, &[]).status.success());
    assert_eq!(present(&out).len(), 5 * 4 + 20);
    assert_eq!(present(&out), listed(&out));
    // Every digest in the manifest is that of the file.
    let m = Manifest::read(&out).unwrap();
    for (p, sha) in m.files() {
        assert_eq!(
            &taco::io::sha256_hex(&std::fs::read(out.join(p)).unwrap()),
            sha,
            "{p}"
        );
    }

    // A shape removed from the input: nothing of it is left.
    std::fs::remove_file(input.join("finger4.off")).unwrap();
    let r = build(&input, &out, &[]);
    assert!(r.status.success(), "{}", stderr(&r));
    assert!(present(&out).iter().all(|p| !p.contains("finger4")));
    assert_eq!(present(&out).len(), 4 * 4 + 12);
    assert_eq!(present(&out), listed(&out));

    // --only: the shapes left out are removed too.
    let r = build(&input, &out, &["--only", "finger[01]"]);
    assert!(r.status.success());
    assert_eq!(present(&out).len(), 2 * 4 + 2);
    assert_eq!(present(&out), listed(&out));

    // --pairs none: no pair file, no pairs folder.
    let r = build(&input, &out, &["--pairs", "none"]);
    assert!(r.status.success());
    assert!(!out.join("pairs").exists());
    assert_eq!(present(&out).len(), 4 * 4);
    assert_eq!(present(&out), listed(&out));
}

#[test]
fn reuse_needs_the_same_source_fingerprint() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in");
    write_finger_class(&input);
    let out = dir.path().join("out");
    let summary = |r: &std::process::Output| String::from_utf8_lossy(&r.stdout).into_owned();
    let run = || {
        common::taco()
            .arg("build")
            .arg(&input)
            .arg("-o")
            .arg(&out)
            .output()
            .unwrap()
    };
    assert!(summary(&run()).contains("(5 built, 0 reused)"));
    assert!(summary(&run()).contains("(0 built, 5 reused)"));
    let m = Manifest::read(&out).unwrap();
    assert_eq!(m.versions, taco::versions());
    assert_eq!(m.versions.source.len(), 64);
    // Outputs of other code are not trusted: they are rebuilt.
    let text = std::fs::read_to_string(out.join("manifest.json")).unwrap();
    let other = text.replace(&m.versions.source, &"0".repeat(64));
    assert_ne!(text, other);
    std::fs::write(out.join("manifest.json"), other).unwrap();
    assert!(summary(&run()).contains("(5 built, 0 reused)"));
}

#[test]
fn a_failed_pair_write_is_a_failure_not_an_abort() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in");
    write_finger_class(&input);
    let out = dir.path().join("out");
    // A file where the folder of finger0's pairs must go: its pair writes fail.
    std::fs::create_dir_all(out.join("pairs")).unwrap();
    std::fs::write(out.join("pairs/finger0"), "in the way").unwrap();
    let r = build(&input, &out, &[]);
    assert_eq!(r.status.code(), Some(1), "{}", stderr(&r));
    let m = Manifest::read(&out).unwrap();
    let failed: Vec<&str> = m.failures.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(
        failed,
        [
            "pair finger0/finger1",
            "pair finger0/finger2",
            "pair finger0/finger3",
            "pair finger0/finger4"
        ]
    );
    assert!(m.failures[0].error.contains("cannot create folder"));
    // The other pairs are written and listed; the obstacle, listed nowhere, is gone.
    assert_eq!(m.pairs.len(), 16);
    assert!(out.join("pairs/finger1/finger0.txt").exists());
    assert!(!out.join("pairs/finger0").exists());
    // The next run writes them.
    assert!(build(&input, &out, &[]).status.success());
    assert_eq!(Manifest::read(&out).unwrap().pairs.len(), 20);
}
