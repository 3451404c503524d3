//! Correspondences to template points, the `.vts` convention of FAUST_r/SCAPE_r, SHREC'19,
//! SMAL_r and DT4D.
//!
//! A `.vts` file of shape NAME is text, one **1-based** vertex index of NAME per line: line
//! t (1-based) holds the vertex of NAME that corresponds to template point t. Every shape of
//! a class has the same number of lines; two shapes correspond through the template. In
//! memory ([`Vts`]) indices are 0-based.

use std::path::Path;

use anyhow::{bail, Result};

/// Template point t ↦ 0-based vertex `points[t]` of one shape.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Vts {
    pub points: Vec<u32>,
}

impl Vts {
    /// Parses a `.vts` file's bytes for a shape of `vertices` vertices; errors name `path`
    /// and the line.
    pub fn parse(bytes: &[u8], path: &Path, vertices: usize) -> Result<Vts> {
        let text = match std::str::from_utf8(bytes) {
            Ok(t) => t,
            Err(e) => {
                let line = bytes[..e.valid_up_to()]
                    .iter()
                    .filter(|&&b| b == b'\n')
                    .count()
                    + 1;
                bail!("{}:{line}: not text (invalid UTF-8)", path.display());
            }
        };
        let mut points = Vec::new();
        for (i, l) in text.lines().enumerate() {
            let l = l.trim();
            let at = || format!("{}:{}", path.display(), i + 1);
            if l.is_empty() {
                bail!("{}: empty line (one 1-based vertex index per line)", at());
            }
            let v: u64 = l
                .parse()
                .map_err(|_| anyhow::anyhow!("{}: '{l}' is not a 1-based vertex index", at()))?;
            if v == 0 || v > vertices as u64 {
                bail!(
                    "{}: vertex {v} out of range (1..={vertices}, the shape's vertices, 1-based)",
                    at()
                );
            }
            points.push((v - 1) as u32);
        }
        if points.is_empty() {
            bail!("{}: empty file (no template points)", path.display());
        }
        Ok(Vts { points })
    }

    /// Reads and parses a `.vts` file.
    pub fn read(path: &Path, vertices: usize) -> Result<Vts> {
        let bytes = std::fs::read(path)
            .map_err(|e| anyhow::anyhow!("{}: cannot read: {e}", path.display()))?;
        Vts::parse(&bytes, path, vertices)
    }

    /// Every vertex of a shape of `n` vertices as a template point (identity ground truth).
    pub fn identity(n: usize) -> Vts {
        Vts {
            points: (0..n as u32).collect(),
        }
    }

    /// The correspondence carried through a vertex map of this shape (e.g. π_MM̂): template
    /// point t ↦ `map[points[t]]`.
    pub fn through(&self, map: &[u32]) -> Vts {
        Vts {
            points: self.points.iter().map(|&v| map[v as usize]).collect(),
        }
    }

    /// The file bytes: one 1-based index per line.
    pub fn to_text(&self) -> Vec<u8> {
        use std::io::Write;
        let mut out = Vec::with_capacity(self.points.len() * 7);
        for v in &self.points {
            let _ = writeln!(out, "{}", v + 1);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_and_errors_name_file_and_line() {
        let p = Path::new("d/a.vts");
        let v = Vts::parse(b"3\n1\n 2 \n", p, 3).unwrap();
        assert_eq!(v.points, vec![2, 0, 1]);
        assert_eq!(Vts::parse(&v.to_text(), p, 3).unwrap(), v);
        assert_eq!(v.through(&[10, 11, 12]).points, vec![12, 10, 11]);
        let err = |b: &[u8]| Vts::parse(b, p, 3).unwrap_err().to_string();
        assert_eq!(
            err(b"1\n4\n"),
            "d/a.vts:2: vertex 4 out of range (1..=3, the shape's vertices, 1-based)"
        );
        assert_eq!(
            err(b"1\n0\n"),
            "d/a.vts:2: vertex 0 out of range (1..=3, the shape's vertices, 1-based)"
        );
        assert_eq!(
            err(b"1\n2\nx\n"),
            "d/a.vts:3: 'x' is not a 1-based vertex index"
        );
        assert_eq!(
            err(b"1\n\n2\n"),
            "d/a.vts:2: empty line (one 1-based vertex index per line)"
        );
        assert_eq!(err(b""), "d/a.vts: empty file (no template points)");
        assert_eq!(err(b"1\n\xff"), "d/a.vts:2: not text (invalid UTF-8)");
        assert_eq!(Vts::identity(3).to_text(), b"1\n2\n3\n");
    }
}
