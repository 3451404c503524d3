//! Stage 2: nearest-neighbour maps between a shape M and its remesh M̂ (FLANN, exact).
//!
//! `to_orig` = π_M̂M: for each remesh vertex, the 0-based index of its nearest original
//! vertex. `from_orig` = π_MM̂: for each original vertex, its nearest remesh vertex. Ties go
//! to the lowest index (see [`crate::nn`]).

use anyhow::Result;

use crate::mesh::Mesh;
use crate::nn::nearest_map;

#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Maps {
    /// π_M̂M, one entry per remesh vertex.
    pub to_orig: Vec<u32>,
    /// π_MM̂, one entry per original vertex.
    pub from_orig: Vec<u32>,
}

pub fn compute(original: &Mesh, remesh: &Mesh) -> Result<Maps> {
    Ok(Maps {
        to_orig: nearest_map(&original.positions, &remesh.positions)?,
        from_orig: nearest_map(&remesh.positions, &original.positions)?,
    })
}

/// A map as text: one 0-based index per line.
pub fn to_text(map: &[u32]) -> Vec<u8> {
    use std::io::Write;
    let mut out = Vec::with_capacity(map.len() * 7);
    for v in map {
        let _ = writeln!(out, "{v}");
    }
    out
}

/// Parses [`to_text`]'s format; `len` = expected entries, `bound` = exclusive index bound.
pub fn from_text(bytes: &[u8], len: usize, bound: usize) -> Result<Vec<u32>> {
    let text = std::str::from_utf8(bytes)?;
    let map: Vec<u32> = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            let v: u32 = l
                .trim()
                .parse()
                .map_err(|_| anyhow::anyhow!("line {}: '{l}' is not an index", i + 1))?;
            anyhow::ensure!(
                (v as usize) < bound,
                "line {}: index {v} out of range (0..{bound})",
                i + 1
            );
            Ok(v)
        })
        .collect::<Result<_>>()?;
    anyhow::ensure!(map.len() == len, "{} entries, expected {len}", map.len());
    Ok(map)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn maps_of_a_mesh_and_a_permuted_copy() {
        let m = crate::synth::icosphere(1, 1.0);
        let n = m.n_vertices() as u32;
        // Reverse the vertex order: the maps are that permutation both ways.
        let rev = Mesh::new(m.positions.iter().rev().copied().collect(), vec![[0, 1, 2]]);
        let maps = compute(&m, &rev).unwrap();
        assert!(maps
            .to_orig
            .iter()
            .enumerate()
            .all(|(i, &j)| j == n - 1 - i as u32));
        assert!(maps
            .from_orig
            .iter()
            .enumerate()
            .all(|(i, &j)| j == n - 1 - i as u32));
        let text = to_text(&maps.to_orig);
        assert_eq!(
            from_text(&text, n as usize, n as usize).unwrap(),
            maps.to_orig
        );
        assert!(from_text(&text, n as usize, 3).is_err());
    }
}
