//! A build folder as the pair stages (`taco match`, `taco bench`) read it: its manifest and
//! shape records, the same-class pairs of the identity classes, both datasets (TOSCA = the
//! originals, TACO = the remeshes), their meshes and the ground truth of every pair. Every
//! file is checked against the manifest's sha256 before it is used.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use regex_lite::Regex;
use serde::{Deserialize, Serialize};

use super::{verified_map, verify};
use crate::io::{read_mesh, read_points};
use crate::manifest::{from_remesh_path, to_remesh_path, ClassGroundTruth, Manifest, ShapeRecord};
use crate::mesh::Mesh;

/// TOSCA (the originals, identity ground truth), TACO (the remeshes, `pairs/`), MIXED:
/// pairs from an original A to a remesh B̂, the cross-connectivity case (ground truth
/// π_BB̂ ∘ π_AB, `maps/B.from_orig.txt`, as TOSCA's poses share vertices), or PARTIAL (on
/// the `partial` track): pairs from the part Ã of A's remesh to the full remesh B̂ (ground
/// truth π_ÂB̂ ∘ π_ÃÂ, `pairs/A/B.txt` through `data/A.to_remesh.txt`), or POINTS (on the
/// `pointcloud` track): pairs between the point clouds X of A and Y of B (ground truth
/// π_B̂Y ∘ π_ÂB̂ ∘ π_XÂ: nearest remesh vertex, TACO's pair map, nearest point), scored on
/// B̂ through each point's nearest remesh vertex.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "kebab-case")]
pub enum Dataset {
    Tosca,
    Taco,
    Mixed,
    Partial,
    Points,
}

impl Dataset {
    pub fn name(self) -> &'static str {
        match self {
            Dataset::Tosca => "tosca",
            Dataset::Taco => "taco",
            Dataset::Mixed => "mixed",
            Dataset::Partial => "partial",
            Dataset::Points => "points",
        }
    }

    /// The dataset whose shapes are this dataset's pair sources (TOSCA for MIXED).
    pub fn source_side(self) -> Dataset {
        match self {
            Dataset::Mixed => Dataset::Tosca,
            d => d,
        }
    }

    /// The dataset whose shapes are this dataset's pair targets (TACO for MIXED and
    /// PARTIAL).
    pub fn target_side(self) -> Dataset {
        match self {
            Dataset::Mixed | Dataset::Partial => Dataset::Taco,
            d => d,
        }
    }

    /// The dataset whose surfaces this dataset's errors are measured on, with its target
    /// sample: TOSCA's originals, or TACO's remeshes for every other dataset.
    pub fn surface_side(self) -> Dataset {
        match self {
            Dataset::Tosca => Dataset::Tosca,
            _ => Dataset::Taco,
        }
    }

    /// Whether this dataset's shapes are a track's derived data (PARTIAL's parts, POINTS'
    /// clouds): data with vertices of their own, tied to the remesh by π_XM̂.
    pub fn is_derived(self) -> bool {
        matches!(self, Dataset::Partial | Dataset::Points)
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

/// A deterministic subset of a build's pairs (`--pairs-sample N --pairs-seed S`, the
/// challenge tracks' Table 1 on fewer pairs): each class gets its share of `pairs`,
/// round(N · its pairs / all pairs) and at least one, namely its unordered pairs A/B of
/// least sha256("pairs S A/B"). It depends on the shapes' names only, so builds of one
/// dataset (the paper's and every track's) that hold the same shapes get the same pairs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct PairSample {
    pub pairs: usize,
    pub seed: u64,
}

impl PairSample {
    /// How many pairs each class keeps, of `counts[c]` unordered pairs: round(N · its share)
    /// within [1, counts[c]] (0 for a class without pairs).
    pub fn shares(&self, counts: &[usize]) -> Vec<usize> {
        let total: usize = counts.iter().sum();
        counts
            .iter()
            .map(|&n| {
                let share = (self.pairs as f64 * n as f64 / total.max(1) as f64).round();
                (share as usize).clamp(n.min(1), n)
            })
            .collect()
    }

    /// The `share` sampled pairs of `unordered` (one class's, A before B).
    fn select<'p>(
        &self,
        unordered: &[(&'p str, &'p str)],
        share: usize,
    ) -> BTreeSet<(&'p str, &'p str)> {
        let mut ranked: Vec<(String, (&str, &str))> = unordered
            .iter()
            .map(|&(a, b)| {
                let digest =
                    crate::io::sha256_hex(format!("pairs {} {a}/{b}", self.seed).as_bytes());
                (digest, (a, b))
            })
            .collect();
        ranked.sort();
        ranked.into_iter().take(share).map(|(_, p)| p).collect()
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
    /// when `None`), of `sample` when given, classes in name order, A before B in numeric
    /// order (`cat9` → `cat10`); with `both_directions` each followed by B → A.
    pub fn pairs(
        &self,
        only: Option<&Regex>,
        both_directions: bool,
        sample: Option<PairSample>,
    ) -> Vec<Pair> {
        let mut classes = Vec::new();
        for c in &self.manifest.classes {
            if c.ground_truth != ClassGroundTruth::Identity {
                continue;
            }
            let mut names: Vec<&str> = c
                .shapes
                .iter()
                .map(String::as_str)
                .filter(|n| self.records.contains_key(*n))
                .filter(|n| only.map_or(true, |re| re.is_match(n)))
                .collect();
            names.sort_by_key(|n| numeric_order(n));
            classes.push((c.name.as_str(), names));
        }
        let counts: Vec<usize> = classes
            .iter()
            .map(|(_, names)| names.len() * names.len().saturating_sub(1) / 2)
            .collect();
        let shares = sample.map(|s| s.shares(&counts));
        let mut out = Vec::new();
        for (c, (class, names)) in classes.into_iter().enumerate() {
            let all: Vec<(&str, &str)> = names
                .iter()
                .enumerate()
                .flat_map(|(i, &a)| names[i + 1..].iter().map(move |&b| (a, b)))
                .collect();
            let kept: BTreeSet<(&str, &str)> = match (sample, &shares) {
                (Some(s), Some(shares)) => s.select(&all, shares[c]),
                _ => all.into_iter().collect(),
            };
            for (i, &a) in names.iter().enumerate() {
                for (j, &b) in names.iter().enumerate() {
                    let unordered = if i < j { (a, b) } else { (b, a) };
                    if (i < j || (both_directions && i > j)) && kept.contains(&unordered) {
                        out.push(Pair {
                            class: class.to_string(),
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
    /// track's data where the build wrote one, [`ShapeRecord::data_path`]; on PARTIAL the
    /// part), checked against the manifest.
    pub fn mesh_file(&self, dataset: Dataset, name: &str) -> Result<(PathBuf, String)> {
        self.verified_file(dataset, name, false)
    }

    /// The mesh of [`Self::mesh_file`], read (POINTS': a cloud, no faces).
    pub fn mesh(&self, dataset: Dataset, name: &str) -> Result<Mesh> {
        let (p, _) = self.mesh_file(dataset, name)?;
        Ok(match dataset {
            Dataset::Points => read_points(&p)?,
            _ => read_mesh(&p)?,
        })
    }

    /// Path and sha256 of the surface a shape's geodesics are measured on in `dataset`:
    /// the original, or on every other dataset the clean remesh (which a track's data
    /// came from).
    pub fn surface_file(&self, dataset: Dataset, name: &str) -> Result<(PathBuf, String)> {
        self.verified_file(dataset, name, true)
    }

    /// [`Self::surface_file`], read.
    pub fn surface(&self, dataset: Dataset, name: &str) -> Result<Mesh> {
        let (p, _) = self.surface_file(dataset, name)?;
        Ok(read_mesh(&p)?)
    }

    /// The original, or the remesh (`surface`) or the methods' data (the track's data,
    /// PARTIAL's part, POINTS' cloud), checked against its digest.
    fn verified_file(
        &self,
        dataset: Dataset,
        name: &str,
        surface: bool,
    ) -> Result<(PathBuf, String)> {
        let r = self.record(name)?;
        let (rel, what) = match (shapes_of(dataset)?, surface) {
            (Dataset::Tosca, _) => {
                let path = self.input.join(&r.input);
                let sha = verify(&path, Some(&r.input_sha256), "original")?;
                return Ok((path, sha));
            }
            (_, true) => (r.remesh_path(), "remesh"),
            (d, false) if d.is_derived() => (self.derived_path(d, r)?, "track data"),
            (_, false) => (r.data_path(), "remesh"),
        };
        let path = self.out.join(&rel);
        let sha = verify(&path, r.outputs.get(&rel), what)?;
        Ok((path, sha))
    }

    /// Vertex count of a shape in `dataset`.
    pub fn vertices(&self, dataset: Dataset, name: &str) -> Result<usize> {
        let r = self.record(name)?;
        Ok(match shapes_of(dataset)? {
            Dataset::Tosca => r.vertices,
            d if d.is_derived() => {
                self.derived_path(d, r)?;
                r.data_vertices.unwrap_or(0)
            }
            _ => r.remesh_vertices,
        })
    }

    /// π_XM̂ of a shape's derived data in `dataset` (PARTIAL, POINTS): per part vertex or
    /// point, its remesh vertex.
    pub fn to_remesh(&self, dataset: Dataset, name: &str) -> Result<Vec<u32>> {
        let r = self.record(name)?;
        self.derived_path(dataset, r)?;
        let rel = to_remesh_path(name);
        let len = r.data_vertices.unwrap_or(0);
        let (map, _) = self.read_map(&rel, r.outputs.get(&rel), len, r.remesh_vertices)?;
        Ok(map)
    }

    /// π_M̂X of a shape's point cloud (POINTS): per remesh vertex, its nearest point.
    pub fn from_remesh(&self, name: &str) -> Result<Vec<u32>> {
        let r = self.record(name)?;
        self.derived_path(Dataset::Points, r)?;
        let rel = from_remesh_path(name);
        let bound = r.data_vertices.unwrap_or(0);
        let (map, _) = self.read_map(&rel, r.outputs.get(&rel), r.remesh_vertices, bound)?;
        Ok(map)
    }

    /// `data/NAME.off` of a shape when this build's track derives `dataset`'s data from
    /// the remesh (PARTIAL: `partial`, POINTS: `pointcloud`).
    fn derived_path(&self, dataset: Dataset, r: &ShapeRecord) -> Result<String> {
        let needs = match (dataset, &self.manifest.track) {
            (Dataset::Partial, t) if t.derives_data() && t.name() == "partial" => None,
            (Dataset::Points, t) if t.derives_data() && t.name() == "pointcloud" => None,
            (Dataset::Partial, _) => Some("--track partial with keep < 1"),
            (Dataset::Points, _) => Some("--track pointcloud"),
            (d, _) => bail!("{}: {} has no derived data", r.name, d.name()),
        };
        match (r.derived_path(), needs) {
            (Some(p), None) => Ok(p),
            (_, needs) => bail!(
                "{}: this build has no {} data of it ({} pairs need a build with {})",
                r.name,
                dataset.name(),
                dataset.name().to_uppercase(),
                needs.unwrap_or("its track")
            ),
        }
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
    /// it: the identity on TOSCA, `pairs/A/B.txt` on TACO, π_BB̂ (`maps/B.from_orig.txt`)
    /// on MIXED, `pairs/A/B.txt` through π_ÃÂ on PARTIAL, and through π_XÂ and π_B̂Y on
    /// POINTS.
    pub fn ground_truth(&self, dataset: Dataset, pair: &Pair) -> Result<(Vec<u32>, String)> {
        let n_a = self.vertices(dataset.source_side(), &pair.source)?;
        let n_b = self.vertices(dataset.target_side(), &pair.target)?;
        match dataset {
            Dataset::Tosca | Dataset::Mixed => {
                let n_orig_b = self.vertices(Dataset::Tosca, &pair.target)?;
                if n_a != n_orig_b {
                    bail!("{}: the poses differ in vertex count", pair.path());
                }
                if dataset == Dataset::Tosca {
                    return Ok(((0..n_a as u32).collect(), format!("identity {n_a}")));
                }
                let r = self.record(&pair.target)?;
                let rel = format!("maps/{}.from_orig.txt", pair.target);
                self.read_map(&rel, r.outputs.get(&rel), n_a, n_b)
            }
            Dataset::Partial | Dataset::Points => {
                let (full, digest) = self.ground_truth(Dataset::Taco, pair)?;
                let to_remesh = self.to_remesh(dataset, &pair.source)?;
                let mut truth: Vec<u32> = to_remesh.iter().map(|&v| full[v as usize]).collect();
                if dataset == Dataset::Points {
                    let from_remesh = self.from_remesh(&pair.target)?;
                    for t in &mut truth {
                        *t = from_remesh[*t as usize];
                    }
                }
                // The digests of the maps the truth and the scoring go through.
                let sha = |name: &str, rel: String| -> String {
                    self.records
                        .get(name)
                        .and_then(|r| r.outputs.get(&rel))
                        .cloned()
                        .unwrap_or_default()
                };
                let mut digest = format!(
                    "{digest} through {}",
                    sha(&pair.source, to_remesh_path(&pair.source))
                );
                if dataset == Dataset::Points {
                    for rel in [from_remesh_path(&pair.target), to_remesh_path(&pair.target)] {
                        digest += &format!(" {}", sha(&pair.target, rel));
                    }
                }
                Ok((truth, digest))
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

/// The dataset that holds `dataset`'s shapes: an error for MIXED, whose sources and
/// targets come from two ([`Dataset::source_side`], [`Dataset::target_side`]).
fn shapes_of(dataset: Dataset) -> Result<Dataset> {
    if dataset == Dataset::Mixed {
        bail!("MIXED has no shapes of its own: ask for its source or target side");
    }
    Ok(dataset)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pair_sample_gives_each_class_its_share_and_depends_on_names_only() {
        let s = PairSample { pairs: 40, seed: 0 };
        // TOSCA's unordered pairs per class: cat, centaur, david, dog, horse, michael,
        // victoria, wolf.
        let counts = [55, 15, 21, 36, 28, 190, 66, 3];
        let shares = s.shares(&counts);
        assert_eq!(shares, [5, 1, 2, 3, 3, 18, 6, 1]);
        assert_eq!(
            PairSample {
                pairs: 1000,
                seed: 0
            }
            .shares(&[3, 0]),
            [3, 0]
        );
        let all = [("a0", "a1"), ("a0", "a2"), ("a1", "a2"), ("a0", "a3")];
        let kept = s.select(&all, 2);
        assert_eq!(kept.len(), 2);
        assert!(kept.iter().all(|p| all.contains(p)));
        // The same pairs whatever else is offered beside them and in which order.
        let mut reversed = all;
        reversed.reverse();
        assert_eq!(s.select(&reversed, 2), kept);
        assert_eq!(s.select(&all, 4).len(), 4);
        let reseeded = PairSample { pairs: 40, seed: 1 };
        assert!((0..20).any(|k| {
            let names: Vec<(String, String)> = (0..6)
                .map(|i| (format!("s{k}_{i}"), format!("t{i}")))
                .collect();
            let pairs: Vec<(&str, &str)> = names
                .iter()
                .map(|(a, b)| (a.as_str(), b.as_str()))
                .collect();
            s.select(&pairs, 3) != reseeded.select(&pairs, 3)
        }));
    }

    #[test]
    fn numeric_order_sorts_trailing_numbers() {
        let mut v = vec!["cat10", "cat2", "cat0", "dog1", "cat"];
        v.sort_by_key(|n| numeric_order(n));
        assert_eq!(v, ["cat", "cat0", "cat2", "cat10", "dog1"]);
    }
}
