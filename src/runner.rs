//! The stage runner under every cached, shardable stage (`taco eval`'s shape and pair
//! stages, `taco match`, `taco bench`; `docs/architecture.md`).
//!
//! A stage names its items — each with its position in the stage's whole ordered list (what
//! shard K of N owns: `position % N == K`), a name and the group whose items share work (a
//! class, a target shape) — and says how to look an item up in the cache, what a group's
//! items share and how one item is computed. The [`Runner`] owns the rest: the thread pool,
//! the [`Portion`] (everything, one shard's items, or the merge of the shards' results),
//! progress, failures, the shard part a shard leaves behind ([`StagePart`]) and the merge's
//! attribution of every missing item to the shard that owns it ([`StageParts`]).
//!
//! Groups run one after another (a group's shared work, e.g. a class's eigenbases, is held
//! only while its items run); the items of a group run in parallel. Outputs come back in
//! item order, whatever the thread count.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::Result;
use rayon::prelude::*;

use crate::progress::Observer;
use crate::shard::{Portion, StagePart, StageParts};

/// One item of a stage.
pub struct Item<D> {
    /// Position in the stage's whole ordered item list, the same in every process.
    pub position: usize,
    /// Its name in progress and failures (`taco wolf0/wolf1`).
    pub name: String,
    /// The group whose items share [`Stage::prepare`]; a failure to prepare it is recorded
    /// under this name.
    pub group: String,
    pub data: D,
}

/// What the cache holds of an item.
pub enum Lookup<O> {
    /// All of it.
    Found(O),
    /// Not all: `partial` is what there is, `lacking` names what is not (`distances`).
    Missing { partial: Option<O>, lacking: String },
}

impl<O> Lookup<O> {
    /// Nothing of it.
    pub fn absent() -> Lookup<O> {
        Lookup::Missing {
            partial: None,
            lacking: String::new(),
        }
    }
}

/// A cached stage: how its items are looked up and computed.
pub trait Stage: Sync {
    /// What an item carries (a pair, the maps into a target, …).
    type Data: Sync + Send;
    /// What the computed items of one group share.
    type Shared: Sync + Send;
    type Output: Send;

    /// The stage's name in progress and in its shard parts (`eval-shapes`, `match-fmaps`).
    fn name(&self) -> String;
    /// The digest of the settings every shard of the stage and its merge must share (the
    /// source fingerprint included): shard parts written under other settings are stale.
    fn settings(&self) -> String;
    /// The item from the cache; an error (a changed input) is the item's failure.
    fn lookup(&self, item: &Item<Self::Data>) -> Result<Lookup<Self::Output>>;
    /// The work shared by the `items` of `group` that are to be computed.
    fn prepare(&self, group: &str, items: &[&Item<Self::Data>]) -> Result<Self::Shared>;
    /// One item, computed and cached.
    fn compute(&self, shared: &Self::Shared, item: &Item<Self::Data>) -> Result<Self::Output>;
}

/// Runs stages over a build folder.
pub struct Runner<'a> {
    /// The build folder (shard parts go to `OUT/cache/shards/`).
    pub out: &'a Path,
    pub pool: &'a rayon::ThreadPool,
    pub portion: Portion,
    pub observer: &'a dyn Observer,
}

/// What a stage run produced.
pub struct Outcome<D, O> {
    /// (item, output) of every item found or computed, in item order; a merge adds the
    /// partial outputs of the items it reports missing.
    pub done: Vec<(Item<D>, O)>,
    pub computed: usize,
    pub reused: usize,
    /// (item or group name, error), sorted.
    pub failures: Vec<(String, String)>,
}

/// A pool of `jobs` threads (0 or 1: one).
pub fn pool(jobs: usize) -> Result<rayon::ThreadPool> {
    Ok(rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()?)
}

impl Runner<'_> {
    /// What the cache holds of `items`, nothing computed and nothing missing reported (a
    /// stage this run reads but does not run): found and partial outputs, in item order;
    /// the failures are lookups that failed.
    pub fn read<S: Stage>(
        &self,
        stage: &S,
        items: Vec<Item<S::Data>>,
    ) -> Outcome<S::Data, S::Output> {
        let found: Vec<Result<Lookup<S::Output>>> = self
            .pool
            .install(|| items.par_iter().map(|i| stage.lookup(i)).collect());
        let mut outcome = Outcome {
            done: Vec::new(),
            computed: 0,
            reused: 0,
            failures: Vec::new(),
        };
        for (item, lookup) in items.into_iter().zip(found) {
            match lookup {
                Ok(Lookup::Found(o)) => {
                    outcome.reused += 1;
                    outcome.done.push((item, o));
                }
                Ok(Lookup::Missing { partial, .. }) => {
                    if let Some(o) = partial {
                        outcome.done.push((item, o));
                    }
                }
                Err(e) => outcome.failures.push((item.name, format!("{e:#}"))),
            }
        }
        outcome.failures.sort();
        outcome
    }

    /// Runs `stage` on `items` (in their order; a shard keeps the ones it owns). A shard
    /// writes its [`StagePart`]; a merge computes nothing and names, for every item the
    /// cache lacks, the shard that owns it and why that shard left it out.
    pub fn run<S: Stage>(
        &self,
        stage: &S,
        items: Vec<Item<S::Data>>,
    ) -> Result<Outcome<S::Data, S::Output>> {
        let name = stage.name();
        let items: Vec<Item<S::Data>> = match self.portion {
            Portion::Shard(s) => items.into_iter().filter(|i| s.owns(i.position)).collect(),
            _ => items,
        };
        let parts = match self.portion {
            Portion::Merge => Some(StageParts::read(self.out, &name, &stage.settings())?),
            _ => None,
        };
        let mut groups: BTreeMap<&str, Vec<usize>> = BTreeMap::new();
        let mut order: Vec<&str> = Vec::new();
        for (i, item) in items.iter().enumerate() {
            let g = groups.entry(item.group.as_str()).or_insert_with(|| {
                order.push(item.group.as_str());
                Vec::new()
            });
            g.push(i);
        }
        self.observer.begin(&name, items.len());
        let mut outputs: Vec<Option<S::Output>> = items.iter().map(|_| None).collect();
        let (mut computed, mut reused, mut failures) = (0, 0, Vec::new());
        for group in order {
            let members = &groups[group];
            let found: Vec<Result<Lookup<S::Output>>> = self.pool.install(|| {
                members
                    .par_iter()
                    .map(|&i| stage.lookup(&items[i]))
                    .collect()
            });
            let mut missing = Vec::new();
            for (&i, lookup) in members.iter().zip(found) {
                let item = &items[i];
                match lookup {
                    Ok(Lookup::Found(o)) => {
                        outputs[i] = Some(o);
                        reused += 1;
                    }
                    Ok(Lookup::Missing { .. }) if self.portion.computes(item.position) => {
                        missing.push(i);
                        continue;
                    }
                    Ok(Lookup::Missing { partial, lacking }) => {
                        if let Some(parts) = &parts {
                            let why = parts.why_missing(&[&item.name, &item.group], item.position);
                            let what = if lacking.is_empty() {
                                why
                            } else {
                                format!("{lacking} {why}")
                            };
                            failures.push((item.name.clone(), what));
                        } else if self.portion == Portion::Cached {
                            let what = format!("{lacking} not in the cache (stage {name})");
                            failures.push((item.name.clone(), what.trim_start().to_string()));
                        }
                        outputs[i] = partial;
                    }
                    Err(e) => failures.push((item.name.clone(), format!("{e:#}"))),
                }
                self.observer.advance(&name, &item.name);
            }
            if missing.is_empty() {
                continue;
            }
            let to_compute: Vec<&Item<S::Data>> = missing.iter().map(|&i| &items[i]).collect();
            let shared = match self.pool.install(|| stage.prepare(group, &to_compute)) {
                Ok(s) => s,
                Err(e) => {
                    failures.push((group.to_string(), format!("{e:#}")));
                    for item in to_compute {
                        self.observer.advance(&name, &item.name);
                    }
                    continue;
                }
            };
            let results: Vec<Result<S::Output>> = self.pool.install(|| {
                to_compute
                    .par_iter()
                    .map(|item| {
                        let r = stage.compute(&shared, item);
                        self.observer.advance(&name, &item.name);
                        r
                    })
                    .collect()
            });
            for (i, r) in missing.into_iter().zip(results) {
                match r {
                    Ok(o) => {
                        outputs[i] = Some(o);
                        computed += 1;
                    }
                    Err(e) => failures.push((items[i].name.clone(), format!("{e:#}"))),
                }
            }
        }
        self.observer.end(&name);
        failures.sort();
        let done: Vec<(Item<S::Data>, S::Output)> = items
            .into_iter()
            .zip(outputs)
            .filter_map(|(item, o)| Some((item, o?)))
            .collect();
        if let Portion::Shard(shard) = self.portion {
            StagePart {
                stage: name,
                shard,
                settings: stage.settings(),
                done: done.len(),
                failures: failures.clone(),
            }
            .write(self.out)?;
        }
        Ok(Outcome {
            done,
            computed,
            reused,
            failures,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::progress::Silent;
    use crate::shard::Shard;
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::sync::Mutex;

    /// Squares numbers, "caching" the ones in `cached`; item 7 fails; group "bad" cannot
    /// be prepared.
    struct Squares {
        cached: Mutex<BTreeMap<usize, usize>>,
        prepared: AtomicUsize,
    }

    impl Stage for Squares {
        type Data = usize;
        type Shared = ();
        type Output = usize;
        fn name(&self) -> String {
            "squares".into()
        }
        fn settings(&self) -> String {
            "s".into()
        }
        fn lookup(&self, item: &Item<usize>) -> Result<Lookup<usize>> {
            Ok(match self.cached.lock().unwrap().get(&item.data) {
                Some(&v) => Lookup::Found(v),
                None => Lookup::absent(),
            })
        }
        fn prepare(&self, group: &str, _: &[&Item<usize>]) -> Result<()> {
            self.prepared.fetch_add(1, Ordering::SeqCst);
            anyhow::ensure!(group != "bad", "cannot prepare");
            Ok(())
        }
        fn compute(&self, _: &(), item: &Item<usize>) -> Result<usize> {
            anyhow::ensure!(item.data != 7, "seven");
            let v = item.data * item.data;
            self.cached.lock().unwrap().insert(item.data, v);
            Ok(v)
        }
    }

    fn items() -> Vec<Item<usize>> {
        (0..10)
            .map(|i| Item {
                position: i,
                name: format!("n{i}"),
                group: if i == 9 {
                    "bad".into()
                } else {
                    format!("g{}", i / 3)
                },
                data: i,
            })
            .collect()
    }

    #[test]
    fn shards_then_merge_attribute_what_is_missing() {
        let dir = tempfile::tempdir().unwrap();
        let pool = pool(2).unwrap();
        let stage = Squares {
            cached: Mutex::new(BTreeMap::from([(0, 0)])),
            prepared: AtomicUsize::new(0),
        };
        let runner = |portion| Runner {
            out: dir.path(),
            pool: &pool,
            portion,
            observer: &Silent,
        };
        // Shard 1/2 owns 1, 3, 5, 7, 9: 7 fails, 9's group cannot be prepared.
        let shard = Shard { index: 1, count: 2 };
        let o = runner(Portion::Shard(shard)).run(&stage, items()).unwrap();
        let done: Vec<(usize, usize)> = o.done.iter().map(|(i, v)| (i.data, *v)).collect();
        assert_eq!(done, [(1, 1), (3, 9), (5, 25)]);
        assert_eq!((o.computed, o.reused), (3, 0));
        assert_eq!(
            o.failures,
            [
                ("bad".to_string(), "cannot prepare".to_string()),
                ("n7".to_string(), "seven".to_string())
            ]
        );
        // The merge: 0 cached, 1 3 5 from shard 1; 2 4 6 8 not run (shard 0 never ran),
        // 7 and 9 failed in shard 1.
        let m = runner(Portion::Merge).run(&stage, items()).unwrap();
        let found: Vec<usize> = m.done.iter().map(|(i, _)| i.data).collect();
        assert_eq!(found, [0, 1, 3, 5]);
        assert_eq!(m.computed, 0);
        let why: BTreeMap<String, String> = m.failures.into_iter().collect();
        assert_eq!(why["n7"], "shard 1/2 failed: seven");
        assert_eq!(why["n9"], "shard 1/2 failed: cannot prepare");
        assert_eq!(why["n2"], "not computed: its shard 0/2 has not finished");
        assert_eq!(why.len(), 6);
        // Everything: the rest computed, groups prepared only when they miss something.
        stage.prepared.store(0, Ordering::SeqCst);
        let a = runner(Portion::All).run(&stage, items()).unwrap();
        assert_eq!((a.computed, a.reused), (4, 4));
        assert_eq!(stage.prepared.load(Ordering::SeqCst), 4, "g0 g1 g2 bad");
        let all: Vec<usize> = a.done.iter().map(|(_, v)| *v).collect();
        assert_eq!(all, [0, 1, 4, 9, 16, 25, 36, 64]);
    }
}
