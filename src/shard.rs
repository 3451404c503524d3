//! Shards of a stage for clusters (`docs/scale-out.md`): [`Shard`] K of N owns the items at
//! positions `p % N == K` of a stage's sorted item list, so every shard process computes
//! the same split from the build folder alone. A build shard (`taco build --shard`) writes
//! its part of the manifest ([`crate::build::merge`]); a shard of the evaluation, matching
//! or scoring caches its items and records its outcome in a [`StagePart`], from which the
//! merge names the shard of every missing item ([`StageParts`]).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};

use crate::io::write_atomic;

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
    /// Nothing computed: what the cache holds (`taco report`); a missing item is a failure.
    Cached,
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
            Portion::Merge | Portion::Cached => false,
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
