//! The options every cached stage shares: `taco eval`, `taco match` and `taco bench` take
//! the same `--only`, `--input`, `--jobs`, `--shard` and `--merge` (`docs/scale-out.md`).

use std::path::PathBuf;

use regex_lite::Regex;
use taco::shard::{Portion, Shard};
use taco::store::folder::PairSample;

#[derive(clap::Args)]
pub struct StageArgs {
    /// Only the shapes whose name matches this regular expression (of a pair: both).
    #[arg(long, value_name = "REGEX")]
    pub only: Option<Regex>,
    /// The originals' folder, when it moved since the build.
    #[arg(long, value_name = "DIR")]
    pub input: Option<PathBuf>,
    /// Worker threads (default: all cores).
    #[arg(long, short)]
    pub jobs: Option<usize>,
    /// Only shard K of N: the items at positions p % N == K of the stage's ordered item
    /// list, cached one by one; the shard's outcome goes to
    /// OUT/cache/shards/STAGE-K-of-N.json and no report is written.
    #[arg(long, value_name = "K/N", conflicts_with = "merge")]
    pub shard: Option<Shard>,
    /// Compute nothing: write the report of what the shards cached; every missing item is
    /// a failure naming the shard that owns it and why (exit 1).
    #[arg(long)]
    pub merge: bool,
}

/// The pair subset of `taco match` and `taco bench` (the same options give both the same
/// pairs, on every build of one dataset).
#[derive(clap::Args)]
pub struct PairSampleArgs {
    /// Only a deterministic sample of about N unordered pairs: per class its share (at
    /// least one), the pairs A/B of least sha256("pairs SEED A/B") (docs/tracks.md).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub pairs_sample: Option<u64>,
    /// Seed of --pairs-sample.
    #[arg(long, default_value_t = 0, requires = "pairs_sample")]
    pub pairs_seed: u64,
}

impl PairSampleArgs {
    pub fn sample(&self) -> Option<PairSample> {
        self.pairs_sample.map(|n| PairSample {
            pairs: n as usize,
            seed: self.pairs_seed,
        })
    }
}

impl StageArgs {
    pub fn portion(&self) -> Portion {
        Portion::from_flags(self.shard, self.merge)
    }

    pub fn jobs(&self) -> usize {
        super::jobs(self.jobs)
    }
}
