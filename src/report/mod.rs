//! The reports in `OUT/report/`, written from what the stages return (no stage writes
//! one): the evaluation's ([`eval`]: `quality.csv`, `classes.csv`, `fmaps.csv`, figures,
//! `summary.md`) and the benchmark's ([`bench`]: `matching.csv`, Table 1, Fig. 8, spliced
//! into `summary.md` as its matching section), with their figures ([`figures`]).

pub mod bench;
pub(crate) mod csv;
pub mod eval;
pub(crate) mod figures;
pub mod pictures;
pub mod tracks;
pub mod viewer;

use std::path::{Path, PathBuf};

use anyhow::Result;

use crate::bench::{BenchRecord, BENCH_RECORD};
use crate::matching::run::Method;
use crate::spectral::EigenSettings;
use crate::store::cache::Cache;
use crate::store::folder::BuildFolder;
use crate::store::matches::{matched_methods, MATCHES_DIR};

/// The folder of the reports inside a build folder.
pub const REPORT_DIR: &str = "report";

/// Writes the evaluation's report into `OUT/report/` (its figures, tables and
/// `summary.md`, keeping the sections of the scores and of the pictures).
pub fn write_evaluation(
    out: &Path,
    e: &crate::eval::Evaluation,
    eigen: &EigenSettings,
) -> Result<()> {
    let dir = out.join(REPORT_DIR);
    let figures = figures::write_all(&dir, e)?;
    eval::write(&dir, e, &figures, eigen)
}

/// The methods the pictures draw: those of the last reporting `taco bench` (its
/// `--methods`, or every folder of `OUT/matches`, then its `--external`s), or without one
/// every folder of `OUT/matches` — the same whichever command draws: (name, its folder).
pub fn drawn_methods(out: &Path) -> Result<Vec<(String, PathBuf)>> {
    let record: Option<BenchRecord> = Cache::new(out).value(BENCH_RECORD);
    let names = match &record {
        Some(r) if !r.methods.is_empty() => r.methods.clone(),
        _ => matched_methods(out)?,
    };
    let mut methods: Vec<(String, PathBuf)> = names
        .into_iter()
        .map(|m| (m.clone(), out.join(MATCHES_DIR).join(m)))
        .collect();
    if let Some(r) = record {
        methods.extend(r.external);
    }
    Ok(methods)
}

/// Draws `OUT/report/pictures/` ([`pictures`]) with the maps of `methods` (name, folder
/// holding `DATASET/A/B.txt`; drawn in Table 1's order), writes their section of
/// `summary.md`, then the 3-D report `index.html` with its data ([`viewer`]), on `jobs`
/// threads.
pub fn write_pictures(
    out: &Path,
    input: Option<&Path>,
    methods: &[(String, PathBuf)],
    jobs: usize,
) -> Result<()> {
    crate::runner::pool(jobs)?.install(|| draw_pictures(out, input, methods))
}

fn draw_pictures(out: &Path, input: Option<&Path>, methods: &[(String, PathBuf)]) -> Result<()> {
    let build = BuildFolder::open(out, input)?;
    let mut sources: Vec<pictures::MapSource> = methods
        .iter()
        .map(|(name, dir)| pictures::MapSource {
            name: name.clone(),
            dir: dir.clone(),
        })
        .collect();
    sources.sort_by(|a, b| Method::table_order(&a.name).cmp(&Method::table_order(&b.name)));
    let md = pictures::write(&build, &sources)?;
    let dir = out.join(REPORT_DIR);
    PICTURES.write(&dir, &md)?;
    let summary = std::fs::read_to_string(dir.join("summary.md")).unwrap_or_default();
    let methods: Vec<(String, PathBuf)> = sources.into_iter().map(|s| (s.name, s.dir)).collect();
    viewer::write(&build, &methods, &summary)
}

/// A section of `summary.md` that a later command rewrites in place: `taco bench`'s
/// matching section, the pictures.
#[derive(Clone, Copy, Debug)]
pub struct Section {
    pub begin: &'static str,
    pub end: &'static str,
}

pub const MATCHING: Section = Section {
    begin: "<!-- taco bench: begin -->",
    end: "<!-- taco bench: end -->",
};
pub const TRACKS: Section = Section {
    begin: "<!-- taco tracks: begin -->",
    end: "<!-- taco tracks: end -->",
};
pub const PICTURES: Section = Section {
    begin: "<!-- taco pictures: begin -->",
    end: "<!-- taco pictures: end -->",
};

/// The sections in the order `summary.md` holds them.
const SECTIONS: [Section; 3] = [MATCHING, TRACKS, PICTURES];

impl Section {
    /// `summary` with this section replaced by `text` (when absent: inserted before the
    /// sections that follow it in [`SECTIONS`], or appended).
    pub fn splice(&self, summary: &str, text: &str) -> String {
        let block = format!("{}\n{text}{}\n", self.begin, self.end);
        match (summary.find(self.begin), summary.find(self.end)) {
            (Some(a), Some(b)) if b > a => {
                let tail = &summary[b + self.end.len()..];
                format!(
                    "{}{block}{}",
                    &summary[..a],
                    tail.strip_prefix('\n').unwrap_or(tail)
                )
            }
            _ if summary.is_empty() => block,
            _ => {
                // Before the sections that follow this one, so the order never depends on
                // which command wrote first.
                let later = SECTIONS
                    .iter()
                    .skip_while(|x| x.begin != self.begin)
                    .skip(1)
                    .find_map(|x| summary.find(x.begin));
                match later {
                    Some(at) => format!("{}{block}\n{}", &summary[..at], &summary[at..]),
                    None => format!("{}\n\n{block}", summary.trim_end_matches('\n')),
                }
            }
        }
    }

    /// This section's text in an existing `summary.md` (to keep it when another command
    /// rewrites the file).
    pub fn of<'a>(&self, summary: &'a str) -> Option<&'a str> {
        let a = summary.find(self.begin)? + self.begin.len();
        let b = a + summary[a..].find(self.end)?;
        Some(summary[a..b].strip_prefix('\n').unwrap_or(&summary[a..b]))
    }

    /// Replaces this section of `dir/summary.md` by `text`, keeping the rest.
    pub fn write(&self, dir: &Path, text: &str) -> Result<()> {
        let path = dir.join("summary.md");
        let old = std::fs::read_to_string(&path).unwrap_or_default();
        crate::io::write_atomic(&path, self.splice(&old, text).as_bytes())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_section_is_replaced_in_place() {
        let once = MATCHING.splice("# Summary\n\ntext\n", "A\n");
        assert_eq!(MATCHING.of(&once), Some("A\n"));
        let both = PICTURES.splice(&once, "P\n");
        let twice = MATCHING.splice(&both, "B\n");
        assert_eq!(MATCHING.of(&twice), Some("B\n"));
        assert_eq!(PICTURES.of(&twice), Some("P\n"));
        assert!(twice.starts_with("# Summary\n\ntext\n"));
        // Whichever comes first, the matching section precedes the pictures.
        let pictures_first = MATCHING.splice(&PICTURES.splice("# S\n", "P\n"), "B\n");
        assert_eq!(
            pictures_first,
            PICTURES.splice(&MATCHING.splice("# S\n", "B\n"), "P\n")
        );
        assert_eq!(twice.matches(MATCHING.begin).count(), 1);
        assert_eq!(
            MATCHING.splice("", "C\n"),
            format!("{}\nC\n{}\n", MATCHING.begin, MATCHING.end)
        );
    }
}
