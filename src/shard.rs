//! Sharded builds for clusters (`taco build --shard K/N`, `taco merge OUT`;
//! `../shared/docs/scale-out.md`).
//!
//! Shard K of N remeshes the shapes whose position in the name-sorted shape list (after
//! `--only`) satisfies `position % N == K`, so every shard process computes the same split
//! from the input folder alone; the shapes of one class may fall in several shards. A shard
//! writes its shapes' files (each atomically, temp file + rename in the same folder) and
//! checkpoints its records to its own part, `OUT/manifest.d/shapes-K-of-N.json`, never to
//! `manifest.json`: concurrent shards never write the same file. A shard killed mid-shape
//! loses that shape only; rerunning it resumes.
//!
//! `taco merge` checks that the parts agree (code, parameters, input, selection, N) and
//! cover every shape, then runs the class and pair stages through the ordinary build, which
//! reuses every shape the parts vouch for (input and output digests checked): the result is
//! byte-identical to a single-machine `taco build` of the same shapes, timings aside. The
//! merged manifest's `seconds` is the sum of the parts', so merging the same parts twice
//! gives the same bytes.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};

use crate::build::{build, BuildOptions, BuildReport};
use crate::io::write_atomic;
use crate::manifest::{Manifest, ShapeRecord};
use crate::progress::Observer;
use crate::remesh::RemeshParams;

/// The folder of the shards' parts, inside OUT.
pub const PARTS_DIR: &str = "manifest.d";

/// Shard `index` of `count` (0 ≤ index < count).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl FromStr for Shard {
    type Err = String;

    /// `K/N`, e.g. `3/16`.
    fn from_str(s: &str) -> Result<Shard, String> {
        let bad = || format!("shard '{s}' is not K/N with 0 <= K < N (e.g. 0/4)");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl Shard {
    /// The shard that owns the shape at `position` of the sorted shape list.
    pub fn owner(position: usize, count: usize) -> Shard {
        Shard {
            index: position % count,
            count,
        }
    }

    /// Whether this shard owns the item at `position` of a sorted item list.
    pub fn owns(&self, position: usize) -> bool {
        position % self.count == self.index
    }

    /// `OUT/manifest.d/shapes-K-of-N.json`.
    pub fn part_path(&self, out: &Path) -> PathBuf {
        out.join(PARTS_DIR)
            .join(format!("shapes-{}-of-{}.json", self.index, self.count))
    }
}

/// What a shard wrote: its selection and the records of its shapes (the manifest's
/// layout, without classes and pairs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Part {
    pub shard: Shard,
    /// `--only` of the build, if any.
    pub only: Option<String>,
    pub manifest: Manifest,
}

impl Part {
    pub fn write(&self, out: &Path) -> Result<()> {
        let path = self.shard.part_path(out);
        std::fs::create_dir_all(path.parent().expect("parts folder"))
            .with_context(|| format!("cannot create {}", out.join(PARTS_DIR).display()))?;
        let mut bytes = serde_json::to_vec_pretty(self)?;
        bytes.push(b'\n');
        write_atomic(&path, &bytes)
    }

    pub fn read(path: &Path) -> Result<Part> {
        let bytes =
            std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
        serde_json::from_slice(&bytes).with_context(|| {
            format!(
                "{} is not a shard part of this taco version",
                path.display()
            )
        })
    }
}

/// Every part in OUT, sorted by shard.
pub fn read_parts(out: &Path) -> Result<Vec<Part>> {
    let dir = out.join(PARTS_DIR);
    let mut parts = Vec::new();
    for e in std::fs::read_dir(&dir).with_context(|| {
        format!(
            "{} has no shard parts ({} missing): run `taco build … --shard K/N` first",
            out.display(),
            dir.display()
        )
    })? {
        let path = e?.path();
        let name = path.file_name().unwrap_or_default().to_string_lossy();
        if name.starts_with("shapes-") && name.ends_with(".json") {
            parts.push(Part::read(&path)?);
        }
    }
    parts.sort_by_key(|p| p.shard);
    Ok(parts)
}

/// The shape records of every part written by this code with `params` (for reuse by a
/// build or a shard; their files are still checked by digest).
pub fn part_records(out: &Path, params: &RemeshParams) -> BTreeMap<String, ShapeRecord> {
    read_parts(out)
        .unwrap_or_default()
        .into_iter()
        .filter(|p| p.manifest.versions == crate::versions() && &p.manifest.params == params)
        .flat_map(|p| p.manifest.shapes)
        .map(|s| (s.name.clone(), s))
        .collect()
}

/// Why a merge cannot complete yet.
#[derive(Debug)]
pub struct Incomplete {
    /// (shape, the shard that owns it, what that shard reported: its failure, or that its
    /// part has no record of the shape / is missing).
    pub missing: Vec<(String, Shard, String)>,
}

impl std::fmt::Display for Incomplete {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let n = self.missing.len();
        let (noun, verb) = if n == 1 {
            ("shape", "is")
        } else {
            ("shapes", "are")
        };
        writeln!(
            f,
            "{n} {noun} {verb} missing; rerun their shards, then merge again:"
        )?;
        for (name, shard, why) in &self.missing {
            writeln!(f, "  {name}: shard {shard} ({why})")?;
        }
        Ok(())
    }
}

impl std::error::Error for Incomplete {}

/// Merges the parts of OUT into a complete build (see the module documentation). Fails
/// with [`Incomplete`] when a shape is missing, naming its shard.
pub fn merge(out: &Path, jobs: usize, observer: &dyn Observer) -> Result<BuildReport> {
    let parts = read_parts(out)?;
    let Some(first) = parts.first() else {
        bail!("{} holds no shard parts", out.join(PARTS_DIR).display());
    };
    let count = first.shard.count;
    let m0 = &first.manifest;
    for p in &parts {
        let m = &p.manifest;
        let differs = [
            (p.shard.count != count, "shard count"),
            (
                m.versions != m0.versions,
                "taco version or source fingerprint",
            ),
            (m.params != m0.params, "remeshing parameters"),
            (m.input != m0.input, "input folder"),
            (p.only != first.only, "--only"),
            (m.class_regex != m0.class_regex, "--class-regex"),
            (m.pairs_written != m0.pairs_written, "--pairs"),
            (m.vts_input != m0.vts_input, "--vts"),
        ];
        if let Some((_, what)) = differs.iter().find(|(d, _)| *d) {
            bail!(
                "shard parts {} and {} differ in their {what}: every shard of one build must run the same command",
                first.shard,
                p.shard
            );
        }
    }
    if m0.versions != crate::versions() {
        bail!(
            "the shard parts were written by another taco build (source {}); merge with that binary or rerun the shards",
            m0.versions.source
        );
    }
    let regex = |r: &Option<String>| -> Result<Option<regex::Regex>> {
        r.as_deref()
            .map(regex::Regex::new)
            .transpose()
            .context("a part's regular expression")
    };
    let opts = BuildOptions {
        params: m0.params.clone(),
        jobs,
        only: regex(&first.only)?,
        class_regex: regex(&m0.class_regex)?,
        pairs: m0.pairs_written,
        vts: m0.vts_input.as_ref().map(|v| resolve(out, v)),
        shard: None,
    };
    let input = m0.input_dir(out);
    let shapes = crate::build::select_shapes(&input, &opts)?;
    let by_shard: BTreeMap<usize, &Part> = parts.iter().map(|p| (p.shard.index, p)).collect();
    let mut missing = Vec::new();
    for (position, shape) in shapes.shapes.iter().enumerate() {
        let owner = Shard::owner(position, count);
        let why = match by_shard.get(&owner.index) {
            None => format!("no part {}", owner.part_path(out).display()),
            Some(p) if p.manifest.shapes.iter().any(|s| s.name == shape.name) => continue,
            Some(p) => p
                .manifest
                .failures
                .iter()
                .find(|f| f.name == shape.name)
                .map_or("not done".to_string(), |f| format!("failed: {}", f.error)),
        };
        missing.push((shape.name.clone(), owner, why));
    }
    if !missing.is_empty() {
        return Err(Incomplete { missing }.into());
    }
    let mut report = build(&input, out, &opts, observer)?;
    // The shape work was done by the shards: the merged build's time is theirs.
    report.manifest.seconds = parts.iter().map(|p| p.manifest.seconds).sum();
    report.manifest.write(out)?;
    Ok(report)
}

fn resolve(out: &Path, p: &str) -> PathBuf {
    let p = Path::new(p);
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        out.join(p)
    }
}

/// Which items of a shardable stage (`taco eval`, `taco match`, `taco bench`) a run
/// computes. Items are ordered (shapes by name, pairs by class and name) and shard K of N
/// owns the items at positions `p % N == K`, the rule of the build's shards.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Portion {
    /// Every item, then the report (a single-machine run).
    #[default]
    All,
    /// The items this shard owns, cached item by item; no report (shards never write the
    /// same file). Its outcome goes to its [`StagePart`].
    Shard(Shard),
    /// Nothing computed: the report of what the shards cached; a missing item is a failure
    /// that names its shard.
    Merge,
}

impl Portion {
    /// From a command's `--shard K/N` and `--merge` (which exclude each other).
    pub fn from_flags(shard: Option<Shard>, merge: bool) -> Portion {
        match (shard, merge) {
            (Some(shard), _) => Portion::Shard(shard),
            (None, true) => Portion::Merge,
            (None, false) => Portion::All,
        }
    }

    /// Whether this run computes the item at `position` when the cache lacks it.
    pub fn computes(&self, position: usize) -> bool {
        match self {
            Portion::All => true,
            Portion::Shard(s) => s.owns(position),
            Portion::Merge => false,
        }
    }

    /// Whether this run writes the report (everything but a shard).
    pub fn reports(&self) -> bool {
        !matches!(self, Portion::Shard(_))
    }
}

/// The folder of the evaluation stages' shard parts, inside OUT.
pub const STAGE_PARTS_DIR: &str = "cache/shards";

/// What one shard of a sharded evaluation stage did:
/// `OUT/cache/shards/STAGE-K-of-N.json`. Its merge uses it to name the shard that owns a
/// missing item and why it is missing, and to refuse shards run with other settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StagePart {
    /// `eval-shapes`, `eval-pairs`, `bench`.
    pub stage: String,
    pub shard: Shard,
    /// Digest of the settings every shard of the stage must share (source included).
    pub settings: String,
    /// Items computed or found in the cache.
    pub done: usize,
    /// (item, error) of the items that failed.
    pub failures: Vec<(String, String)>,
}

impl StagePart {
    fn path(out: &Path, stage: &str, shard: Shard) -> PathBuf {
        out.join(STAGE_PARTS_DIR)
            .join(format!("{stage}-{}-of-{}.json", shard.index, shard.count))
    }

    pub fn write(&self, out: &Path) -> Result<()> {
        let mut bytes = serde_json::to_vec_pretty(self)?;
        bytes.push(b'\n');
        write_atomic(&Self::path(out, &self.stage, self.shard), &bytes)
    }
}

/// The parts of one stage, checked to come from one sharded run with `settings`.
pub struct StageParts {
    stage: String,
    count: Option<usize>,
    parts: BTreeMap<usize, StagePart>,
}

impl StageParts {
    /// Reads `OUT/cache/shards/STAGE-*.json`. Parts written with other settings or
    /// another code are stale and ignored; parts of two different shard counts are refused.
    pub fn read(out: &Path, stage: &str, settings: &str) -> Result<StageParts> {
        let dir = out.join(STAGE_PARTS_DIR);
        let mut parts = BTreeMap::new();
        let mut count = None;
        let prefix = format!("{stage}-");
        if let Ok(entries) = std::fs::read_dir(&dir) {
            let mut paths: Vec<PathBuf> = entries.filter_map(|e| Some(e.ok()?.path())).collect();
            paths.sort();
            for path in paths {
                let name = path.file_name().unwrap_or_default().to_string_lossy();
                if !(name.starts_with(&prefix) && name.ends_with(".json")) {
                    continue;
                }
                let bytes = std::fs::read(&path)
                    .with_context(|| format!("cannot read {}", path.display()))?;
                let part: StagePart = serde_json::from_slice(&bytes).with_context(|| {
                    format!(
                        "{} is not a shard part of this taco version",
                        path.display()
                    )
                })?;
                if part.stage != stage || part.settings != settings {
                    continue;
                }
                match count {
                    Some(n) if n != part.shard.count => bail!(
                        "{}: shards of {n} and of {} ran the stage {stage} with the same settings; \
                         delete the parts of the count not wanted",
                        dir.display(),
                        part.shard.count
                    ),
                    _ => count = Some(part.shard.count),
                }
                parts.insert(part.shard.index, part);
            }
        }
        Ok(StageParts {
            stage: stage.to_string(),
            count,
            parts,
        })
    }

    /// Why the item at `position` is missing, naming the shard that owns it and the error
    /// that shard recorded under any of `names` (the item's, its group's).
    pub fn why_missing(&self, names: &[&str], position: usize) -> String {
        let Some(count) = self.count else {
            return format!(
                "not computed (no shard of the stage {} ran with these settings)",
                self.stage
            );
        };
        let owner = Shard::owner(position, count);
        match self.parts.get(&owner.index) {
            None => format!("not computed: its shard {owner} has not finished"),
            Some(p) => match p.failures.iter().find(|(n, _)| names.contains(&n.as_str())) {
                Some((_, e)) => format!("shard {owner} failed: {e}"),
                None => format!("not computed: rerun shard {owner}"),
            },
        }
    }
}
