//! The triangle mesh every stage shares.
//!
//! Conventions: positions are `f64` in the file's own units; triangles hold 0-based vertex
//! indices in counter-clockwise order as read; normals, when present, are per vertex.

/// A triangle mesh: f64 positions, u32 triangles, optional per-vertex normals.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Mesh {
    pub positions: Vec<[f64; 3]>,
    pub triangles: Vec<[u32; 3]>,
    pub normals: Option<Vec<[f64; 3]>>,
}

/// Axis-aligned bounding box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    pub min: [f64; 3],
    pub max: [f64; 3],
}

impl Aabb {
    /// Length of the box diagonal (0 for an empty box).
    pub fn diagonal(&self) -> f64 {
        let d = sub(self.max, self.min);
        if d.iter().any(|x| *x < 0.0) {
            return 0.0;
        }
        norm(d)
    }
}

impl Mesh {
    pub fn new(positions: Vec<[f64; 3]>, triangles: Vec<[u32; 3]>) -> Self {
        Mesh {
            positions,
            triangles,
            normals: None,
        }
    }

    /// Builds a mesh from packed arrays (xyz per vertex, three indices per triangle).
    pub fn from_flat(positions: &[f64], triangles: &[u32]) -> Self {
        Mesh::new(
            positions
                .chunks_exact(3)
                .map(|c| [c[0], c[1], c[2]])
                .collect(),
            triangles
                .chunks_exact(3)
                .map(|c| [c[0], c[1], c[2]])
                .collect(),
        )
    }

    pub fn n_vertices(&self) -> usize {
        self.positions.len()
    }

    pub fn n_faces(&self) -> usize {
        self.triangles.len()
    }

    /// Area-weighted vertex normals: per vertex the sum of its faces' cross products,
    /// normalised (zero for a vertex on no face of positive area).
    pub fn vertex_normals(&self) -> Vec<[f64; 3]> {
        let mut n = vec![[0.0; 3]; self.n_vertices()];
        for t in &self.triangles {
            let [a, b, c] = t.map(|i| self.positions[i as usize]);
            let f = cross(sub(b, a), sub(c, a));
            for &i in t {
                let v = &mut n[i as usize];
                *v = [v[0] + f[0], v[1] + f[1], v[2] + f[2]];
            }
        }
        n.into_iter()
            .map(|v| {
                let l = norm(v);
                if l > 0.0 {
                    let inv = 1.0 / l;
                    v.map(|x| x * inv)
                } else {
                    v
                }
            })
            .collect()
    }

    /// Mean length of the mesh's edges ([`Self::edges`]; 0 without edges).
    pub fn mean_edge_length(&self) -> f64 {
        let edges = self.edges();
        if edges.is_empty() {
            return 0.0;
        }
        let total: f64 = edges
            .iter()
            .map(|&(a, b)| dist(self.positions[a as usize], self.positions[b as usize]))
            .sum();
        total / edges.len() as f64
    }

    /// Positions packed as x0 y0 z0 x1 … (the layout the C++ bridges take).
    pub fn flat_positions(&self) -> &[f64] {
        self.positions.as_flattened()
    }

    /// Triangles packed as a0 b0 c0 a1 … (the layout the C++ bridges take).
    pub fn flat_triangles(&self) -> &[u32] {
        self.triangles.as_flattened()
    }

    pub fn bbox(&self) -> Aabb {
        bbox_of(&self.positions)
    }

    pub fn bbox_diagonal(&self) -> f64 {
        self.bbox().diagonal()
    }

    /// Total surface area.
    pub fn area(&self) -> f64 {
        self.triangles.iter().map(|t| self.triangle_area(t)).sum()
    }

    pub fn triangle_area(&self, t: &[u32; 3]) -> f64 {
        let [a, b, c] = t.map(|v| self.positions[v as usize]);
        0.5 * norm(cross(sub(b, a), sub(c, a)))
    }

    /// Area-weighted surface centroid (mean of the triangle centroids weighted by area).
    pub fn surface_centroid(&self) -> [f64; 3] {
        let mut acc = [0.0; 3];
        let mut total = 0.0;
        for t in &self.triangles {
            let w = self.triangle_area(t);
            for v in t {
                let p = self.positions[*v as usize];
                for k in 0..3 {
                    acc[k] += w * p[k] / 3.0;
                }
            }
            total += w;
        }
        if total > 0.0 {
            acc.map(|x| x / total)
        } else {
            [0.0; 3]
        }
    }

    /// Undirected edges `(i, j)` with `i < j`, sorted.
    pub fn edges(&self) -> Vec<(u32, u32)> {
        let mut e: Vec<(u32, u32)> = self
            .triangles
            .iter()
            .flat_map(|t| (0..3).map(move |k| ordered(t[k], t[(k + 1) % 3])))
            .collect();
        e.sort_unstable();
        e.dedup();
        e
    }

    /// Number of distinct neighbours of every vertex.
    pub fn vertex_degrees(&self) -> Vec<u32> {
        let mut deg = vec![0u32; self.n_vertices()];
        for (i, j) in self.edges() {
            deg[i as usize] += 1;
            deg[j as usize] += 1;
        }
        deg
    }
}

pub(crate) fn ordered(a: u32, b: u32) -> (u32, u32) {
    if a < b {
        (a, b)
    } else {
        (b, a)
    }
}

pub fn bbox_of(points: &[[f64; 3]]) -> Aabb {
    let mut b = Aabb {
        min: [f64::INFINITY; 3],
        max: [f64::NEG_INFINITY; 3],
    };
    for p in points {
        for (k, &x) in p.iter().enumerate() {
            b.min[k] = b.min[k].min(x);
            b.max[k] = b.max[k].max(x);
        }
    }
    b
}

pub fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

pub fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

pub fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

/// Two unit vectors that complete the direction of `axis` (any length but 0) to a
/// right-handed orthonormal basis: x ⊥ axis from a helper axis, then y = axis × x.
pub fn tangent_basis(axis: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let l = norm(axis);
    let axis = axis.map(|c| c / l);
    let helper = if axis[0].abs() > 0.9 {
        [0.0, 1.0, 0.0]
    } else {
        [1.0, 0.0, 0.0]
    };
    let x = cross(helper, axis);
    let lx = norm(x);
    let x = x.map(|c| c / lx);
    (x, cross(axis, x))
}

pub fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    norm(sub(a, b))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_square() -> Mesh {
        Mesh::new(
            vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [1.0, 1.0, 0.0],
                [0.0, 1.0, 0.0],
            ],
            vec![[0, 1, 2], [0, 2, 3]],
        )
    }

    #[test]
    fn square_measures() {
        let m = unit_square();
        assert_eq!(m.area(), 1.0);
        assert!((m.bbox_diagonal() - 2f64.sqrt()).abs() < 1e-15);
        assert_eq!(m.edges(), vec![(0, 1), (0, 2), (0, 3), (1, 2), (2, 3)]);
        assert_eq!(m.vertex_degrees(), vec![3, 2, 3, 2]);
        let c = m.surface_centroid();
        assert!((c[0] - 0.5).abs() < 1e-15 && (c[1] - 0.5).abs() < 1e-15);
    }

    #[test]
    fn flat_round_trip() {
        let m = unit_square();
        assert_eq!(Mesh::from_flat(m.flat_positions(), m.flat_triangles()), m);
    }
}
