//! The manifest of a build folder (`OUT/manifest.json`), written by [`crate::build`] and
//! read by [`crate::eval`]: what was built, from what, with which code and parameters, and
//! the sha256 of every input read and every output file claimed.
//!
//! A build folder holds exactly the files its manifest lists ([`Manifest::files`]) under
//! `shapes/`, `maps/`, `pairs/` and `vts/`; `report/` belongs to `taco eval`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::io::write_atomic;
use crate::remesh::{RemeshParams, RemeshStats};
use crate::track::Track;
use crate::Versions;

pub const MANIFEST: &str = "manifest.json";

/// A triangle's vertices in increasing order: the triangle regardless of its winding.
pub fn unwound(t: [u32; 3]) -> [u32; 3] {
    let mut t = t;
    t.sort_unstable();
    t
}

/// sha256 of a triangle array, face by face in order, each triangle's vertex indices
/// sorted (little-endian u32 triples): two meshes have the same connectivity, face for face,
/// exactly when these digests are equal. Winding is ignored because a dataset may flip the
/// orientation of some faces between poses of one triangulation (TOSCA's centaur3 does).
pub fn connectivity_sha256(triangles: &[[u32; 3]]) -> String {
    let mut h = Sha256::new();
    for t in triangles {
        for v in unwound(*t) {
            h.update(v.to_le_bytes());
        }
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// One shape of the build.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShapeRecord {
    pub name: String,
    pub class: String,
    /// Input file name (inside the input folder).
    pub input: String,
    pub input_sha256: String,
    /// [`connectivity_sha256`] of the original: the identity ground truth check.
    pub connectivity_sha256: String,
    pub vertices: usize,
    pub faces: usize,
    pub ls3_vertices: usize,
    pub ls3_faces: usize,
    pub remesh_vertices: usize,
    pub remesh_faces: usize,
    pub stats: RemeshStats,
    pub maps_seconds: f64,
    /// Vertex count of the shape's data when it is not vertex for vertex the remesh's: the
    /// part (`partial`) or the point cloud (`pointcloud`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub data_vertices: Option<usize>,
    /// Output path (relative to OUT) → sha256: the remesh and both maps.
    pub outputs: BTreeMap<String, String>,
}

impl ShapeRecord {
    /// Path of the remesh, relative to OUT.
    pub fn remesh_path(&self) -> String {
        format!("shapes/{}.off", self.name)
    }

    /// Path of what the methods get of this shape on TACO, relative to OUT: the track's
    /// data (`data/NAME.off`) when the build wrote one that is vertex for vertex the
    /// remesh's (`noise`), else the remesh. Maps and ground truth index both.
    pub fn data_path(&self) -> String {
        let data = data_path(&self.name);
        if self.outputs.contains_key(&data) && self.data_vertices.is_none() {
            data
        } else {
            self.remesh_path()
        }
    }

    /// Path of the shape's data on a track whose data has vertices of its own (the part on
    /// `partial`, the point cloud on `pointcloud`: `data/NAME.off`), relative to OUT.
    pub fn derived_path(&self) -> Option<String> {
        self.data_vertices.map(|_| data_path(&self.name))
    }
}

/// Where a track's data of shape `name` is written, relative to OUT.
pub fn data_path(name: &str) -> String {
    format!("data/{name}.off")
}

/// Where a track with derived data writes π_XM̂ of shape `name` (per vertex of the part or
/// point of the cloud X, its 0-based remesh vertex: the inclusion, or the nearest), relative
/// to OUT.
pub fn to_remesh_path(name: &str) -> String {
    format!("data/{name}.to_remesh.txt")
}

/// Where the `pointcloud` track writes π_M̂X of shape `name` (per remesh vertex, its
/// nearest 0-based point of the cloud X), relative to OUT.
pub fn from_remesh_path(name: &str) -> String {
    format!("data/{name}.from_remesh.txt")
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RatioStats {
    pub mean: f64,
    pub min: f64,
    pub max: f64,
}

/// How the original poses of a class correspond, as established by the build.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum ClassGroundTruth {
    /// All poses have identical triangle arrays: vertex i of one is vertex i of every
    /// other. Pair maps `pairs/A/B.txt` are written (unless `--pairs none`), and
    /// `vts/NAME.vts` lists every original vertex as a template point.
    Identity,
    /// Explicit correspondences to template points (`--vts DIR`): `vts/NAME.vts` maps the
    /// same template points into each remesh; no pair maps are written.
    Vts {
        template_points: usize,
        /// Input `.vts` file name → sha256.
        inputs: BTreeMap<String, String>,
    },
    /// The class was refused (see `failures`): no ground truth, no pairs, no `vts/`.
    Refused,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClassRecord {
    pub name: String,
    pub shapes: Vec<String>,
    pub ground_truth: ClassGroundTruth,
    /// Ordered pairs measured (and written unless `--pairs none`).
    pub pairs: usize,
    /// Over the ordered pairs of the class (`docs/ground-truth.md`).
    pub shared_edge_ratio: Option<RatioStats>,
}

#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Failure {
    /// Shape name, class name, or `pair A/B`.
    pub name: String,
    pub error: String,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    pub versions: Versions,
    /// The input folder: relative to OUT when both are on one file tree, else absolute.
    pub input: String,
    /// The `--vts` folder, same convention.
    pub vts_input: Option<String>,
    pub params: RemeshParams,
    /// The challenge track ([`Track`]; absent: `paper`).
    #[serde(default, skip_serializing_if = "Track::is_paper")]
    pub track: Track,
    pub class_regex: Option<String>,
    pub pairs_written: bool,
    /// Sorted by name.
    pub shapes: Vec<ShapeRecord>,
    pub classes: Vec<ClassRecord>,
    /// Pair file (relative to OUT) → sha256.
    pub pairs: BTreeMap<String, String>,
    /// Correspondence file `vts/NAME.vts` (relative to OUT) → sha256.
    pub vts: BTreeMap<String, String>,
    pub failures: Vec<Failure>,
    pub seconds: f64,
}

impl Manifest {
    pub fn read(out: &Path) -> Result<Manifest> {
        let p = out.join(MANIFEST);
        let bytes = std::fs::read(&p).with_context(|| {
            format!(
                "{} is not a taco build folder (cannot read {MANIFEST}): run `taco build` first",
                out.display()
            )
        })?;
        serde_json::from_slice(&bytes).with_context(|| {
            format!(
                "{} is not a manifest of this taco version: rebuild with `taco build`",
                p.display()
            )
        })
    }

    pub fn write(&self, out: &Path) -> Result<()> {
        let mut bytes = serde_json::to_vec_pretty(self)?;
        bytes.push(b'\n');
        write_atomic(&out.join(MANIFEST), &bytes)
    }

    /// Every output file the manifest claims (relative to OUT) with its sha256.
    pub fn files(&self) -> impl Iterator<Item = (&String, &String)> {
        self.shapes
            .iter()
            .flat_map(|s| s.outputs.iter())
            .chain(self.pairs.iter())
            .chain(self.vts.iter())
    }

    /// The input folder, resolved against OUT when it is relative.
    pub fn input_dir(&self, out: &Path) -> PathBuf {
        out.join(&self.input)
    }
}

/// `target` as stored in a manifest of `out`: relative to `out` when both resolve on one
/// file tree, absolute otherwise.
pub fn path_for_manifest(target: &Path, out: &Path) -> String {
    let abs = std::fs::canonicalize(target).unwrap_or_else(|_| target.to_path_buf());
    std::fs::canonicalize(out)
        .ok()
        .and_then(|o| pathdiff::diff_paths(&abs, o))
        .unwrap_or(abs)
        .display()
        .to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_paths_and_digests() {
        let dir = tempfile::tempdir().unwrap();
        let (input, out) = (dir.path().join("data/in"), dir.path().join("runs/out"));
        std::fs::create_dir_all(&input).unwrap();
        std::fs::create_dir_all(&out).unwrap();
        let rel = path_for_manifest(&input, &out);
        assert_eq!(rel, "../../data/in");
        assert_eq!(
            std::fs::canonicalize(out.join(&rel)).unwrap(),
            std::fs::canonicalize(&input).unwrap()
        );
        assert_eq!(
            crate::io::sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
        assert_eq!(
            connectivity_sha256(&[[0, 1, 2], [2, 3, 1]]),
            connectivity_sha256(&[[0, 2, 1], [1, 3, 2]]),
            "winding is ignored"
        );
        assert_ne!(
            connectivity_sha256(&[[0, 1, 2], [2, 3, 1]]),
            connectivity_sha256(&[[2, 3, 1], [0, 1, 2]]),
            "face order is not"
        );
        assert_ne!(
            connectivity_sha256(&[[0, 1, 2]]),
            connectivity_sha256(&[[0, 1, 3]])
        );
    }
}
