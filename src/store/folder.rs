//! A build folder as the pair stages (`taco match`, `taco bench`) read it: its manifest and
//! shape records, the same-class pairs of the identity classes, both datasets (TOSCA = the
//! originals, TACO = the remeshes), their meshes and the ground truth of every pair. Every
//! file is checked against the manifest's sha256 before it is used.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use regex_lite::Regex;
use serde::{Deserialize, Serialize};

use super::{verified_map, verify};
use crate::io::read_mesh;
use crate::manifest::{ClassGroundTruth, Manifest, ShapeRecord};
use crate::mesh::Mesh;

/// TOSCA (the originals, identity ground truth) or TACO (the remeshes, `pairs/`).
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "kebab-case")]
pub enum Dataset {
    Tosca,
    Taco,
}

impl Dataset {
    pub fn name(self) -> &'static str {
        match self {
            Dataset::Tosca => "tosca",
            Dataset::Taco => "taco",
        }
    }
}

/// `(prefix, trailing number)`: `cat9` before `cat10`.
pub fn numeric_order(name: &str) -> (&str, u64, &str) {
    let digits = name.len() - name.trim_end_matches(|c: char| c.is_ascii_digit()).len();
    let (prefix, number) = name.split_at(name.len() - digits);
    (prefix, number.parse().unwrap_or(0), name)
}

/// One pair to match: source A, target B, of one class.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Pair {
    pub class: String,
    pub source: String,
    pub target: String,
}

impl Pair {
    /// `A/B`, the pair's path inside a dataset folder.
    pub fn path(&self) -> String {
        format!("{}/{}", self.source, self.target)
    }
}

/// A build folder, opened: its manifest read, its originals' folder found.
pub struct BuildFolder {
    pub out: PathBuf,
    pub input: PathBuf,
    pub manifest: Manifest,
    records: BTreeMap<String, ShapeRecord>,
}

impl BuildFolder {
    pub fn open(out: &Path, input: Option<&Path>) -> Result<BuildFolder> {
        let manifest = Manifest::read(out)?;
        let input = input
            .map(Path::to_path_buf)
            .unwrap_or_else(|| manifest.input_dir(out));
        if !input.is_dir() {
            bail!(
                "the originals' folder {} does not exist (moved since the build? give it with --input DIR)",
                input.display()
            );
        }
        let records = manifest
            .shapes
            .iter()
            .map(|s| (s.name.clone(), s.clone()))
            .collect();
        Ok(BuildFolder {
            out: out.to_path_buf(),
            input,
            manifest,
            records,
        })
    }

    pub fn record(&self, name: &str) -> Result<&ShapeRecord> {
        self.records
            .get(name)
            .with_context(|| format!("{name}: not a shape of this build"))
    }

    /// The same-class pairs of the identity classes whose shapes both match `only` (all
    /// when `None`), classes in name order, A before B in numeric order (`cat9` → `cat10`);
    /// with `both_directions` also B → A.
    pub fn pairs(&self, only: Option<&Regex>, both_directions: bool) -> Vec<Pair> {
        let mut out = Vec::new();
        for c in &self.manifest.classes {
            if c.ground_truth != ClassGroundTruth::Identity {
                continue;
            }
            let mut names: Vec<&String> = c
                .shapes
                .iter()
                .filter(|n| self.records.contains_key(n.as_str()))
                .filter(|n| only.map_or(true, |re| re.is_match(n)))
                .collect();
            names.sort_by_key(|n| numeric_order(n));
            for (i, a) in names.iter().enumerate() {
                for (j, b) in names.iter().enumerate() {
                    if i < j || (both_directions && i > j) {
                        out.push(Pair {
                            class: c.name.clone(),
                            source: a.to_string(),
                            target: b.to_string(),
                        });
                    }
                }
            }
        }
        out
    }

    /// Path and sha256 of a shape's mesh in `dataset` as the methods get it (on TACO the
    /// track's data where the build wrote one, [`ShapeRecord::data_path`]), checked
    /// against the manifest.
    pub fn mesh_file(&self, dataset: Dataset, name: &str) -> Result<(PathBuf, String)> {
        self.verified_file(dataset, name, ShapeRecord::data_path)
    }

    pub fn mesh(&self, dataset: Dataset, name: &str) -> Result<Mesh> {
        let (p, _) = self.mesh_file(dataset, name)?;
        Ok(read_mesh(&p)?)
    }

    /// Path and sha256 of the surface a shape's geodesics are measured on in `dataset`:
    /// the original, or on TACO the clean remesh (which a track's data came from).
    pub fn surface_file(&self, dataset: Dataset, name: &str) -> Result<(PathBuf, String)> {
        self.verified_file(dataset, name, ShapeRecord::remesh_path)
    }

    /// [`Self::surface_file`], read.
    pub fn surface(&self, dataset: Dataset, name: &str) -> Result<Mesh> {
        let (p, _) = self.surface_file(dataset, name)?;
        Ok(read_mesh(&p)?)
    }

    /// The original, or on TACO the output `taco_file` names, checked against its digest.
    fn verified_file(
        &self,
        dataset: Dataset,
        name: &str,
        taco_file: fn(&ShapeRecord) -> String,
    ) -> Result<(PathBuf, String)> {
        let r = self.record(name)?;
        let (path, sha) = match dataset {
            Dataset::Tosca => (self.input.join(&r.input), Some(&r.input_sha256)),
            Dataset::Taco => {
                let rel = taco_file(r);
                (self.out.join(&rel), r.outputs.get(&rel))
            }
        };
        let what = match dataset {
            Dataset::Tosca => "original",
            Dataset::Taco => "remesh",
        };
        let sha = verify(&path, sha, what)?;
        Ok((path, sha))
    }

    /// Vertex count of a shape in `dataset`.
    pub fn vertices(&self, dataset: Dataset, name: &str) -> Result<usize> {
        let r = self.record(name)?;
        Ok(match dataset {
            Dataset::Tosca => r.vertices,
            Dataset::Taco => r.remesh_vertices,
        })
    }

    /// π_MM̂ of a shape (per original vertex, its nearest remesh vertex).
    pub fn from_orig(&self, name: &str) -> Result<Vec<u32>> {
        let r = self.record(name)?;
        let rel = format!("maps/{name}.from_orig.txt");
        let (map, _) = self.read_map(&rel, r.outputs.get(&rel), r.vertices, r.remesh_vertices)?;
        Ok(map)
    }

    fn read_map(
        &self,
        rel: &str,
        sha: Option<&String>,
        len: usize,
        bound: usize,
    ) -> Result<(Vec<u32>, String)> {
        let path = self.out.join(rel);
        verified_map(&path, sha, len, bound)
    }

    /// The ground truth G of a pair (per vertex of A, its true image on B) and a digest of
    /// it: the identity on TOSCA, `pairs/A/B.txt` on TACO.
    pub fn ground_truth(&self, dataset: Dataset, pair: &Pair) -> Result<(Vec<u32>, String)> {
        let n_a = self.vertices(dataset, &pair.source)?;
        let n_b = self.vertices(dataset, &pair.target)?;
        match dataset {
            Dataset::Tosca => {
                if n_a != n_b {
                    bail!("{}: the poses differ in vertex count", pair.path());
                }
                Ok(((0..n_a as u32).collect(), format!("identity {n_a}")))
            }
            Dataset::Taco => {
                if !self.manifest.pairs_written {
                    bail!(
                        "this build has no pairs/ (built with --pairs none): rebuild to match TACO"
                    );
                }
                let rel = format!("pairs/{}.txt", pair.path());
                self.read_map(&rel, self.manifest.pairs.get(&rel), n_a, n_b)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numeric_order_sorts_trailing_numbers() {
        let mut v = vec!["cat10", "cat2", "cat0", "dog1", "cat"];
        v.sort_by_key(|n| numeric_order(n));
        assert_eq!(v, ["cat", "cat0", "cat2", "cat10", "dog1"]);
    }
}
