//! OFF reader: `OFF`, `NOFF` (normals after the coordinates), `COFF` (colours, ignored),
//! `#` comments and blank lines anywhere, counts on the header line or the next one,
//! polygon faces fan-triangulated (with a warning).

use super::ParseError;
use crate::mesh::Mesh;

/// Lines with content, comments stripped, numbered from 1.
struct Lines<'a> {
    inner: std::iter::Enumerate<std::str::Lines<'a>>,
    last: usize,
}

impl<'a> Lines<'a> {
    fn next_content(&mut self) -> Option<(usize, &'a str)> {
        for (i, line) in self.inner.by_ref() {
            self.last = i + 1;
            let body = line.split('#').next().unwrap_or("").trim();
            if !body.is_empty() {
                return Some((i + 1, body));
            }
        }
        None
    }
}

fn number<T: std::str::FromStr>(tok: &str, line: usize, what: &str) -> Result<T, ParseError> {
    tok.parse::<T>()
        .map_err(|_| ParseError::at(line, format!("{what}: '{tok}' is not a valid number")))
}

/// The mesh and the number of polygons (more than 3 vertices) fan-triangulated.
pub(crate) fn parse_off(bytes: &[u8], faces_required: bool) -> Result<(Mesh, usize), ParseError> {
    let text = super::text(bytes, "binary OFF is not supported")?;
    let mut lines = Lines {
        inner: text.lines().enumerate(),
        last: 0,
    };
    let (hline, header) = lines
        .next_content()
        .ok_or_else(|| ParseError::whole("empty file"))?;
    let mut toks = header.split_ascii_whitespace();
    let magic = toks.next().unwrap_or("");
    let (has_normals, _has_colours) = match magic {
        "OFF" => (false, false),
        "NOFF" => (true, false),
        "COFF" => (false, true),
        "CNOFF" | "NCOFF" => (true, true),
        other => {
            let shown: String = other.chars().take(20).collect();
            return Err(ParseError::at(
                hline,
                format!("not an OFF file: starts with '{shown}' (expected OFF, NOFF or COFF)"),
            ));
        }
    };
    let rest: Vec<&str> = toks.collect();
    if rest.first() == Some(&"BINARY") {
        return Err(ParseError::at(hline, "binary OFF is not supported"));
    }
    let (cline, counts) = if rest.is_empty() {
        lines
            .next_content()
            .ok_or_else(|| ParseError::at(hline, "file ends before the vertex/face counts"))?
    } else {
        (hline, &header[header.find(rest[0]).unwrap_or(0)..])
    };
    let counts: Vec<&str> = counts.split_ascii_whitespace().collect();
    if counts.len() < 2 {
        return Err(ParseError::at(cline, "expected the counts 'V F [E]'"));
    }
    let nv: u64 = number(counts[0], cline, "vertex count")?;
    let nf: u64 = number(counts[1], cline, "face count")?;
    // A vertex line needs at least 6 bytes ("0 0 0\n"), a face line 8: refuse counts the
    // file cannot hold before allocating anything.
    let room = bytes.len() as u64;
    if nv > room / 6 || nf > room / 8 || nv > u64::from(u32::MAX) {
        return Err(ParseError::at(
            cline,
            format!("counts {nv} vertices / {nf} faces cannot fit in a {room}-byte file"),
        ));
    }
    if nv == 0 {
        return Err(ParseError::at(cline, "empty mesh: 0 vertices"));
    }
    if faces_required && nf == 0 {
        return Err(ParseError::at(cline, "empty mesh: 0 faces"));
    }
    let per_vertex = if has_normals { 6 } else { 3 };
    let mut positions = Vec::with_capacity(nv as usize);
    let mut normals = has_normals.then(|| Vec::with_capacity(nv as usize));
    for i in 0..nv {
        let (l, body) = lines.next_content().ok_or_else(|| {
            ParseError::at(lines.last, format!("file ends after {i} of {nv} vertices"))
        })?;
        let mut vals = [0.0f64; 6];
        let mut k = 0;
        for tok in body.split_ascii_whitespace().take(per_vertex) {
            vals[k] = number(tok, l, "coordinate")?;
            k += 1;
        }
        if k < per_vertex {
            return Err(ParseError::at(
                l,
                format!("vertex {i}: expected {per_vertex} numbers, found {k}"),
            ));
        }
        if vals[..per_vertex].iter().any(|x| !x.is_finite()) {
            return Err(ParseError::at(
                l,
                format!("vertex {i}: non-finite coordinate (NaN or infinity)"),
            ));
        }
        positions.push([vals[0], vals[1], vals[2]]);
        if let Some(n) = normals.as_mut() {
            n.push([vals[3], vals[4], vals[5]]);
        }
    }
    let mut triangles = Vec::with_capacity(nf as usize);
    let mut polygons = 0usize;
    for i in 0..nf {
        let (l, body) = lines.next_content().ok_or_else(|| {
            ParseError::at(lines.last, format!("file ends after {i} of {nf} faces"))
        })?;
        let mut toks = body.split_ascii_whitespace();
        let n: usize = number(toks.next().unwrap_or(""), l, "face size")?;
        if n < 3 {
            return Err(ParseError::at(
                l,
                format!("face {i} has {n} vertices (at least 3 needed)"),
            ));
        }
        if n > 1 << 20 {
            return Err(ParseError::at(l, format!("face {i} claims {n} vertices")));
        }
        let mut idx = Vec::with_capacity(n);
        for _ in 0..n {
            let tok = toks.next().ok_or_else(|| {
                ParseError::at(
                    l,
                    format!("face {i}: expected {n} indices, found {}", idx.len()),
                )
            })?;
            let v: u64 = number(tok, l, "vertex index")?;
            if v >= nv {
                return Err(ParseError::at(
                    l,
                    format!("face {i}: vertex index {v} out of range (0..{nv})"),
                ));
            }
            idx.push(v as u32);
        }
        if n > 3 {
            polygons += 1;
        }
        for k in 1..n - 1 {
            triangles.push([idx[0], idx[k], idx[k + 1]]);
        }
    }
    Ok((
        Mesh {
            positions,
            triangles,
            normals,
        },
        polygons,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> Result<Mesh, ParseError> {
        parse_off(s.as_bytes(), true).map(|(m, _)| m)
    }

    #[test]
    fn plain_with_comments_and_quads() {
        let m =
            parse("# hello\nOFF\n\n4 1 0 # counts\n0 0 0\n1 0 0\n1 1 0\n# c\n0 1 0\n4 0 1 2 3\n")
                .unwrap();
        assert_eq!(m.n_vertices(), 4);
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
    }

    #[test]
    fn counts_on_header_line_and_variants() {
        let m = parse("OFF 3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n").unwrap();
        assert_eq!(m.n_faces(), 1);
        let m = parse("NOFF\n3 1 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2\n").unwrap();
        assert_eq!(m.normals.unwrap()[2], [0.0, 0.0, 1.0]);
        let m =
            parse("COFF\n3 1 0\n0 0 0 255 0 0 255\n1 0 0 1 2 3 4\n0 1 0 9 9 9 9\n3 0 1 2 1 1 1\n")
                .unwrap();
        assert_eq!(m.positions[1], [1.0, 0.0, 0.0]);
    }

    #[test]
    fn errors_name_the_line() {
        let e = parse("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n").unwrap_err();
        assert_eq!(e.line, Some(6));
        assert!(e.message.contains("out of range"), "{}", e.message);
        let e = parse("OFF\n3 1 0\n0 0 0\n1 x 0\n").unwrap_err();
        assert_eq!(e.line, Some(4));
        let e = parse("OFF\n3 1 0\n0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n").unwrap_err();
        assert_eq!(e.line, Some(4));
        assert!(e.message.contains("non-finite"));
        let e = parse("OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n").unwrap_err();
        assert!(
            e.message.contains("ends after 1 of 2 faces"),
            "{}",
            e.message
        );
        let e = parse("PLY\n").unwrap_err();
        assert!(e.message.contains("not an OFF file"));
        let e = parse("OFF\n1000000000000 1 0\n").unwrap_err();
        assert!(e.message.contains("cannot fit"));
        let e = parse("OFF\n0 0 0\n").unwrap_err();
        assert!(e.message.contains("empty"));
    }
}
