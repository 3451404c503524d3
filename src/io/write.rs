//! Writers: OFF, OBJ and ASCII PLY. Floats use Rust's shortest round-trip formatting, so
//! reading the file back gives the same f64 bits and the same mesh always gives the same
//! bytes. Files are replaced atomically (temporary file in the target folder + rename).

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

use anyhow::{Context, Result};

use crate::mesh::Mesh;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeshFormat {
    Off,
    Obj,
    Ply,
}

impl MeshFormat {
    /// From the target's extension; OFF when it has none of ours.
    pub fn from_path(path: &Path) -> MeshFormat {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("obj") => MeshFormat::Obj,
            Some("ply") => MeshFormat::Ply,
            _ => MeshFormat::Off,
        }
    }
}

/// Serialises a mesh (positions and triangles; normals are not written).
pub fn mesh_bytes(mesh: &Mesh, format: MeshFormat) -> Vec<u8> {
    let mut s = String::with_capacity(40 * mesh.n_vertices() + 16 * mesh.n_faces());
    let (v, f) = (mesh.n_vertices(), mesh.n_faces());
    match format {
        MeshFormat::Off => {
            let _ = writeln!(s, "OFF\n{v} {f} 0");
        }
        MeshFormat::Ply => {
            let _ = write!(
                s,
                "ply\nformat ascii 1.0\ncomment written by taco\nelement vertex {v}\nproperty double x\n\
                 property double y\nproperty double z\nelement face {f}\n\
                 property list uchar uint vertex_indices\nend_header\n"
            );
        }
        MeshFormat::Obj => {}
    }
    let vprefix = if format == MeshFormat::Obj { "v " } else { "" };
    for p in &mesh.positions {
        let _ = writeln!(s, "{vprefix}{} {} {}", p[0], p[1], p[2]);
    }
    for t in &mesh.triangles {
        let _ = match format {
            MeshFormat::Obj => writeln!(s, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1),
            _ => writeln!(s, "3 {} {} {}", t[0], t[1], t[2]),
        };
    }
    s.into_bytes()
}

/// Writes a mesh in the format its extension names (OFF by default), atomically.
pub fn write_mesh(path: &Path, mesh: &Mesh) -> Result<()> {
    write_atomic(path, &mesh_bytes(mesh, MeshFormat::from_path(path)))
}

/// Name prefix of the temporary files behind atomic writes (suffix `.tmp`).
pub const TEMP_PREFIX: &str = ".taco-";

/// Writes `bytes` to `path` through a temporary file in the same folder and a rename, so a
/// reader (or a killed run) never sees a partial file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut file = AtomicFile::create(path)?;
    file.write_all(bytes)
        .with_context(|| format!("cannot write {}", path.display()))?;
    file.commit()
}

/// A file written as its bytes come, that appears at its path only on
/// [`AtomicFile::commit`] (a temporary file in the same folder, then a rename); dropped
/// uncommitted, it leaves nothing.
pub struct AtomicFile {
    tmp: std::io::BufWriter<tempfile::NamedTempFile>,
    path: std::path::PathBuf,
}

impl AtomicFile {
    pub fn create(path: &Path) -> Result<AtomicFile> {
        let dir = path
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create folder {}", dir.display()))?;
        // The mode of an ordinary new file (0666 less the umask), not tempfile's private
        // 0600: outputs are read by other users of a shared cluster folder.
        let tmp = tempfile::Builder::new()
            .prefix(TEMP_PREFIX)
            .suffix(".tmp")
            .permissions(std::os::unix::fs::PermissionsExt::from_mode(0o666))
            .tempfile_in(dir)
            .with_context(|| format!("cannot create a temporary file in {}", dir.display()))?;
        Ok(AtomicFile {
            tmp: std::io::BufWriter::with_capacity(1 << 20, tmp),
            path: path.to_path_buf(),
        })
    }

    /// Moves the finished file to its path.
    pub fn commit(self) -> Result<()> {
        let path = self.path;
        let tmp = self
            .tmp
            .into_inner()
            .map_err(|e| e.into_error())
            .with_context(|| format!("cannot write {}", path.display()))?;
        tmp.persist(&path)
            .with_context(|| format!("cannot move the temporary file to {}", path.display()))?;
        Ok(())
    }
}

impl std::io::Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.tmp.write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.tmp.flush()
    }
}

/// The files in `dir` (and in its subfolders when `recursive`); none when it cannot be
/// read.
pub fn files_in(dir: &Path, recursive: bool) -> Vec<std::path::PathBuf> {
    fn walk(d: &Path, recursive: bool, acc: &mut Vec<std::path::PathBuf>) {
        for e in std::fs::read_dir(d).into_iter().flatten().flatten() {
            let p = e.path();
            if p.is_dir() {
                if recursive {
                    walk(&p, true, acc);
                }
            } else {
                acc.push(p);
            }
        }
    }
    let mut acc = Vec::new();
    walk(dir, recursive, &mut acc);
    acc
}

/// Removes every file under `dir` that `keep` does not hold, then the subfolders left
/// empty: derived output that an earlier run wrote and this one does not.
pub fn remove_files_except(
    dir: &Path,
    keep: &std::collections::BTreeSet<std::path::PathBuf>,
) -> Result<()> {
    for f in files_in(dir, true) {
        if !keep.contains(&f) {
            std::fs::remove_file(&f)
                .with_context(|| format!("cannot remove stale file {}", f.display()))?;
        }
    }
    fn prune(d: &Path) {
        for e in std::fs::read_dir(d).into_iter().flatten().flatten() {
            if e.path().is_dir() {
                prune(&e.path());
                let _ = std::fs::remove_dir(e.path()); // only succeeds when empty
            }
        }
    }
    prune(dir);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_writes_get_the_mode_of_an_ordinary_file() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (dir.path().join("a"), dir.path().join("b"));
        write_atomic(&a, b"x").unwrap();
        std::fs::write(&b, b"x").unwrap();
        let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode(&a), mode(&b));
    }

    #[test]
    fn round_trip_is_exact_in_every_format() {
        let m = Mesh::new(
            vec![
                [0.1, -2.5e-17, 1.0 / 3.0],
                [1e300, 0.0, -0.0],
                [7.0, 8.25, 9.125],
            ],
            vec![[0, 1, 2]],
        );
        let dir = tempfile::tempdir().unwrap();
        for name in ["a.off", "a.obj", "a.ply"] {
            let p = dir.path().join(name);
            write_mesh(&p, &m).unwrap();
            let back = crate::io::read_mesh(&p).unwrap();
            assert_eq!(back.positions, m.positions, "{name}");
            assert_eq!(back.triangles, m.triangles, "{name}");
        }
        // Shortest round-trip digits in positional notation (Rust's `Display`), −0 kept.
        let big = format!("1{}", "0".repeat(300));
        assert_eq!(
            String::from_utf8(mesh_bytes(&m, MeshFormat::Off)).unwrap(),
            format!(
                "OFF\n3 1 0\n0.1 -0.000000000000000025 0.3333333333333333\n{big} 0 -0\n\
                 7 8.25 9.125\n3 0 1 2\n"
            )
        );
    }
}
