//! The golden digests of the whole pipeline on wolf + centaur (`tests/pipeline.rs`), and
//! the normalisation that makes two runs comparable (timings and source fingerprints out).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::{strip_fields, tree};
use serde_json::Value;

pub const GOLDEN: &str = "tests/golden/wolf_centaur.sha256";

/// The pairs matched: wolf's three and centaur0 → centaur1, both datasets.
pub const ONLY: &str = "^(wolf[0-9]|centaur[01])$";

fn sha256(bytes: &[u8]) -> String {
    taco::io::sha256_hex(bytes)
}

fn json(bytes: &[u8]) -> Value {
    serde_json::from_slice(bytes).expect("JSON")
}

/// Sets `value.seconds` of every match record to 0 (the key stays valid: it does not
/// cover the seconds).
pub fn zero_match_seconds(out: &Path) {
    for (rel, bytes) in tree(&out.join("matches")) {
        if rel.extension().is_some_and(|e| e == "json") {
            let mut v = json(&bytes);
            v["value"]["seconds"] = Value::from(0.0);
            let path = out.join("matches").join(rel);
            std::fs::write(path, serde_json::to_vec(&v).unwrap()).unwrap();
        }
    }
}

/// (relative path → sha256) of the compared files, normalised as the module says.
pub fn digests(out: &Path) -> BTreeMap<PathBuf, String> {
    let mut d = BTreeMap::new();
    for (rel, bytes) in tree(out) {
        if rel.starts_with("cache") {
            continue;
        }
        let bytes = if rel.starts_with("matches") && rel.extension().is_some_and(|e| e == "json") {
            let mut v = json(&bytes);
            strip_fields(&mut v, &["key"]);
            serde_json::to_vec(&v).unwrap()
        } else {
            bytes
        };
        d.insert(rel, sha256(&bytes));
    }
    let mut manifest = json(&std::fs::read(out.join("manifest.json")).unwrap());
    strip_fields(&mut manifest, &["seconds", "versions"]);
    d.insert(
        PathBuf::from("manifest.json"),
        sha256(&serde_json::to_vec(&manifest).unwrap()),
    );
    d
}

pub fn read_golden(path: &Path) -> BTreeMap<PathBuf, String> {
    std::fs::read_to_string(path)
        .unwrap_or_default()
        .lines()
        .filter_map(|l| l.split_once("  "))
        .map(|(sha, p)| (PathBuf::from(p), sha.to_string()))
        .collect()
}

/// The golden file's path.
pub fn golden_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(GOLDEN)
}

/// The files whose digests differ between `expected` and `actual`, with how.
pub fn differing(
    expected: &BTreeMap<PathBuf, String>,
    actual: &BTreeMap<PathBuf, String>,
) -> Vec<String> {
    expected
        .keys()
        .chain(actual.keys())
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .filter(|p| expected.get(*p) != actual.get(*p))
        .map(|p| {
            let state = match (expected.contains_key(p), actual.contains_key(p)) {
                (true, false) => "missing",
                (false, true) => "new",
                _ => "differs",
            };
            format!("  {} ({state})", p.display())
        })
        .collect()
}
