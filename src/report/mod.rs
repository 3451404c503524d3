//! The reports in `OUT/report/`, written from what the stages return (no stage writes
//! one): the evaluation's ([`eval`]: `quality.csv`, `classes.csv`, `fmaps.csv`, figures,
//! `summary.md`) and the benchmark's ([`bench`]: `matching.csv`, Table 1, Fig. 8, spliced
//! into `summary.md` as its matching section), with their figures ([`figures`]).

pub mod bench;
pub(crate) mod csv;
pub mod eval;
pub(crate) mod figures;

use std::path::Path;

use anyhow::Result;

use crate::spectral::EigenSettings;

/// The folder of the reports inside a build folder.
pub const REPORT_DIR: &str = "report";

/// Writes the evaluation's report into `OUT/report/` (its figures, tables and
/// `summary.md`, keeping the matching section `taco bench` wrote there).
pub fn write_evaluation(
    out: &Path,
    e: &crate::eval::Evaluation,
    eigen: &EigenSettings,
) -> Result<()> {
    let dir = out.join(REPORT_DIR);
    let figures = figures::write_all(&dir, e)?;
    eval::write(&dir, e, &figures, eigen)
}

/// Markers of the matching section inside `summary.md`.
pub const SECTION_BEGIN: &str = "<!-- taco bench: begin -->";
pub const SECTION_END: &str = "<!-- taco bench: end -->";

/// `summary` with its matching section replaced by `section` (appended when absent).
pub fn splice(summary: &str, section: &str) -> String {
    let block = format!("{SECTION_BEGIN}\n{section}{SECTION_END}\n");
    match (summary.find(SECTION_BEGIN), summary.find(SECTION_END)) {
        (Some(a), Some(b)) if b > a => {
            let tail = &summary[b + SECTION_END.len()..];
            format!(
                "{}{block}{}",
                &summary[..a],
                tail.strip_prefix('\n').unwrap_or(tail)
            )
        }
        _ if summary.is_empty() => block,
        _ => format!(
            "{}\n{block}",
            summary.trim_end_matches('\n').to_string() + "\n"
        ),
    }
}

/// The matching section of an existing `summary.md` (to keep it when the evaluation
/// rewrites the file).
pub fn section_of(summary: &str) -> Option<&str> {
    let a = summary.find(SECTION_BEGIN)?;
    let b = summary.find(SECTION_END)?;
    (b > a).then(|| &summary[a + SECTION_BEGIN.len() + 1..b])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_section_is_replaced_in_place() {
        let once = splice("# Summary\n\ntext\n", "A\n");
        assert_eq!(section_of(&once), Some("A\n"));
        let twice = splice(&once, "B\n");
        assert_eq!(section_of(&twice), Some("B\n"));
        assert!(twice.starts_with("# Summary\n\ntext\n"));
        assert_eq!(twice.matches(SECTION_BEGIN).count(), 1);
        assert_eq!(
            splice("", "C\n"),
            format!("{SECTION_BEGIN}\nC\n{SECTION_END}\n")
        );
    }
}
