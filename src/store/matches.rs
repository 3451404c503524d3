//! The layout of matched maps, `OUT/matches/METHOD/DATASET/A/B.txt` (per vertex of A, the
//! 0-based vertex of B it is matched to, one per line, the layout of `pairs/`), each with
//! its record `B.json` beside it (`{"key": …, "value": …}`, written by `taco match`). An
//! external method's folder has the same `DATASET/A/B.txt` layout without records.

use std::path::Path;

use anyhow::{Context, Result};

use serde::Deserialize;

use super::cache::Cache;
use super::folder::{Dataset, Pair};

/// The folder of `taco match`'s maps inside a build folder.
pub const MATCHES_DIR: &str = "matches";

/// Path of a pair's file inside one method's folder: `DATASET/A/B.EXT` (`txt`: the map,
/// `json`: its record).
pub fn pair_rel(dataset: Dataset, pair: &Pair, ext: &str) -> String {
    format!("{}/{}.{ext}", dataset.name(), pair.path())
}

/// The part of a match record every reader needs.
#[derive(Deserialize)]
struct Timing {
    /// The method's own seconds on the pair, one thread.
    seconds: f64,
}

/// The method's own seconds recorded beside a map of `method_dir` (`None` without a
/// readable record).
pub fn recorded_seconds(method_dir: &Path, dataset: Dataset, pair: &Pair) -> Option<f64> {
    Cache::new_at(method_dir)
        .value::<Timing>(&pair_rel(dataset, pair, "json"))
        .map(|t| t.seconds)
}

/// The method folders of `OUT/matches`, sorted by name (none when it does not exist).
pub fn matched_methods(out: &Path) -> Result<Vec<String>> {
    let matches = out.join(MATCHES_DIR);
    let mut names = Vec::new();
    if matches.is_dir() {
        for e in std::fs::read_dir(&matches)
            .with_context(|| format!("cannot list {}", matches.display()))?
        {
            let e = e.with_context(|| format!("cannot list {}", matches.display()))?;
            if e.path().is_dir() {
                names.push(e.file_name().to_string_lossy().into_owned());
            }
        }
    }
    names.sort();
    Ok(names)
}
