//! Mesh files: OFF (plain, `NOFF`, `COFF`), OBJ, PLY (ASCII and binary,
//! through `ply-rs-bw`) and TOSCA's `NAME.vert` + `NAME.tri` pair, each optionally gzipped
//! (`.gz`, detected by its magic bytes). Writers give deterministic bytes (shortest
//! round-trip float formatting) and replace their target atomically.
//!
//! Every read error names the file, the line when there is one, and the problem.

pub mod npy;
mod off;
mod other;
mod write;

use std::fmt;
use std::io::Read;
use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

use crate::mesh::Mesh;

pub use write::{
    files_in, mesh_bytes, remove_files_except, write_atomic, write_mesh, AtomicFile, MeshFormat,
    TEMP_PREFIX,
};

/// Lowercase hex sha256 of `bytes`.
pub fn sha256_hex(bytes: &[u8]) -> String {
    let d = Sha256::digest(bytes);
    d.iter().map(|b| format!("{b:02x}")).collect()
}

/// Reading a mesh failed: where, and why.
#[derive(Debug, thiserror::Error)]
pub struct MeshError {
    pub path: PathBuf,
    /// 1-based line of the problem, when it has one.
    pub line: Option<usize>,
    pub message: String,
}

impl fmt::Display for MeshError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(l) => write!(f, "{}:{}: {}", self.path.display(), l, self.message),
            None => write!(f, "{}: {}", self.path.display(), self.message),
        }
    }
}

/// A parse problem before the file name is attached.
#[derive(Debug)]
pub(crate) struct ParseError {
    pub line: Option<usize>,
    pub message: String,
}

impl ParseError {
    pub(crate) fn at(line: usize, message: impl Into<String>) -> Self {
        ParseError {
            line: Some(line),
            message: message.into(),
        }
    }
    pub(crate) fn whole(message: impl Into<String>) -> Self {
        ParseError {
            line: None,
            message: message.into(),
        }
    }
}

/// Largest decompressed size accepted (a guard against gzip bombs).
const MAX_BYTES: u64 = 8 << 30;

/// Reads a mesh, choosing the parser from the extension (after an optional `.gz`).
pub fn read_mesh(path: &Path) -> Result<Mesh, MeshError> {
    read_checked(path, true)
}

/// Reads a point cloud: the vertices of a mesh file (as [`read_mesh`]), whose faces may
/// be absent (an OFF file with 0 faces, a PLY file without a face element); faces, if
/// any, are kept and checked.
pub fn read_points(path: &Path) -> Result<Mesh, MeshError> {
    read_checked(path, false)
}

fn read_checked(path: &Path, faces_required: bool) -> Result<Mesh, MeshError> {
    let fail = |e: ParseError| MeshError {
        path: path.to_path_buf(),
        line: e.line,
        message: e.message,
    };
    let ext = mesh_extension(path).ok_or_else(|| {
        fail(ParseError::whole(
            "unknown mesh format (expected .off, .obj, .ply, .vert or .tri, optionally .gz)",
        ))
    })?;
    match ext {
        "vert" | "tri" => other::read_tosca(path).map_err(|(p, e)| MeshError {
            path: p,
            line: e.line,
            message: e.message,
        }),
        _ => {
            let bytes = read_bytes(path).map_err(fail)?;
            let (mesh, polygons) = match ext {
                "off" => off::parse_off(&bytes, faces_required),
                "obj" => other::parse_obj(&bytes),
                _ => other::parse_ply(&bytes),
            }
            .map_err(fail)?;
            if polygons > 0 {
                tracing::warn!(
                    "{}: {polygons} polygon faces with more than 3 vertices were fan-triangulated",
                    path.display()
                );
            }
            validate(&mesh, faces_required).map_err(fail)?;
            Ok(mesh)
        }
    }
}

/// The mesh extension of a file name (`off`, `obj`, `ply`, `vert`, `tri`), ignoring `.gz`.
pub fn mesh_extension(path: &Path) -> Option<&'static str> {
    let name = path.file_name()?.to_str()?.to_ascii_lowercase();
    let name = name.strip_suffix(".gz").unwrap_or(&name);
    ["off", "obj", "ply", "vert", "tri"]
        .into_iter()
        .find(|e| name.len() > e.len() + 1 && name.ends_with(&format!(".{e}")))
}

/// File name without the mesh extension and `.gz`: `cat10.off.gz` → `cat10`.
pub fn mesh_stem(path: &Path) -> Option<String> {
    let ext = mesh_extension(path)?;
    let name = path.file_name()?.to_str()?;
    let lower = name.to_ascii_lowercase();
    let cut = if lower.ends_with(".gz") {
        name.len() - 3
    } else {
        name.len()
    };
    Some(name[..cut - ext.len() - 1].to_string())
}

/// File contents, gunzipped when they start with the gzip magic bytes.
/// Why `path` could not be read: that it is a dangling symbolic link (naming its target),
/// or the I/O error `e`.
pub fn read_error(path: &Path, e: &std::io::Error) -> String {
    match std::fs::read_link(path) {
        Ok(target) if !path.exists() => format!(
            "a dangling symbolic link (its target {} is missing)",
            target.display()
        ),
        _ => e.to_string(),
    }
}

pub(crate) fn read_bytes(path: &Path) -> Result<Vec<u8>, ParseError> {
    let raw = std::fs::read(path)
        .map_err(|e| ParseError::whole(format!("cannot read: {}", read_error(path, &e))))?;
    if raw.starts_with(&[0x1f, 0x8b]) {
        let mut out = Vec::new();
        flate2::read::MultiGzDecoder::new(&raw[..])
            .take(MAX_BYTES)
            .read_to_end(&mut out)
            .map_err(|e| ParseError::whole(format!("corrupt gzip data: {e}")))?;
        Ok(out)
    } else if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("gz"))
    {
        Err(ParseError::whole(
            "named .gz but not gzip data (wrong magic bytes)",
        ))
    } else {
        Ok(raw)
    }
}

/// The bytes as UTF-8 text, or an error at the line of the first invalid byte.
pub(crate) fn text<'a>(bytes: &'a [u8], what: &str) -> Result<&'a str, ParseError> {
    std::str::from_utf8(bytes).map_err(|e| {
        let line = bytes[..e.valid_up_to()]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
            + 1;
        ParseError::at(line, format!("{what}: not text (invalid UTF-8)"))
    })
}

/// Checks what every parser must guarantee: vertices (and faces if `faces_required`),
/// finite coordinates, indices in range.
pub(crate) fn validate(mesh: &Mesh, faces_required: bool) -> Result<(), ParseError> {
    if mesh.positions.is_empty() {
        return Err(ParseError::whole("empty mesh: no vertices"));
    }
    if faces_required && mesh.triangles.is_empty() {
        return Err(ParseError::whole("empty mesh: no faces"));
    }
    if let Some(i) = mesh
        .positions
        .iter()
        .position(|p| p.iter().any(|x| !x.is_finite()))
    {
        return Err(ParseError::whole(format!(
            "vertex {i} has a non-finite coordinate"
        )));
    }
    let n = mesh.positions.len() as u64;
    if let Some(t) = mesh
        .triangles
        .iter()
        .position(|t| t.iter().any(|&v| u64::from(v) >= n))
    {
        return Err(ParseError::whole(format!(
            "face {t} refers to a vertex out of range (the mesh has {n} vertices)"
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stems_and_extensions() {
        assert_eq!(
            mesh_stem(Path::new("a/cat10.off.gz")).as_deref(),
            Some("cat10")
        );
        assert_eq!(mesh_stem(Path::new("x.PLY")).as_deref(), Some("x"));
        assert_eq!(mesh_extension(Path::new("dog.tri")), Some("tri"));
        assert_eq!(mesh_extension(Path::new("readme.txt")), None);
        assert_eq!(mesh_extension(Path::new(".off")), None);
    }
}
