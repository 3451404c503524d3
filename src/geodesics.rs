//! Geodesic distances (`docs/metrics.md`): the heat method (Crane, Weischedel,
//! Wardetzky 2013) on the intrinsic Delaunay triangulation, one pair of sparse LDLᵀ
//! factorisations per mesh reused for blocks of sources ([`HeatGeodesics`], like
//! geometry-central's `HeatMethodDistanceSolver`), geodesic farthest-point sampling, and the
//! geodesic distortion of a vertex map (the paper's eq. 4).
//!
//! Conventions: 0-based vertex indices; distances in the mesh's own units; a distance field
//! of B sources over n vertices is n×B, column-major (column j = distances from source j).

use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap};

use anyhow::{bail, Result};
use rayon::prelude::*;

use crate::ldlt::Ldlt;
use crate::mesh::{dist, dot, sub, tangent_basis, Mesh};
use crate::spectral::SparseSym;

/// Orients the triangles consistently: breadth-first over edge-adjacent faces, the first
/// face of each component keeps its order. Errors when the surface is not orientable or an
/// edge has more than two faces.
pub fn orient(mesh: &Mesh) -> Result<Vec<[u32; 3]>> {
    let mut faces = mesh.triangles.clone();
    // Per face, each side's undirected edge and the other face across it, if any.
    let mut across: Vec<[(u64, Option<u32>); 3]> = faces
        .iter()
        .map(|t| [0, 1, 2].map(|k| (undirected_key(t[k], t[(k + 1) % 3]), None)))
        .collect();
    // (undirected edge, face) for every side, sorted: the faces of an edge side by side.
    let mut sides: Vec<(u64, u32)> = across
        .iter()
        .enumerate()
        .flat_map(|(f, s)| s.map(|(key, _)| (key, f as u32)))
        .collect();
    sides.sort_unstable();
    for group in sides.chunk_by(|x, y| x.0 == y.0) {
        if group.len() > 2 {
            let (a, b) = ((group[0].0 >> 32) as u32, group[0].0 as u32);
            bail!(
                "edge ({a}, {b}) has {} faces: not a manifold surface",
                group.len()
            );
        }
        if let [(key, f), (_, g)] = *group {
            for (from, to) in [(f, g), (g, f)] {
                for side in &mut across[from as usize] {
                    if side.0 == key {
                        side.1 = Some(to);
                    }
                }
            }
        }
    }
    let mut done = vec![false; faces.len()];
    for start in 0..faces.len() {
        if done[start] {
            continue;
        }
        done[start] = true;
        let mut queue = std::collections::VecDeque::from([start]);
        while let Some(f) = queue.pop_front() {
            let t = faces[f];
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                let key = undirected_key(a, b);
                let Some(g) = across[f].iter().find(|s| s.0 == key).and_then(|s| s.1) else {
                    continue;
                };
                let g = g as usize;
                if done[g] {
                    continue;
                }
                // g must traverse the shared edge as b→a.
                let u = faces[g];
                if (0..3).any(|j| u[j] == a && u[(j + 1) % 3] == b) {
                    faces[g] = [u[0], u[2], u[1]];
                }
                done[g] = true;
                queue.push_back(g);
            }
        }
    }
    let mut directed: Vec<u64> = faces
        .iter()
        .flat_map(|t| (0..3).map(move |k| edge_key(t[k], t[(k + 1) % 3])))
        .collect();
    directed.sort_unstable();
    if let Some(w) = directed.windows(2).find(|w| w[0] == w[1]) {
        bail!(
            "the surface is not orientable (edge {}→{} twice after orienting)",
            w[0] >> 32,
            w[0] as u32
        );
    }
    Ok(faces)
}

/// An edge a→b as one sortable number.
fn edge_key(a: u32, b: u32) -> u64 {
    (a as u64) << 32 | b as u64
}

/// The edge {a, b} whichever way it runs.
fn undirected_key(a: u32, b: u32) -> u64 {
    edge_key(a.min(b), a.max(b))
}

/// A halfedge: face and corner; it runs from `faces[f][i]` to `faces[f][(i+1)%3]`.
type Halfedge = (u32, u8);

/// A triangulation known by its edge lengths only (intrinsic), with twin halfedges: edge
/// flips may create two edges between the same two vertices, so edges are never keyed by
/// their vertices.
#[derive(Clone, Debug)]
pub struct IntrinsicMesh {
    pub n_vertices: usize,
    pub faces: Vec<[u32; 3]>,
    /// `lengths[f][i]`: the length of halfedge (f, i).
    pub lengths: Vec<[f64; 3]>,
    twins: Vec<[Option<Halfedge>; 3]>,
    /// Flips performed by [`IntrinsicMesh::flip_to_delaunay`].
    pub flips: usize,
}

/// cot of the corner opposite side `a` in a triangle of sides a, b, c (from lengths).
fn cot_opposite(a: f64, b: f64, c: f64) -> f64 {
    (b * b + c * c - a * a) / (4.0 * heron(a, b, c))
}

/// Area from side lengths (Heron, in a form stable for needle triangles).
fn heron(a: f64, b: f64, c: f64) -> f64 {
    let mut s = [a, b, c];
    s.sort_by(|x, y| y.total_cmp(x));
    let [a, b, c] = s;
    0.25 * ((a + (b + c)) * (c - (a - b)) * (c + (a - b)) * (a + (b - c)))
        .max(0.0)
        .sqrt()
}

impl IntrinsicMesh {
    /// The intrinsic triangulation of consistently oriented `faces` over `positions`.
    pub fn new(positions: &[[f64; 3]], faces: Vec<[u32; 3]>) -> Result<IntrinsicMesh> {
        let lengths = faces
            .iter()
            .map(|t| {
                [0, 1, 2]
                    .map(|i| dist(positions[t[i] as usize], positions[t[(i + 1) % 3] as usize]))
            })
            .collect();
        // Every halfedge by its directed edge, sorted: a twin is found by binary search.
        let mut by_directed: Vec<(u64, Halfedge)> = faces
            .iter()
            .enumerate()
            .flat_map(|(f, t)| {
                (0..3).map(move |i| (edge_key(t[i], t[(i + 1) % 3]), (f as u32, i as u8)))
            })
            .collect();
        by_directed.sort_unstable();
        if by_directed.windows(2).any(|w| w[0].0 == w[1].0) {
            bail!("faces are not consistently oriented: orient them first");
        }
        let find = |key: u64| {
            by_directed
                .binary_search_by_key(&key, |e| e.0)
                .ok()
                .map(|i| by_directed[i].1)
        };
        let twins = faces
            .iter()
            .map(|t| [0, 1, 2].map(|i| find(edge_key(t[(i + 1) % 3], t[i]))))
            .collect();
        Ok(IntrinsicMesh {
            n_vertices: positions.len(),
            faces,
            lengths,
            twins,
            flips: 0,
        })
    }

    /// The tufted cover (Sharp & Crane 2020, §4) of a triangle soup: every triangle twice,
    /// the second copy reversed; around each edge its triangles are sorted by angle about
    /// the edge and consecutive ones glued, back sheet to front, cyclically (a triangle alone
    /// on an edge is glued to its own copy). The result is a closed, oriented intrinsic
    /// triangulation of 2 `soup.len()` faces however non-manifold the soup is; on a closed
    /// manifold it is two copies of the surface. Faces `f` and `soup.len() + f` are triangle
    /// f's copies.
    ///
    /// Edge lengths are Euclidean, plus one common ε when `mollify > 0`: the least ε that
    /// makes every triangle satisfy the triangle inequality by `mollify` × the mean edge
    /// length (geometry-central's `mollifyIntrinsic`). `soup` indexes `positions`, 0-based;
    /// an index out of range is an error.
    pub fn tufted_cover(
        positions: &[[f64; 3]],
        soup: &[[u32; 3]],
        mollify: f64,
    ) -> Result<IntrinsicMesh> {
        if let Some(f) = soup
            .iter()
            .position(|t| t.iter().any(|&v| v as usize >= positions.len()))
        {
            bail!(
                "triangle {f} of the soup refers to a point out of range ({} points)",
                positions.len()
            );
        }
        let n_soup = soup.len();
        // Every side of the soup by its undirected edge: (edge, triangle, corner).
        let mut sides: Vec<(u64, u32, u8)> = soup
            .iter()
            .enumerate()
            .flat_map(|(f, t)| {
                (0..3).map(move |i| (undirected_key(t[i], t[(i + 1) % 3]), f as u32, i as u8))
            })
            .collect();
        sides.sort_unstable();
        let edge_length = |key: u64| {
            dist(
                positions[(key >> 32) as usize],
                positions[key as u32 as usize],
            )
        };
        // Euclidean lengths per side, once; mollification adds one ε to all of them.
        let mut lengths: Vec<[f64; 3]> = soup
            .iter()
            .map(|t| {
                [0, 1, 2]
                    .map(|i| dist(positions[t[i] as usize], positions[t[(i + 1) % 3] as usize]))
            })
            .collect();
        if mollify > 0.0 {
            let (mut sum, mut count) = (0.0, 0usize);
            for group in sides.chunk_by(|x, y| x.0 == y.0) {
                sum += edge_length(group[0].0);
                count += 1;
            }
            let delta = mollify * sum / count.max(1) as f64;
            let mut epsilon = 0.0;
            for l in &lengths {
                for i in 0..3 {
                    epsilon = f64::max(epsilon, l[i] - l[(i + 1) % 3] - l[(i + 2) % 3] + delta);
                }
            }
            for l in &mut lengths {
                *l = l.map(|x| x + epsilon);
            }
        }
        let mut faces = soup.to_vec();
        faces.reserve(n_soup);
        lengths.reserve(n_soup);
        // The back copy [t0, t2, t1]: its halfedge 2 − i runs against the front's i.
        for f in 0..n_soup {
            let (t, l) = (faces[f], lengths[f]);
            faces.push([t[0], t[2], t[1]]);
            lengths.push([l[2], l[1], l[0]]);
        }
        let back = |(f, i): Halfedge| -> Halfedge {
            if (f as usize) < n_soup {
                (f + n_soup as u32, 2 - i)
            } else {
                (f - n_soup as u32, 2 - i)
            }
        };
        let mut twins = vec![[None; 3]; 2 * n_soup];
        for group in sides.chunk_by(|x, y| x.0 == y.0) {
            let (u, v) = ((group[0].0 >> 32) as u32, group[0].0 as u32);
            let (pu, pv) = (positions[u as usize], positions[v as usize]);
            // An orthonormal basis of the plane normal to the edge, for the angular sort.
            let (bx, by) = tangent_basis(sub(pv, pu));
            let mut around: Vec<(f64, Halfedge)> = group
                .iter()
                .map(|&(_, f, i)| {
                    let apex = soup[f as usize][(i as usize + 2) % 3];
                    let out = sub(positions[apex as usize], pu);
                    let angle = f64::atan2(dot(by, out), dot(bx, out));
                    (angle, (f, i))
                })
                .collect();
            around.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            // The copy of a front halfedge that runs u→v, and the one that runs v→u.
            let runs_forward = |h: Halfedge| faces[h.0 as usize][h.1 as usize] == u;
            let forward = |h: Halfedge| if runs_forward(h) { h } else { back(h) };
            let mut current = back(forward(around[0].1));
            for k in 0..around.len() {
                let next = forward(around[(k + 1) % around.len()].1);
                twins[current.0 as usize][current.1 as usize] = Some(next);
                twins[next.0 as usize][next.1 as usize] = Some(current);
                current = back(next);
            }
        }
        Ok(IntrinsicMesh {
            n_vertices: positions.len(),
            faces,
            lengths,
            twins,
            flips: 0,
        })
    }

    fn len(&self, (f, i): Halfedge) -> f64 {
        self.lengths[f as usize][i as usize]
    }

    /// cot∠c + cot∠d of the two corners opposite halfedge h and its twin.
    fn cot_sum(&self, h: Halfedge, t: Halfedge) -> f64 {
        let side = |(f, i): Halfedge| {
            let l = self.lengths[f as usize];
            let i = i as usize;
            cot_opposite(l[i], l[(i + 1) % 3], l[(i + 2) % 3])
        };
        side(h) + side(t)
    }

    /// Flips edges until the triangulation is intrinsically Delaunay (every interior edge
    /// with cot∠c + cot∠d ≥ −1e−12); boundary edges are never flipped.
    pub fn flip_to_delaunay(&mut self) {
        let mut queue: std::collections::VecDeque<Halfedge> = (0..self.faces.len() as u32)
            .flat_map(|f| (0..3u8).map(move |i| (f, i)))
            .filter(|&h| self.twin(h).is_some_and(|t| h < t))
            .collect();
        while let Some(h) = queue.pop_front() {
            let Some(t) = self.twin(h) else { continue };
            // A face glued to itself cannot flip that edge; a degenerate triangle (NaN
            // cotangent) is left as it is.
            let cot_sum = self.cot_sum(h, t);
            if h.0 == t.0 || cot_sum.is_nan() || cot_sum >= -1e-12 {
                continue;
            }
            for outer in self.flip(h, t) {
                if let Some(tw) = self.twin(outer) {
                    queue.push_back(outer.min(tw));
                }
            }
        }
    }

    fn twin(&self, (f, i): Halfedge) -> Option<Halfedge> {
        self.twins[f as usize][i as usize]
    }

    fn set_twin(&mut self, h: Halfedge, t: Option<Halfedge>) {
        self.twins[h.0 as usize][h.1 as usize] = t;
        if let Some(t) = t {
            self.twins[t.0 as usize][t.1 as usize] = Some(h);
        }
    }

    /// Flips the edge of halfedge h = (f, i) (a→b, face a b c) and its twin t = (g, j)
    /// (b→a, face b a d) into c–d: faces (c, a, d) and (d, b, c). Returns the four outer
    /// halfedges.
    fn flip(&mut self, h: Halfedge, t: Halfedge) -> [Halfedge; 4] {
        let (f, i) = (h.0 as usize, h.1 as usize);
        let (g, j) = (t.0 as usize, t.1 as usize);
        let (a, b, c) = (
            self.faces[f][i],
            self.faces[f][(i + 1) % 3],
            self.faces[f][(i + 2) % 3],
        );
        let d = self.faces[g][(j + 2) % 3];
        let bc = (h.0, ((i + 1) % 3) as u8);
        let ca = (h.0, ((i + 2) % 3) as u8);
        let ad = (t.0, ((j + 1) % 3) as u8);
        let db = (t.0, ((j + 2) % 3) as u8);
        let (l_ab, l_bc, l_ca, l_ad, l_db) = (
            self.len(h),
            self.len(bc),
            self.len(ca),
            self.len(ad),
            self.len(db),
        );
        // An outer halfedge may be glued to another outer one of the same two faces (a
        // tufted cover folds its sheets along boundary edges): follow it to its new place.
        let moved = |x: Option<Halfedge>| {
            x.map(|x| match x {
                x if x == ca => (h.0, 0),
                x if x == ad => (h.0, 1),
                x if x == db => (t.0, 0),
                x if x == bc => (t.0, 1),
                x => x,
            })
        };
        let (tw_bc, tw_ca, tw_ad, tw_db) = (
            moved(self.twin(bc)),
            moved(self.twin(ca)),
            moved(self.twin(ad)),
            moved(self.twin(db)),
        );
        // Lay out a = (0, 0), b = (l_ab, 0), c above, d below.
        let x_c = (l_ab * l_ab + l_ca * l_ca - l_bc * l_bc) / (2.0 * l_ab);
        let y_c = (l_ca * l_ca - x_c * x_c).max(0.0).sqrt();
        let x_d = (l_ab * l_ab + l_ad * l_ad - l_db * l_db) / (2.0 * l_ab);
        let y_d = -(l_ad * l_ad - x_d * x_d).max(0.0).sqrt();
        let l_cd = ((x_c - x_d).powi(2) + (y_c - y_d).powi(2)).sqrt();
        // f' = (c, a, d): c→a, a→d, d→c; g' = (d, b, c): d→b, b→c, c→d.
        self.faces[f] = [c, a, d];
        self.lengths[f] = [l_ca, l_ad, l_cd];
        self.faces[g] = [d, b, c];
        self.lengths[g] = [l_db, l_bc, l_cd];
        let (f32_, g32) = (h.0, t.0);
        self.set_twin((f32_, 0), tw_ca);
        self.set_twin((f32_, 1), tw_ad);
        self.set_twin((g32, 0), tw_db);
        self.set_twin((g32, 1), tw_bc);
        self.set_twin((f32_, 2), Some((g32, 2)));
        self.flips += 1;
        [(f32_, 0), (f32_, 1), (g32, 0), (g32, 1)]
    }

    /// The operators of the heat method, from lengths only.
    pub fn operators(&self) -> Operators {
        let n = self.n_vertices;
        let mut w = Vec::with_capacity(self.faces.len() * 12);
        let mut mass = vec![0.0; n];
        let mut areas = Vec::with_capacity(self.faces.len());
        let mut gradients = Vec::with_capacity(self.faces.len());
        for (t, l) in self.faces.iter().zip(&self.lengths) {
            let area = heron(l[0], l[1], l[2]);
            areas.push(area);
            for v in t {
                mass[*v as usize] += area / 3.0;
            }
            for i in 0..3 {
                let half_cot = 0.5 * cot_opposite(l[i], l[(i + 1) % 3], l[(i + 2) % 3]);
                let (a, b) = (t[i], t[(i + 1) % 3]);
                w.extend([
                    (a, b, -half_cot),
                    (b, a, -half_cot),
                    (a, a, half_cot),
                    (b, b, half_cot),
                ]);
            }
            // Layout: v0 = (0, 0), v1 = (l0, 0), v2 above; ∇ψ_a = rot90(c − b)/(2A).
            let x = (l[0] * l[0] + l[2] * l[2] - l[1] * l[1]) / (2.0 * l[0]);
            let y = (l[2] * l[2] - x * x).max(0.0).sqrt();
            let p = [[0.0, 0.0], [l[0], 0.0], [x, y]];
            gradients.push([0, 1, 2].map(|a| {
                let (b, c) = (p[(a + 1) % 3], p[(a + 2) % 3]);
                let e = [c[0] - b[0], c[1] - b[1]];
                [-e[1] / (2.0 * area), e[0] / (2.0 * area)]
            }));
        }
        Operators {
            stiffness: SparseSym::from_triplets(n, w),
            mass,
            areas,
            gradients,
        }
    }
}

/// Cotangent stiffness (PSD), lumped mass, face areas and per-face hat-function gradients
/// (2D, in each face's own layout) of an intrinsic triangulation.
pub struct Operators {
    pub stiffness: SparseSym,
    pub mass: Vec<f64>,
    pub areas: Vec<f64>,
    pub gradients: Vec<[[f64; 2]; 3]>,
}

/// Root-mean-square length of the unique edges of a mesh.
pub fn rms_edge_length(mesh: &Mesh) -> f64 {
    let e = mesh.edges();
    let s: f64 = e
        .iter()
        .map(|&(a, b)| {
            let d = dist(mesh.positions[a as usize], mesh.positions[b as usize]);
            d * d
        })
        .sum();
    (s / e.len().max(1) as f64).sqrt()
}

/// Heat-method geodesic distances on one mesh: orientation, intrinsic Delaunay
/// triangulation, operators and the two factorisations are computed once in
/// [`HeatGeodesics::new`]; [`HeatGeodesics::distances`] then solves blocks of sources.
pub struct HeatGeodesics {
    /// The intrinsic triangulation's faces, their vertices numbered in the factors' order
    /// (vertex v is row `heat.position(v)`), so that the divergence reads and writes the
    /// solves' rows in place.
    ordered_faces: Vec<[u32; 3]>,
    ops: Operators,
    /// M + tW.
    heat: Ldlt,
    /// W + (1e-6/area) M, in the heat factor's ordering (the same pattern).
    poisson: Ldlt,
    /// The time step t = (c·h_rms)².
    pub time: f64,
    pub flips: usize,
    n: usize,
}

/// Sources solved together (measured on michael0's eq. 4: 64 beats 32 by a quarter and
/// 128 by 5 %).
pub const BLOCK: usize = 64;

/// The buffers of one block of sources (n × block each, row-major, rows in the factors'
/// order), kept from one block to the next: the heat solution, then the divergence
/// that the Poisson solve turns into the distances (before their shift to 0 at the source).
#[derive(Default)]
struct Workspace {
    heat: Vec<f64>,
    rows: Vec<f64>,
}

impl HeatGeodesics {
    /// The solver of `mesh` with time step t = (c·h_rms)² (h_rms of the input's edges;
    /// c = 2 for eq. 4, c = 1 for point-to-point distances).
    pub fn new(mesh: &Mesh, c: f64) -> Result<HeatGeodesics> {
        let faces = orient(mesh)?;
        let mut idt = IntrinsicMesh::new(&mesh.positions, faces)?;
        idt.flip_to_delaunay();
        let ops = idt.operators();
        let h = rms_edge_length(mesh);
        let time = (c * h) * (c * h);
        let total: f64 = ops.areas.iter().sum();
        let shifted = |a: f64, b: f64| {
            let diagonal: Vec<f64> = ops.mass.iter().map(|&m| a * m).collect();
            ops.stiffness.scaled_plus_diagonal(b, &diagonal)
        };
        // Both at once; the matrices share a pattern, so CHOLMOD's ordering (structural)
        // is the same for both, and the Poisson factor is redone in the heat factor's
        // ordering only should it differ (the solves need one row order).
        let poisson_matrix = shifted(1e-6 / total, 1.0);
        let (heat, poisson) = rayon::join(
            || Ldlt::new(&shifted(1.0, time)),
            || Ldlt::new(&poisson_matrix),
        );
        let (heat, mut poisson) = (heat?, poisson?);
        if !poisson.same_order(&heat) {
            poisson = Ldlt::in_order_of(&poisson_matrix, &heat)?;
        }
        let ordered_faces = idt
            .faces
            .iter()
            .map(|t| t.map(|v| heat.position(v) as u32))
            .collect();
        Ok(HeatGeodesics {
            ordered_faces,
            ops,
            heat,
            poisson,
            time,
            flips: idt.flips,
            n: mesh.n_vertices(),
        })
    }

    pub fn n_vertices(&self) -> usize {
        self.n
    }

    /// Distance fields of `sources`: n×B column-major (column j: distances from sources[j],
    /// 0 at the source, ≥ 0 elsewhere up to the method's error).
    pub fn distances(&self, sources: &[u32]) -> Result<Vec<f64>> {
        let mut out = Vec::with_capacity(self.n * sources.len());
        self.distances_each(sources, |fields| {
            out.extend_from_slice(fields);
            Ok(())
        })?;
        Ok(out)
    }

    /// The fields of [`HeatGeodesics::distances`] handed to `sink` a block of sources at a
    /// time (n × block, column-major, blocks in the order of `sources`), so that the whole
    /// n × B array need not be in memory. Blocks are solved on the threads of the current
    /// rayon pool, as many at once as it has (each with its own buffers: ~3 n × 64 values);
    /// every block's arithmetic is the same on any number of threads.
    pub fn distances_each(
        &self,
        sources: &[u32],
        sink: impl FnMut(&[f64]) -> Result<()>,
    ) -> Result<()> {
        let n = self.n;
        self.each_block(
            sources,
            |block, rows, fields| {
                let all = (0..n as u32).map(|i| self.heat.position(i));
                self.gather_shifted(block, rows, all, fields);
            },
            sink,
        )
    }

    /// Solves `sources` in blocks of [`BLOCK`], as many at once as the current rayon pool
    /// has threads; `finish(block, rows, out)` turns a block's solved rows (n × block,
    /// row-major, the factors' order, not yet shifted to 0 at the source) into `out`, on the
    /// block's thread; `sink` then gets the outputs in the order of `sources`.
    fn each_block(
        &self,
        sources: &[u32],
        finish: impl Fn(&[u32], &[f64], &mut Vec<f64>) + Sync,
        mut sink: impl FnMut(&[f64]) -> Result<()>,
    ) -> Result<()> {
        let blocks: Vec<&[u32]> = sources.chunks(BLOCK).collect();
        let at_once = rayon::current_num_threads().clamp(1, blocks.len().max(1));
        let mut slots: Vec<(Workspace, Vec<f64>)> = (0..at_once)
            .map(|_| (Workspace::default(), Vec::new()))
            .collect();
        for wave in blocks.chunks(at_once) {
            slots
                .par_iter_mut()
                .zip(wave)
                .try_for_each(|((work, out), block)| {
                    self.block(block, work)?;
                    finish(block, &work.rows[..self.n * block.len()], out);
                    Ok::<(), anyhow::Error>(())
                })?;
            for ((_, out), _) in slots.iter().zip(wave) {
                sink(out)?;
            }
        }
        Ok(())
    }

    /// The fields of a block's solved rows at the factor rows `targets`, each shifted to
    /// 0 at its source, into `out` (targets × block, column-major: column j is source j's).
    fn gather_shifted(
        &self,
        block: &[u32],
        rows: &[f64],
        targets: impl ExactSizeIterator<Item = usize>,
        out: &mut Vec<f64>,
    ) {
        let (b, m) = (block.len(), targets.len());
        let at_source: Vec<f64> = block
            .iter()
            .enumerate()
            .map(|(j, &s)| rows[self.heat.position(s) * b + j])
            .collect();
        out.resize(m * b, 0.0);
        for (i, r) in targets.enumerate() {
            for (j, (&v, &s)) in rows[r * b..(r + 1) * b].iter().zip(&at_source).enumerate() {
                out[j * m + i] = v - s;
            }
        }
    }

    /// One block of sources solved into `work.rows` (n × sources.len(), row-major, the
    /// factors' order): the heat solve, the normalised gradient's divergence and the
    /// Poisson solve, all over rows (a vertex's values for all sources side by side), in
    /// the same order of operations per source as column by column.
    fn block(&self, sources: &[u32], work: &mut Workspace) -> Result<()> {
        let (n, b) = (self.n, sources.len());
        if let Some(s) = sources.iter().find(|&&s| s as usize >= n) {
            bail!("source vertex {s} out of range (0..{n})");
        }
        for v in [&mut work.heat, &mut work.rows] {
            v.resize(n * b, 0.0);
        }
        let (heat, rows) = (&mut work.heat[..n * b], &mut work.rows[..n * b]);
        // Heat: a unit impulse at each source.
        heat.fill(0.0);
        for (j, &s) in sources.iter().enumerate() {
            heat[self.heat.position(s) * b + j] = 1.0;
        }
        self.heat.solve_permuted(heat, b);
        rows.fill(0.0);
        normalized_divergence(&self.ordered_faces, &self.ops, heat, rows, b);
        self.poisson.solve_permuted(rows, b);
        Ok(())
    }

    /// Farthest-point sampling under these distances: vertex 0, then repeatedly the vertex
    /// farthest from those chosen; `count` samples (at most n). Values within
    /// [`TIE`] (relative) of the largest are ties, which go to the smallest index, so that a
    /// symmetric shape's exact ties are not decided by the solver's last bits.
    pub fn farthest_points(&self, count: usize) -> Result<Vec<u32>> {
        let mut chosen = vec![0u32];
        let mut nearest = self.distances(&[0])?;
        while chosen.len() < count.min(self.n) {
            let largest = nearest[argmax(&nearest)];
            let far = nearest
                .iter()
                .position(|&d| d >= largest - TIE * largest.abs())
                .expect("the largest is among them") as u32;
            chosen.push(far);
            for (m, d) in nearest.iter_mut().zip(self.distances(&[far])?) {
                *m = m.min(d);
            }
        }
        chosen.truncate(count);
        Ok(chosen)
    }

    /// Distances among `points` (k×k, row-major, symmetrised, ≥ 0, diagonal 0). Blocks of
    /// sources are solved on the threads of the current rayon pool ([`Self::distances_each`]);
    /// only the points' values of each field are gathered.
    pub fn among(&self, points: &[u32]) -> Result<Vec<f64>> {
        let k = points.len();
        if let Some(p) = points.iter().find(|&&p| p as usize >= self.n) {
            bail!("source vertex {p} out of range (0..{})", self.n);
        }
        let rows_of_points: Vec<usize> = points.iter().map(|&p| self.heat.position(p)).collect();
        // Hᵀ, filled a block of sources at a time: ht[j*k + i] = φ_j(p_i).
        let mut ht = Vec::with_capacity(k * k);
        self.each_block(
            points,
            |block, rows, out| {
                self.gather_shifted(block, rows, rows_of_points.iter().copied(), out)
            },
            |out| {
                ht.extend_from_slice(out);
                Ok(())
            },
        )?;
        // (Hᵀ + H)/2 has the bytes of (H + Hᵀ)/2: addition commutes.
        Ok(symmetrised(ht, k))
    }
}

/// The divergence of −∇u/|∇u| per vertex, for `b` fields side by side: `rows` holds u
/// (n × b, row-major), `div_rows` (n × b, all +0.0) receives Σ_faces A_f ⟨∇ψ_q, X_f⟩ at each
/// corner q; faces where ∇u vanishes add nothing. Compiled for AVX2 where the CPU has it:
/// the same operations in the same order on wider registers (Rust never fuses a multiply
/// and an add), so the same bits.
fn normalized_divergence(
    faces: &[[u32; 3]],
    ops: &Operators,
    rows: &[f64],
    div_rows: &mut [f64],
    b: usize,
) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2 (checked just above).
        return unsafe { normalized_divergence_avx2(faces, ops, rows, div_rows, b) };
    }
    normalized_divergence_body(faces, ops, rows, div_rows, b)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn normalized_divergence_avx2(
    faces: &[[u32; 3]],
    ops: &Operators,
    rows: &[f64],
    div_rows: &mut [f64],
    b: usize,
) {
    normalized_divergence_body(faces, ops, rows, div_rows, b)
}

#[inline(always)]
fn normalized_divergence_body(
    faces: &[[u32; 3]],
    ops: &Operators,
    rows: &[f64],
    div_rows: &mut [f64],
    b: usize,
) {
    let (mut x0, mut x1, mut norms) = (vec![0.0; b], vec![0.0; b], vec![0.0; b]);
    for ((t, g), &area) in faces.iter().zip(&ops.gradients).zip(&ops.areas) {
        x0.fill(0.0);
        x1.fill(0.0);
        for q in 0..3 {
            let u = &rows[t[q] as usize * b..][..b];
            for ((x0, x1), &u) in x0.iter_mut().zip(x1.iter_mut()).zip(u) {
                *x0 += u * g[q][0];
                *x1 += u * g[q][1];
            }
        }
        for ((x0, x1), norm) in x0.iter_mut().zip(x1.iter_mut()).zip(norms.iter_mut()) {
            // −∇u/|∇u|; none where the gradient vanishes (skipped below).
            *norm = (*x0 * *x0 + *x1 * *x1).sqrt();
            (*x0, *x1) = (-*x0 / *norm, -*x1 / *norm);
        }
        for q in 0..3 {
            let div = &mut div_rows[t[q] as usize * b..][..b];
            for (((d, &x0), &x1), &norm) in div.iter_mut().zip(&x0).zip(&x1).zip(&norms) {
                // A flat face adds +0.0, which leaves every sum unchanged (the sums start
                // at +0.0, so they are never −0.0): a select instead of a branch.
                let term = area * (g[q][0] * x0 + g[q][1] * x1);
                *d += if norm == 0.0 { 0.0 } else { term };
            }
        }
    }
}

/// Exact geodesic distances (CGAL's `Surface_mesh_shortest_path`) from each source to every
/// vertex, n×B column-major, in the mesh's units. Costly (wolf0: ~0.4 s per source): for
/// checks and small meshes.
pub fn exact_distances(mesh: &Mesh, sources: &[u32]) -> Result<Vec<f64>> {
    let faces = orient(mesh)?;
    let flat: Vec<u32> = faces.iter().flatten().copied().collect();
    Ok(crate::ffi::cgal::exact_geodesic_distances(
        mesh.flat_positions(),
        &flat,
        sources,
    )?)
}

/// How far approximate distance fields are from exact ones (both n×B column-major from the
/// same `sources`): the mean relative error over all non-source vertices, and the largest
/// absolute error over the largest exact distance.
pub fn field_errors(exact: &[f64], approx: &[f64], n: usize, sources: &[u32]) -> (f64, f64) {
    let delta = exact.iter().copied().fold(0.0, f64::max);
    let (mut rel, mut count, mut worst) = (0.0, 0usize, 0.0f64);
    for (j, &s) in sources.iter().enumerate() {
        for v in 0..n {
            let (e, h) = (exact[j * n + v], approx[j * n + v]);
            worst = worst.max((h - e).abs() / delta);
            if v != s as usize && e > 0.0 {
                rel += (h - e).abs() / e;
                count += 1;
            }
        }
    }
    (rel / count.max(1) as f64, worst)
}

#[derive(PartialEq)]
struct Entry(f64, u32);
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Entry {
    // A min-heap on distance, then on vertex index.
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
    }
}

/// Relative difference under which [`HeatGeodesics::farthest_points`] takes two distances
/// as equal (the heat method's rounding is ~1e-14 of the distances).
pub const TIE: f64 = 1e-12;

/// Index of the largest value, the smallest index among equals (0 for an empty slice).
pub fn argmax(values: &[f64]) -> usize {
    let mut best = 0;
    for (i, &v) in values.iter().enumerate().skip(1) {
        if v > values[best] {
            best = i;
        }
    }
    best
}

/// The edge graph of a mesh with Euclidean edge lengths, for graph geodesics (Dijkstra).
pub struct EdgeGraph {
    /// Per vertex, (neighbour, edge length), neighbours in increasing order.
    adj: Vec<Vec<(u32, f64)>>,
}

impl EdgeGraph {
    pub fn new(mesh: &Mesh) -> EdgeGraph {
        let mut adj: Vec<Vec<(u32, f64)>> = vec![Vec::new(); mesh.n_vertices()];
        for (a, b) in mesh.edges() {
            let d = dist(mesh.positions[a as usize], mesh.positions[b as usize]);
            adj[a as usize].push((b, d));
            adj[b as usize].push((a, d));
        }
        for list in &mut adj {
            list.sort_by_key(|&(w, _)| w);
        }
        EdgeGraph { adj }
    }

    /// Adds `source` to the sources whose distances `dist` holds (∞: none yet): Dijkstra
    /// from it, stopping where no distance strictly improves. `settled(v)` is called once
    /// for the source and for every vertex whose distance dropped, in the order Dijkstra
    /// settles them (increasing distance, then index), when `dist[v]` is final.
    pub fn add_source(&self, source: u32, dist: &mut [f64], mut settled: impl FnMut(u32)) {
        // Nothing beyond the current largest distance can improve.
        let cutoff = dist.iter().copied().fold(0.0, f64::max);
        let mut heap = BinaryHeap::from([Entry(0.0, source)]);
        dist[source as usize] = 0.0;
        while let Some(Entry(d, v)) = heap.pop() {
            if d > dist[v as usize] || d > cutoff {
                continue;
            }
            settled(v);
            for &(w, l) in &self.adj[v as usize] {
                let nd = d + l;
                if nd < dist[w as usize] {
                    dist[w as usize] = nd;
                    heap.push(Entry(nd, w));
                }
            }
        }
    }
}

impl EdgeGraph {
    /// The graph distances from `source` up to `radius`: (vertex, distance) of every vertex
    /// within it, the source first, in Dijkstra's settling order.
    pub fn within(&self, source: u32, radius: f64) -> Vec<(u32, f64)> {
        let mut best: HashMap<u32, f64> = HashMap::from([(source, 0.0)]);
        let mut heap = BinaryHeap::from([Entry(0.0, source)]);
        let mut out = Vec::new();
        while let Some(Entry(d, v)) = heap.pop() {
            if d > best[&v] {
                continue;
            }
            out.push((v, d));
            for &(w, l) in &self.adj[v as usize] {
                let nd = d + l;
                if nd < radius && best.get(&w).map_or(true, |&b| nd < b) {
                    best.insert(w, nd);
                    heap.push(Entry(nd, w));
                }
            }
        }
        out
    }
}

/// Geodesic farthest-point sampling on the edge graph (Euclidean edge lengths): the first
/// sample is vertex 0, each next one the vertex farthest (Dijkstra) from those chosen, ties
/// to the smallest index; `k` samples (at most n).
pub fn farthest_point_samples(mesh: &Mesh, k: usize) -> Vec<u32> {
    let n = mesh.n_vertices();
    let graph = EdgeGraph::new(mesh);
    let mut m = vec![f64::INFINITY; n];
    let mut samples = Vec::with_capacity(k.min(n));
    let mut next = 0u32;
    while samples.len() < k.min(n) {
        samples.push(next);
        graph.add_source(next, &mut m, |_| {});
        next = argmax(&m) as u32;
    }
    samples
}

/// The geodesic distortion of eq. 4: over the k samples s_i of M and their images π(s_i) on
/// M̂, (1/k²) Σ_ij |d_M(s_i, s_j) − d_M̂(π(s_i), π(s_j))| / δ_M with δ_M = max_ij d_M. Images
/// that coincide have distance 0 on M̂. Returns (distortion, δ_M, unique images).
pub fn distortion(
    original: &HeatGeodesics,
    remesh: &HeatGeodesics,
    samples: &[u32],
    map: &[u32],
) -> Result<(f64, f64, usize)> {
    distortion_with(samples, map, |p| original.among(p), |p| remesh.among(p))
}

/// [`distortion`] with any geodesic distances: `among_original(points)` and
/// `among_remesh(points)` return the k×k row-major distance matrices among points of M and
/// M̂ (e.g. [`HeatGeodesics::among`] or [`exact_among`]).
pub fn distortion_with(
    samples: &[u32],
    map: &[u32],
    among_original: impl FnOnce(&[u32]) -> Result<Vec<f64>>,
    among_remesh: impl FnOnce(&[u32]) -> Result<Vec<f64>>,
) -> Result<(f64, f64, usize)> {
    let k = samples.len();
    let dm = among_original(samples)?;
    let mut unique: Vec<u32> = samples.iter().map(|&s| map[s as usize]).collect();
    unique.sort_unstable();
    unique.dedup();
    let inv: Vec<usize> = samples
        .iter()
        .map(|&s| unique.binary_search(&map[s as usize]).expect("present"))
        .collect();
    let du = among_remesh(&unique)?;
    let u = unique.len();
    let delta = dm.iter().copied().fold(0.0, f64::max);
    if delta <= 0.0 {
        bail!("all samples at distance 0: no diameter");
    }
    let mut sum = 0.0;
    for i in 0..k {
        for j in 0..k {
            sum += (dm[i * k + j] - du[inv[i] * u + inv[j]]).abs();
        }
    }
    Ok((sum / (k * k) as f64 / delta, delta, u))
}

/// Exact geodesic distances among `points` (k×k row-major, symmetrised, diagonal 0).
pub fn exact_among(mesh: &Mesh, points: &[u32]) -> Result<Vec<f64>> {
    let n = mesh.n_vertices();
    let d = exact_distances(mesh, points)?;
    let k = points.len();
    let mut h = vec![0.0; k * k];
    for j in 0..k {
        for (i, &p) in points.iter().enumerate() {
            h[i * k + j] = d[j * n + p as usize];
        }
    }
    Ok(symmetrised(h, k))
}

/// (H + Hᵀ)/2 clamped at 0, diagonal 0 (k×k row-major), in place, in tiles so that the
/// transposed reads stay in cache.
fn symmetrised(mut h: Vec<f64>, k: usize) -> Vec<f64> {
    const TILE: usize = 64;
    for i0 in (0..k).step_by(TILE) {
        for j0 in (i0..k).step_by(TILE) {
            for i in i0..(i0 + TILE).min(k) {
                for j in (j0.max(i + 1))..(j0 + TILE).min(k) {
                    let v = (0.5 * (h[i * k + j] + h[j * k + i])).max(0.0);
                    h[i * k + j] = v;
                    h[j * k + i] = v;
                }
            }
        }
        for i in i0..(i0 + TILE).min(k) {
            h[i * k + i] = 0.0;
        }
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The divergence as it was written before the select: a branch per field.
    fn branchy(faces: &[[u32; 3]], ops: &Operators, rows: &[f64], b: usize) -> Vec<f64> {
        let mut div_rows = vec![0.0; rows.len()];
        for (f, t) in faces.iter().enumerate() {
            let (g, area) = (&ops.gradients[f], ops.areas[f]);
            let (mut x0, mut x1) = (vec![0.0; b], vec![0.0; b]);
            for q in 0..3 {
                for j in 0..b {
                    x0[j] += rows[t[q] as usize * b + j] * g[q][0];
                    x1[j] += rows[t[q] as usize * b + j] * g[q][1];
                }
            }
            for j in 0..b {
                let norm = (x0[j] * x0[j] + x1[j] * x1[j]).sqrt();
                if norm != 0.0 {
                    for q in 0..3 {
                        div_rows[t[q] as usize * b + j] +=
                            area * (g[q][0] * (-x0[j] / norm) + g[q][1] * (-x1[j] / norm));
                    }
                }
            }
        }
        div_rows
    }

    #[test]
    fn the_divergence_kernel_has_the_bits_of_the_branchy_loop_with_flat_faces() {
        let sphere = crate::synth::icosphere(2, 1.0);
        let faces = orient(&sphere).unwrap();
        let idt = IntrinsicMesh::new(&sphere.positions, faces).unwrap();
        let mut ops = idt.operators();
        // A degenerate face (no area, infinite gradients) adds NaN, as the loop did.
        ops.areas[0] = 0.0;
        ops.gradients[0][0] = [f64::INFINITY, 0.0];
        let (n, b) = (sphere.positions.len(), 13);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        // Fields 0 and 1 vanish on the upper half (flat faces there), the others are noise.
        let rows: Vec<f64> = (0..n * b)
            .map(|i| {
                let (v, j) = (i / b, i % b);
                if j < 2 && sphere.positions[v][2] > 0.0 {
                    0.0
                } else {
                    rng.random::<f64>() - 0.5
                }
            })
            .collect();
        let expected = branchy(&idt.faces, &ops, &rows, b);
        let mut dispatched = vec![0.0; n * b];
        normalized_divergence(&idt.faces, &ops, &rows, &mut dispatched, b);
        let mut portable = vec![0.0; n * b];
        normalized_divergence_body(&idt.faces, &ops, &rows, &mut portable, b);
        // The same bits, NaN for NaN (a NaN's payload may differ between vector widths).
        let same = |v: &[f64]| {
            v.iter()
                .zip(&expected)
                .all(|(x, y)| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()))
        };
        assert!(same(&dispatched));
        assert!(same(&portable));
        // The flat faces really were skipped: some corner sums are exactly 0; the
        // degenerate face's corners are NaN, and only they.
        assert!((0..n).any(|v| dispatched[v * b] == 0.0));
        let corners = idt.faces[0];
        for (v, row) in dispatched.chunks_exact(b).enumerate() {
            let nan = row.iter().any(|x| x.is_nan());
            assert_eq!(nan, corners.contains(&(v as u32)), "vertex {v}");
        }
    }
}
