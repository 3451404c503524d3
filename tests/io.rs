//! Mesh readers: every format, and bad input as clear errors (never a panic).

mod common;

use std::io::Write;
use std::path::{Path, PathBuf};

use proptest::prelude::*;
use taco::io::{read_mesh, write_mesh};

const GOOD_OFF: &str =
    "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

fn gz(bytes: &[u8]) -> Vec<u8> {
    let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    e.write_all(bytes).unwrap();
    e.finish().unwrap()
}

/// (file name, contents, expected line, words the message must contain)
fn malformed() -> Vec<(&'static str, Vec<u8>, Option<usize>, &'static str)> {
    vec![
        (
            "truncated.off",
            b"OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n".to_vec(),
            Some(7),
            "ends after 1 of 4 faces",
        ),
        (
            "counts.off",
            b"OFF\n5 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n".to_vec(),
            Some(6),
            "ends after 4 of 5 vertices",
        ),
        (
            "range.off",
            b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n".to_vec(),
            Some(6),
            "out of range",
        ),
        (
            "nan.off",
            b"OFF\n3 1 0\n0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n".to_vec(),
            Some(4),
            "non-finite",
        ),
        (
            "inf.off",
            b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 inf\n3 0 1 2\n".to_vec(),
            Some(5),
            "non-finite",
        ),
        (
            "garbage.off",
            b"OFF\n3 1 0\n0 0 0\n1 zero 0\n0 1 0\n3 0 1 2\n".to_vec(),
            Some(4),
            "'zero' is not a valid number",
        ),
        ("empty.off", b"".to_vec(), None, "empty file"),
        (
            "nofaces.off",
            b"OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n".to_vec(),
            Some(2),
            "empty mesh",
        ),
        (
            "absurd.off",
            b"OFF\n1000000000000 2000000000000 0\n0 0 0\n".to_vec(),
            Some(2),
            "cannot fit",
        ),
        (
            "random.off",
            (0..600u32)
                .map(|i| (i.wrapping_mul(2654435761) >> 13) as u8)
                .collect(),
            Some(1),
            "not text (invalid UTF-8)",
        ),
        (
            "magic.off",
            b"PLY\n3 1 0\n".to_vec(),
            Some(1),
            "not an OFF file",
        ),
        (
            "corrupt.off.gz",
            {
                let mut g = gz(GOOD_OFF.as_bytes());
                let n = g.len();
                g[n / 2] ^= 0xff;
                g[n / 2 + 1] ^= 0x55;
                g
            },
            None,
            "corrupt gzip",
        ),
        (
            "notgzip.off.gz",
            GOOD_OFF.as_bytes().to_vec(),
            None,
            "not gzip",
        ),
        (
            "bad.ply",
            b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n1\n".to_vec(),
            None,
            "PLY",
        ),
        (
            "bad.obj",
            b"v 0 0 0\nv 1 0\nf 1 2 3\n".to_vec(),
            None,
            "OBJ",
        ),
        (
            "range.obj",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n".to_vec(),
            None,
            "out of range",
        ),
        (
            "unknown.stl",
            b"solid x\n".to_vec(),
            None,
            "unknown mesh format",
        ),
    ]
}

#[test]
fn malformed_files_give_errors_naming_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    for (name, bytes, line, words) in malformed() {
        let p = write(dir.path(), name, &bytes);
        let e = read_mesh(&p).expect_err(name);
        let text = e.to_string();
        assert!(text.starts_with(&p.display().to_string()), "{name}: {text}");
        if line.is_some() {
            assert_eq!(e.line, line, "{name}: {text}");
        }
        assert!(text.contains(words), "{name}: '{text}' lacks '{words}'");
        assert!(!text.contains('\n'), "{name}: one line expected: {text}");
    }
}

#[test]
fn every_format_reads_the_same_mesh() {
    let dir = tempfile::tempdir().unwrap();
    let off = write(dir.path(), "t.off", GOOD_OFF.as_bytes());
    let mesh = read_mesh(&off).unwrap();
    assert_eq!((mesh.n_vertices(), mesh.n_faces()), (4, 4));
    let gzp = write(dir.path(), "t2.off.gz", &gz(GOOD_OFF.as_bytes()));
    assert_eq!(read_mesh(&gzp).unwrap(), mesh);
    for ext in ["obj", "ply"] {
        let p = dir.path().join(format!("t.{ext}"));
        write_mesh(&p, &mesh).unwrap();
        assert_eq!(read_mesh(&p).unwrap(), mesh, "{ext}");
        let z = write(
            dir.path(),
            &format!("z.{ext}.gz"),
            &gz(&std::fs::read(&p).unwrap()),
        );
        assert_eq!(read_mesh(&z).unwrap(), mesh, "{ext}.gz");
    }
    // TOSCA's own pair, 1-based.
    write(dir.path(), "pose.vert", b"0 0 0\n1 0 0\n0 1 0\n0 0 1\n");
    let tri = write(dir.path(), "pose.tri", b"1 3 2\n1 2 4\n1 4 3\n2 3 4\n");
    assert_eq!(read_mesh(&tri).unwrap(), mesh);
    assert_eq!(read_mesh(&dir.path().join("pose.vert")).unwrap(), mesh);
    write(dir.path(), "bad.vert", b"0 0 0\n1 0 0\n0 1 0\n");
    write(dir.path(), "bad.tri", b"1 2 3\n1 2 4\n");
    let e = read_mesh(&dir.path().join("bad.vert")).unwrap_err();
    assert!(e.path.ends_with("bad.tri") && e.line == Some(2), "{e}");
}

#[test]
fn tosca_reads_with_the_documented_counts() {
    for (name, v, f) in [
        ("wolf0", 4344, 8684),
        ("centaur0", 15768, 31532),
        ("cat0", 27894, 55712),
    ] {
        let Some(m) = common::tosca(name) else { return };
        assert_eq!((m.n_vertices(), m.n_faces()), (v, f), "{name}");
    }
}

fn check_no_panic(ext: &str, bytes: &[u8]) {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), &format!("fuzz.{ext}"), bytes);
    if let Ok(m) = read_mesh(&p) {
        // Anything accepted is a valid mesh.
        assert!(m.n_vertices() > 0 && m.n_faces() > 0);
        assert!(m
            .triangles
            .iter()
            .flatten()
            .all(|&v| (v as usize) < m.n_vertices()));
        assert!(m.positions.iter().flatten().all(|x| x.is_finite()));
    }
}

fn good_file(ext: &str) -> Vec<u8> {
    let dir = tempfile::tempdir().unwrap();
    let m = read_mesh(&write(dir.path(), "g.off", GOOD_OFF.as_bytes())).unwrap();
    let p = dir.path().join(format!("g.{ext}"));
    write_mesh(&p, &m).unwrap();
    std::fs::read(p).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn random_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..400), ext in prop::sample::select(vec!["off", "obj", "ply", "off.gz"])) {
        check_no_panic(ext, &bytes);
    }

    #[test]
    fn mutated_files_never_panic(ext in prop::sample::select(vec!["off", "obj", "ply"]),
                                 edits in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..8),
                                 cut in any::<prop::sample::Index>(), compress in any::<bool>()) {
        let mut bytes = good_file(ext);
        for (at, b) in edits {
            let i = at.index(bytes.len());
            bytes[i] = b;
        }
        bytes.truncate(cut.index(bytes.len() + 1).max(1));
        if compress {
            let mut g = gz(&bytes);
            let n = g.len();
            g[n - 1] ^= 1;
            check_no_panic(&format!("{ext}.gz"), &g);
        }
        check_no_panic(ext, &bytes);
    }

    #[test]
    fn mutated_tosca_pairs_never_panic(vert in "[0-9 .\\n-]{0,60}", tri in "[0-9 \\n]{0,40}") {
        let dir = tempfile::tempdir().unwrap();
        write(dir.path(), "p.vert", vert.as_bytes());
        write(dir.path(), "p.tri", tri.as_bytes());
        let _ = read_mesh(&dir.path().join("p.tri"));
    }
}
