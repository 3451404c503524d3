//! Sharded builds for clusters (`taco build --shard K/N`, `taco merge OUT`;
//! `docs/scale-out.md`).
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

use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};

use super::{build, select_shapes, BuildOptions, BuildReport};
use crate::io::write_atomic;
use crate::manifest::{Manifest, ShapeRecord};
use crate::progress::Observer;
use crate::remesh::RemeshParams;
use crate::shard::Shard;
use crate::track::Track;

/// The folder of the shards' parts, inside OUT.
pub const PARTS_DIR: &str = "manifest.d";

/// `OUT/manifest.d/shapes-K-of-N.json`, the part of build shard `shard`.
pub fn part_path(out: &Path, shard: Shard) -> PathBuf {
    out.join(PARTS_DIR)
        .join(format!("shapes-{}-of-{}.json", shard.index, shard.count))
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
        let path = part_path(out, self.shard);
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

/// The shape records of every part written by this code with `params` and `track` (for
/// reuse by a build or a shard; their files are still checked by digest).
pub fn part_records(
    out: &Path,
    params: &RemeshParams,
    track: &Track,
) -> BTreeMap<String, ShapeRecord> {
    read_parts(out)
        .unwrap_or_default()
        .into_iter()
        .filter(|p| {
            p.manifest.versions == crate::versions()
                && &p.manifest.params == params
                && &p.manifest.track == track
        })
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
            (m.track != m0.track, "track"),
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
    let regex = |r: &Option<String>| -> Result<Option<regex_lite::Regex>> {
        r.as_deref()
            .map(regex_lite::Regex::new)
            .transpose()
            .context("a part's regular expression")
    };
    let opts = BuildOptions {
        params: m0.params.clone(),
        track: m0.track.clone(),
        jobs,
        only: regex(&first.only)?,
        class_regex: regex(&m0.class_regex)?,
        pairs: m0.pairs_written,
        vts: m0.vts_input.as_ref().map(|v| resolve(out, v)),
        shard: None,
    };
    let input = m0.input_dir(out);
    let shapes = select_shapes(&input, &opts)?;
    let by_shard: BTreeMap<usize, &Part> = parts.iter().map(|p| (p.shard.index, p)).collect();
    let mut missing = Vec::new();
    for (position, shape) in shapes.shapes.iter().enumerate() {
        let owner = Shard::owner(position, count);
        let why = match by_shard.get(&owner.index) {
            None => format!("no part {}", part_path(out, owner).display()),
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
