//! A folder of meshes as a shape-matching dataset.
//!
//! Shape name = file stem (`cat10.off.gz` → `cat10`). Class = the name without its
//! trailing digits and the separator before them (`cat10` → `cat`, `walk-01` → `walk`), or
//! the first capture group of a user regex (`--class-regex '^([a-z]+)_'`). Pairs are the ordered pairs
//! (A, B), A ≠ B, of one class, in name order. Which ground truth a class has (identity
//! when its poses share one triangulation, or explicit `.vts` correspondences) is decided
//! by the build, from the shapes' contents ([`crate::build`]).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use regex_lite::Regex;

use crate::io::{mesh_extension, mesh_stem};

/// One shape of a dataset.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Shape {
    pub name: String,
    pub class: String,
    pub path: PathBuf,
}

/// The input folder of a build: its shapes and their classes (the two datasets of a build
/// folder, TOSCA and TACO, are [`crate::store::folder::Dataset`]).
#[derive(Clone, Debug)]
pub struct ShapeFolder {
    /// Sorted by name.
    pub shapes: Vec<Shape>,
}

/// The default class rule: everything before the trailing digits and one separator
/// (`cat10` → `cat`, `walk-01` → `walk`, `run_3` → `run`).
pub fn default_class_regex() -> Regex {
    Regex::new(r"^(.*?)[-_ ]?\d*$").expect("valid regex")
}

/// The class of a shape name under `re` (its first capture group; the whole name if the
/// regex does not match or captures nothing).
pub fn class_of(name: &str, re: &Regex) -> String {
    match re.captures(name).and_then(|c| c.get(1)) {
        Some(m) if !m.as_str().is_empty() => m.as_str().to_string(),
        _ => name.to_string(),
    }
}

impl ShapeFolder {
    /// Every mesh file in `dir` (not recursive), `.vert`/`.tri` pairs counted once. An entry
    /// named like a mesh that cannot be opened (a dangling symbolic link, no permission) is
    /// kept as a shape, so that reading it fails by name; folders and other non-files are
    /// passed over.
    pub fn scan(dir: &Path, class_regex: Option<&Regex>) -> Result<ShapeFolder> {
        let default = default_class_regex();
        let re = class_regex.unwrap_or(&default);
        let entries = std::fs::read_dir(dir)
            .with_context(|| format!("cannot list dataset folder {}", dir.display()))?;
        let mut by_name: BTreeMap<String, PathBuf> = BTreeMap::new();
        for e in entries {
            let path = e
                .with_context(|| format!("cannot list {}", dir.display()))?
                .path();
            if std::fs::metadata(&path).is_ok_and(|m| !m.is_file()) {
                continue;
            }
            let (Some(ext), Some(name)) = (mesh_extension(&path), mesh_stem(&path)) else {
                continue;
            };
            if ext == "tri" {
                continue; // read through its .vert sibling
            }
            if let Some(other) = by_name.insert(name.clone(), path.clone()) {
                bail!(
                    "two files define shape '{name}': {} and {}",
                    other.display(),
                    path.display()
                );
            }
        }
        if by_name.is_empty() {
            bail!(
                "no mesh files (.off, .obj, .ply, .vert, optionally .gz) in {}",
                dir.display()
            );
        }
        let shapes = by_name
            .into_iter()
            .map(|(name, path)| Shape {
                class: class_of(&name, re),
                name,
                path,
            })
            .collect();
        Ok(ShapeFolder { shapes })
    }

    /// Keeps the shapes whose name matches `re`.
    pub fn filter(&mut self, re: &Regex) {
        self.shapes.retain(|s| re.is_match(&s.name));
    }

    /// Class name → indices into `shapes`, classes in name order.
    pub fn classes(&self) -> BTreeMap<&str, Vec<usize>> {
        let mut out: BTreeMap<&str, Vec<usize>> = BTreeMap::new();
        for (i, s) in self.shapes.iter().enumerate() {
            out.entry(&s.class).or_default().push(i);
        }
        out
    }

    /// Ordered same-class pairs (indices into `shapes`), A ≠ B, sorted by (A, B) name.
    pub fn pairs(&self) -> Vec<(usize, usize)> {
        let mut out = Vec::new();
        for members in self.classes().values() {
            for &a in members {
                for &b in members {
                    if a != b {
                        out.push((a, b));
                    }
                }
            }
        }
        out.sort_by(|x, y| {
            (&self.shapes[x.0].name, &self.shapes[x.1].name)
                .cmp(&(&self.shapes[y.0].name, &self.shapes[y.1].name))
        });
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ds(names: &[&str], re: Option<&Regex>) -> ShapeFolder {
        let dir = tempfile::tempdir().unwrap();
        for n in names {
            std::fs::write(dir.path().join(n), b"").unwrap();
        }
        ShapeFolder::scan(dir.path(), re).unwrap()
    }

    #[test]
    fn classes_and_pairs() {
        let d = ds(
            &[
                "cat0.off",
                "cat10.off.gz",
                "dog1.ply",
                "wolf2.obj",
                "wolf1.vert",
                "wolf1.tri",
                "notes.txt",
            ],
            None,
        );
        let names: Vec<_> = d
            .shapes
            .iter()
            .map(|s| (s.name.as_str(), s.class.as_str()))
            .collect();
        assert_eq!(
            names,
            vec![
                ("cat0", "cat"),
                ("cat10", "cat"),
                ("dog1", "dog"),
                ("wolf1", "wolf"),
                ("wolf2", "wolf")
            ]
        );
        let pairs: Vec<_> = d
            .pairs()
            .iter()
            .map(|&(a, b)| (d.shapes[a].name.clone(), d.shapes[b].name.clone()))
            .collect();
        assert_eq!(pairs.len(), 4);
        assert_eq!(pairs[0], ("cat0".into(), "cat10".into()));
        assert_eq!(pairs[3], ("wolf2".into(), "wolf1".into()));
    }

    #[test]
    fn custom_class_regex() {
        let d = ds(&["walk-01.off", "walk-02.off", "run_1.off"], None);
        assert_eq!(
            d.classes().keys().copied().collect::<Vec<_>>(),
            vec!["run", "walk"]
        );
        let re = Regex::new(r"^([a-z]+)_").unwrap();
        let d = ds(&["walk_a1.off", "walk_b2.off", "run_x.off"], Some(&re));
        assert_eq!(
            d.classes().keys().copied().collect::<Vec<_>>(),
            vec!["run", "walk"]
        );
    }

    #[test]
    fn duplicate_names_are_an_error() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("a1.off"), b"").unwrap();
        std::fs::write(dir.path().join("a1.ply"), b"").unwrap();
        assert!(ShapeFolder::scan(dir.path(), None).is_err());
    }
}
