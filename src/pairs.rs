//! Stage 3: ground truth between remeshed poses by composition, and the shared-edge ratio.
//!
//! For an ordered pair (A, B) of one class: π_ÂB̂ = π_BB̂ ∘ π_AB ∘ π_ÂA, i.e. for vertex i of
//! Â: `from_orig_B[gt_AB[to_orig_A[i]]]`; π_AB is the identity on datasets whose poses
//! share connectivity (TOSCA).

use crate::mesh::Mesh;

/// π_ÂB̂ with identity original ground truth.
pub fn compose(to_orig_a: &[u32], from_orig_b: &[u32]) -> Vec<u32> {
    to_orig_a.iter().map(|&v| from_orig_b[v as usize]).collect()
}

/// Vertex adjacency in compressed rows, neighbours sorted: fast edge membership.
pub struct Adjacency {
    offsets: Vec<u32>,
    neighbours: Vec<u32>,
}

impl Adjacency {
    pub fn new(mesh: &Mesh) -> Adjacency {
        let edges = mesh.edges();
        let mut deg = vec![0u32; mesh.n_vertices() + 1];
        for &(i, j) in &edges {
            deg[i as usize + 1] += 1;
            deg[j as usize + 1] += 1;
        }
        for k in 1..deg.len() {
            deg[k] += deg[k - 1];
        }
        let mut fill = deg.clone();
        let mut neighbours = vec![0u32; 2 * edges.len()];
        for &(i, j) in &edges {
            neighbours[fill[i as usize] as usize] = j;
            fill[i as usize] += 1;
            neighbours[fill[j as usize] as usize] = i;
            fill[j as usize] += 1;
        }
        for v in 0..mesh.n_vertices() {
            neighbours[deg[v] as usize..deg[v + 1] as usize].sort_unstable();
        }
        Adjacency {
            offsets: deg,
            neighbours,
        }
    }

    pub fn has_edge(&self, a: u32, b: u32) -> bool {
        let (s, e) = (
            self.offsets[a as usize] as usize,
            self.offsets[a as usize + 1] as usize,
        );
        self.neighbours[s..e].binary_search(&b).is_ok()
    }
}

/// Share of Â's edges (i, j) whose images (π(i), π(j)) are edges of B̂ (1.0 when π is the
/// identity between meshes of one connectivity). `edges_a` are Â's undirected edges.
pub fn shared_edge_ratio(edges_a: &[(u32, u32)], map: &[u32], b: &Adjacency) -> f64 {
    if edges_a.is_empty() {
        return 0.0;
    }
    let kept = edges_a
        .iter()
        .filter(|&&(i, j)| b.has_edge(map[i as usize], map[j as usize]))
        .count();
    kept as f64 / edges_a.len() as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identity_keeps_every_edge_and_composition_is_indexing() {
        let m = crate::synth::torus(10, 6, 2.0, 0.5);
        let id: Vec<u32> = (0..m.n_vertices() as u32).collect();
        assert_eq!(shared_edge_ratio(&m.edges(), &id, &Adjacency::new(&m)), 1.0);
        assert_eq!(compose(&[2, 0, 1], &[10, 11, 12]), vec![12, 10, 11]);
        // A map sending everything to vertex 0 keeps no edge.
        let zero = vec![0u32; m.n_vertices()];
        assert_eq!(
            shared_edge_ratio(&m.edges(), &zero, &Adjacency::new(&m)),
            0.0
        );
    }
}
