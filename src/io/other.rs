//! OBJ, PLY (through `ply-rs-bw`) and TOSCA's `.vert`/`.tri` readers.

use std::path::{Path, PathBuf};

use ply_rs_bw::parser::Parser;
use ply_rs_bw::ply::{DefaultElement, Property};

use super::{read_bytes, validate, ParseError};
use crate::mesh::Mesh;

/// OBJ: `v` and `f` records (`i`, `i/t`, `i//n`, `i/t/n`, negative = relative), vertices
/// in file order, polygons fan-triangulated; everything else (normals, texture
/// coordinates, groups, materials) is ignored. `tobj` is not used here because it renumbers
/// vertices by first use, and correspondences need the file's own vertex indices.
/// The mesh and the number of polygons (more than 3 vertices) fan-triangulated.
pub(crate) fn parse_obj(bytes: &[u8]) -> Result<(Mesh, usize), ParseError> {
    let text = super::text(bytes, "invalid OBJ")?;
    let mut mesh = Mesh::default();
    let mut polygons = 0usize;
    for (i, raw) in text.lines().enumerate() {
        let l = i + 1;
        let line = raw.split('#').next().unwrap_or("");
        let mut toks = line.split_ascii_whitespace();
        match toks.next() {
            Some("v") => {
                let mut p = [0.0; 3];
                for c in &mut p {
                    let t = toks.next().ok_or_else(|| {
                        ParseError::at(l, "invalid OBJ: vertex needs 3 coordinates")
                    })?;
                    *c = t.parse().map_err(|_| {
                        ParseError::at(l, format!("invalid OBJ: '{t}' is not a valid number"))
                    })?;
                }
                if p.iter().any(|x: &f64| !x.is_finite()) {
                    return Err(ParseError::at(
                        l,
                        "invalid OBJ: non-finite coordinate (NaN or infinity)",
                    ));
                }
                mesh.positions.push(p);
            }
            Some("f") => {
                let n = mesh.positions.len() as i64;
                let idx = toks
                    .map(|t| {
                        let first = t.split('/').next().unwrap_or("");
                        let v: i64 = first.parse().map_err(|_| {
                            ParseError::at(
                                l,
                                format!("invalid OBJ: '{t}' is not a vertex reference"),
                            )
                        })?;
                        let v = if v < 0 { n + v } else { v - 1 };
                        if v < 0 || v >= n {
                            return Err(ParseError::at(
                                l,
                                format!("invalid OBJ: vertex {first} out of range (1..={n})"),
                            ));
                        }
                        Ok(v as u32)
                    })
                    .collect::<Result<Vec<u32>, _>>()?;
                if idx.len() < 3 {
                    return Err(ParseError::at(
                        l,
                        format!(
                            "invalid OBJ: face has {} vertices (at least 3 needed)",
                            idx.len()
                        ),
                    ));
                }
                polygons += usize::from(idx.len() > 3);
                for k in 1..idx.len() - 1 {
                    mesh.triangles.push([idx[0], idx[k], idx[k + 1]]);
                }
            }
            _ => {}
        }
    }
    Ok((mesh, polygons))
}

fn scalar(p: &Property) -> Option<f64> {
    Some(match *p {
        Property::Char(v) => v.into(),
        Property::UChar(v) => v.into(),
        Property::Short(v) => v.into(),
        Property::UShort(v) => v.into(),
        Property::Int(v) => v.into(),
        Property::UInt(v) => v.into(),
        Property::Float(v) => v.into(),
        Property::Double(v) => v,
        _ => return None,
    })
}

fn index_list(p: &Property) -> Option<Vec<i64>> {
    Some(match p {
        Property::ListChar(v) => v.iter().map(|&x| x.into()).collect(),
        Property::ListUChar(v) => v.iter().map(|&x| x.into()).collect(),
        Property::ListShort(v) => v.iter().map(|&x| x.into()).collect(),
        Property::ListUShort(v) => v.iter().map(|&x| x.into()).collect(),
        Property::ListInt(v) => v.iter().map(|&x| x.into()).collect(),
        Property::ListUInt(v) => v.iter().map(|&x| x.into()).collect(),
        _ => return None,
    })
}

/// PLY (ASCII, binary little- or big-endian): `vertex` x/y/z, `face` vertex_indices.
/// The mesh and the number of polygons (more than 3 vertices) fan-triangulated.
pub(crate) fn parse_ply(bytes: &[u8]) -> Result<(Mesh, usize), ParseError> {
    let parser = Parser::<DefaultElement>::new();
    let ply = parser
        .read_ply(&mut &bytes[..])
        .map_err(|e| match e.line() {
            Some(l) => ParseError::at(l, format!("invalid PLY: {e}")),
            None => ParseError::whole(format!("invalid PLY: {e}")),
        })?;
    let verts = ply
        .payload
        .get("vertex")
        .ok_or_else(|| ParseError::whole("PLY has no 'vertex' element"))?;
    // No face element: a point cloud (a mesh reader then finds no faces).
    let no_faces = Vec::new();
    let faces = ply.payload.get("face").unwrap_or(&no_faces);
    let mut mesh = Mesh::default();
    for (i, v) in verts.iter().enumerate() {
        let c = |k: &str| {
            v.get(k)
                .and_then(scalar)
                .ok_or_else(|| ParseError::whole(format!("PLY vertex {i} has no numeric '{k}'")))
        };
        mesh.positions.push([c("x")?, c("y")?, c("z")?]);
    }
    let n = mesh.positions.len() as i64;
    let mut polygons = 0usize;
    for (i, f) in faces.iter().enumerate() {
        let idx = f
            .get("vertex_indices")
            .or_else(|| f.get("vertex_index"))
            .and_then(index_list)
            .ok_or_else(|| {
                ParseError::whole(format!("PLY face {i} has no 'vertex_indices' list"))
            })?;
        if idx.len() < 3 {
            return Err(ParseError::whole(format!(
                "PLY face {i} has {} vertices (at least 3 needed)",
                idx.len()
            )));
        }
        if let Some(bad) = idx.iter().find(|&&v| v < 0 || v >= n) {
            return Err(ParseError::whole(format!(
                "PLY face {i}: vertex index {bad} out of range (0..{n})"
            )));
        }
        polygons += usize::from(idx.len() > 3);
        for k in 1..idx.len() - 1 {
            mesh.triangles
                .push([idx[0] as u32, idx[k] as u32, idx[k + 1] as u32]);
        }
    }
    Ok((mesh, polygons))
}

/// Sibling file of a TOSCA pair: `wolf0.vert` ↔ `wolf0.tri` (keeping a `.gz` suffix if the
/// sibling has one).
fn sibling(path: &Path, ext: &str) -> PathBuf {
    let stem = super::mesh_stem(path).unwrap_or_default();
    let dir = path.parent().unwrap_or(Path::new(""));
    let plain = dir.join(format!("{stem}.{ext}"));
    let gz = dir.join(format!("{stem}.{ext}.gz"));
    if !plain.exists() && gz.exists() {
        gz
    } else {
        plain
    }
}

/// TOSCA's ASCII pair: `NAME.vert` (x y z per line) and `NAME.tri` (1-based i j k per line).
pub(crate) fn read_tosca(path: &Path) -> Result<Mesh, (PathBuf, ParseError)> {
    let vert = sibling(path, "vert");
    let tri = sibling(path, "tri");
    let positions = read_rows::<f64>(&vert, "coordinate").map_err(|e| (vert.clone(), e))?;
    let rows = read_rows::<u64>(&tri, "vertex index").map_err(|e| (tri.clone(), e))?;
    let n = positions.len() as u64;
    let mut triangles = Vec::with_capacity(rows.len());
    for (line, r) in rows.iter().enumerate() {
        if let Some(bad) = r.iter().find(|&&v| v == 0 || v > n) {
            return Err((
                tri.clone(),
                ParseError::at(
                    line + 1,
                    format!("vertex index {bad} out of range (1..={n}, 1-based)"),
                ),
            ));
        }
        triangles.push(r.map(|v| (v - 1) as u32));
    }
    if let Some(i) = positions
        .iter()
        .position(|p| p.iter().any(|x| !x.is_finite()))
    {
        return Err((
            vert,
            ParseError::at(i + 1, "non-finite coordinate (NaN or infinity)"),
        ));
    }
    let mesh = Mesh::new(positions, triangles);
    validate(&mesh, true).map_err(|e| (path.to_path_buf(), e))?;
    Ok(mesh)
}

/// Three numbers per non-blank line.
fn read_rows<T: std::str::FromStr + Copy + Default>(
    path: &Path,
    what: &str,
) -> Result<Vec<[T; 3]>, ParseError> {
    let bytes = read_bytes(path)?;
    let text = super::text(&bytes, "TOSCA file")?;
    let mut rows = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let toks: Vec<&str> = line.split_ascii_whitespace().collect();
        if toks.is_empty() {
            continue;
        }
        if toks.len() != 3 {
            return Err(ParseError::at(
                i + 1,
                format!("expected 3 numbers, found {}", toks.len()),
            ));
        }
        let mut row = [T::default(); 3];
        for (k, t) in toks.iter().enumerate() {
            row[k] = t.parse().map_err(|_| {
                ParseError::at(i + 1, format!("{what}: '{t}' is not a valid number"))
            })?;
        }
        rows.push(row);
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn obj_quads_triangulated() {
        let (m, polygons) = parse_obj(b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n").unwrap();
        assert_eq!(polygons, 1);
        assert_eq!(m.n_vertices(), 4);
        assert_eq!(m.n_faces(), 2);
    }

    #[test]
    fn ply_ascii_and_binary() {
        let ascii = b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
        let (m, _) = parse_ply(ascii).unwrap();
        assert_eq!(m.triangles, vec![[0, 1, 2]]);
        let mut bin = b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\nproperty double z\nelement face 1\nproperty list uchar uint vertex_indices\nend_header\n".to_vec();
        for p in [[0.0f64, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.5]] {
            for c in p {
                bin.extend_from_slice(&c.to_le_bytes());
            }
        }
        bin.push(3);
        for i in [0u32, 1, 2] {
            bin.extend_from_slice(&i.to_le_bytes());
        }
        let (m, _) = parse_ply(&bin).unwrap();
        assert_eq!(m.positions[2], [0.0, 1.0, 0.5]);
        assert!(parse_ply(&ascii[..ascii.len() - 8]).is_err());
    }
}
