//! The cache of keyed records, `OUT/cache/`: one JSON file per computed item,
//! `{"key": …, "value": …}`, where the key is a digest of everything the value depends on
//! (input digests, parameters, the source fingerprint). A value is reused only under the
//! same key, so rerunning `taco eval` recomputes exactly what is missing or stale, and an
//! interrupted run loses at most the items in progress (every file is written atomically).
//! Large companions (eigenbases, `.npz`) sit next to their JSON, which records their sha256.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::io::sha256_hex;
use crate::io::write_atomic;

pub struct Cache {
    dir: PathBuf,
}

#[derive(Serialize, Deserialize)]
struct Entry<T> {
    key: String,
    value: T,
}

/// The digest of the parts a cached value depends on.
pub fn key(parts: &[&str]) -> String {
    sha256_hex(parts.join("\n").as_bytes())
}

impl Cache {
    pub fn new(out: &Path) -> Cache {
        Cache {
            dir: out.join("cache"),
        }
    }

    /// A cache rooted at `dir` itself (records kept beside other outputs).
    pub fn new_at(dir: &Path) -> Cache {
        Cache {
            dir: dir.to_path_buf(),
        }
    }

    /// Path of a cache file, `rel` relative to `OUT/cache`.
    pub fn path(&self, rel: &str) -> PathBuf {
        self.dir.join(rel)
    }

    /// The value stored at `rel` under `key`, if any.
    pub fn get<T: DeserializeOwned>(&self, rel: &str, key: &str) -> Option<T> {
        let bytes = std::fs::read(self.path(rel)).ok()?;
        let e: Entry<T> = serde_json::from_slice(&bytes).ok()?;
        (e.key == key).then_some(e.value)
    }

    /// The value stored at `rel` under whatever key (for reading another stage's records).
    pub fn value<T: DeserializeOwned>(&self, rel: &str) -> Option<T> {
        let bytes = std::fs::read(self.path(rel)).ok()?;
        serde_json::from_slice::<Entry<T>>(&bytes)
            .ok()
            .map(|e| e.value)
    }

    /// Writes a large companion of a record (`rel` relative to `OUT/cache`) and returns
    /// its sha256, for the record to keep.
    pub fn write_companion(&self, rel: &str, bytes: &[u8]) -> Result<String> {
        write_atomic(&self.path(rel), bytes)?;
        Ok(sha256_hex(bytes))
    }

    /// Reads a companion back, checking it against the digest its record kept.
    pub fn read_companion(&self, rel: &str, sha256: &str) -> Result<Vec<u8>> {
        let path = self.path(rel);
        let bytes =
            std::fs::read(&path).with_context(|| format!("{}: cannot read", path.display()))?;
        if sha256_hex(&bytes) != sha256 {
            anyhow::bail!(
                "{}: changed since it was computed (sha256 differs)",
                path.display()
            );
        }
        Ok(bytes)
    }

    /// Stores `value` at `rel` under `key`.
    pub fn put<T: Serialize>(&self, rel: &str, key: &str, value: &T) -> Result<()> {
        let mut bytes = serde_json::to_vec(&Entry {
            key: key.to_string(),
            value,
        })?;
        bytes.push(b'\n');
        write_atomic(&self.path(rel), &bytes)
            .with_context(|| format!("cannot write the cache entry {rel}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_come_back_only_under_their_key() {
        let dir = tempfile::tempdir().unwrap();
        let c = Cache::new(dir.path());
        let k = key(&["a", "b"]);
        c.put("x/y.json", &k, &vec![1.5, 2.5]).unwrap();
        assert_eq!(c.get::<Vec<f64>>("x/y.json", &k), Some(vec![1.5, 2.5]));
        assert_eq!(c.get::<Vec<f64>>("x/y.json", &key(&["a", "c"])), None);
        assert_eq!(c.get::<Vec<f64>>("x/z.json", &k), None);
        assert_ne!(key(&["ab", "c"]), key(&["a", "bc"]));
    }
}
