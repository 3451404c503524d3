//! What the stages read and write in a build folder, below every stage: the cache of keyed
//! records ([`cache`]), the eigenbasis cache ([`eigen`]), the build folder with its two
//! datasets and pairs ([`folder`]), the layout of matched maps ([`matches`]), and reads
//! verified against the digests the manifest recorded ([`verified_read`]).

pub mod cache;
pub mod eigen;
pub mod folder;
pub mod matches;

use std::path::Path;

use anyhow::{bail, Context, Result};

use crate::io::sha256_hex;

/// Reads `path` and checks it against the sha256 the manifest recorded (`what` names the
/// file's role in errors: "original", "remesh", "map"); returns its bytes and digest.
pub fn verified_read(
    path: &Path,
    sha256: Option<&String>,
    what: &str,
) -> Result<(Vec<u8>, String)> {
    let bytes = std::fs::read(path).with_context(|| format!("{}: cannot read", path.display()))?;
    let actual = sha256_hex(&bytes);
    match sha256 {
        Some(expected) if *expected == actual => Ok((bytes, actual)),
        Some(_) => bail!(
            "{}: the {what} changed since the build (sha256 differs from the manifest): \
             rebuild, or restore the file",
            path.display()
        ),
        None => bail!("{}: the manifest records no digest for it", path.display()),
    }
}

/// [`verified_read`] for a file whose bytes are read again later (a mesh): its digest.
pub fn verify(path: &Path, sha256: Option<&String>, what: &str) -> Result<String> {
    verified_read(path, sha256, what).map(|(_, sha)| sha)
}

/// A vertex map file (`maps/`, `pairs/`), verified, parsed: `len` entries below `bound`.
pub fn verified_map(
    path: &Path,
    sha256: Option<&String>,
    len: usize,
    bound: usize,
) -> Result<(Vec<u32>, String)> {
    let (bytes, sha) = verified_read(path, sha256, "map")?;
    let map =
        crate::maps::from_text(&bytes, len, bound).with_context(|| path.display().to_string())?;
    Ok((map, sha))
}
