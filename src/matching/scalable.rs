//! Scalable Functional Maps (Magnet & Ovsjanikov, Eurographics 2023; the doc's §4;
//! upstream `RobinMagnet/Scalable_FM`, MIT): functions represented by p compactly supported
//! hat functions around sampled vertices, the Laplacian restricted to their span (a p × p
//! generalised eigenproblem, through the same Spectra bridge), the functional-map pipeline
//! on the samples, the dense map only at the end.
//!
//! Per shape, at unit area:
//! 1. Samples: geodesic farthest-point sampling on the edge graph (first vertex 0, ties to
//!    the smallest index) — deterministic, where the upstream draws a Poisson-disk sample.
//! 2. ρ = `dist_ratio` · √(area / (π p)), 4 by default. The upstream's default is 3 with
//!    adaptive radii (a sample whose own weight Σ_j χ(d_sj/ρ) would be below 0.25 has its
//!    most influential neighbour's radius shrunk); for farthest-point samples, spaced almost
//!    evenly, that rule shrinks no radius at 3, and of the fixed factors measured (1.5, 2,
//!    3, 4) 4 is the best
//!    (first 50 eigenvalues, mean / max relative error: centaur0 2.2 % / 3.7 % at 4,
//!    3.5 % / 6.1 % at 3, 24 % / 37 % at 1.5; michael0 2.9 % / 5.6 %, 6.0 % / 7.7 %,
//!    83 % / 101 %; wolf + centaur AGE ×10⁻² TOSCA / TACO with `--nn approx` 1.17 / 1.35
//!    at 4, 5.46 / 1.60 at 3 with two wolf pairs flipped, 1.23 / 1.58 at 2, ZoomOut
//!    1.03 / 1.33; exact: 1.08 / 1.35 at 4, ZoomOut 0.95 / 1.28). Small radii
//!    leave the hat functions nearly flat between samples, which overestimates the
//!    Dirichlet energy once p ≪ n.
//! 3. Local graph distances (Dijkstra, Euclidean edge lengths) from every sample up to ρ;
//!    a vertex no sample reaches becomes a sample (in index order).
//! 4. U (n × p): U_xj = χ(d_xj / ρ), χ(t) = 1 − 3t² + 2t³, rows normalised to sum 1
//!    (partition of unity).
//! 5. Ā = Uᵀ M U, W̄ = Uᵀ W U (cotangent W, lumped M); the 101 smallest pairs of
//!    W̄ φ = λ Ā φ. The dense approximate eigenfunctions are U Φ̄.
//!
//! Per pair ([`super::rematching::match_reduced`]):
//! 6. FMaps on the reduced basis (landmarks at the nearest sample), ZoomOut on the samples
//!    (k 20 → 100), then the dense map from C₁₀₀ through U Φ̄ (nearest neighbours, as the
//!    released demo). Masses are the consistent Ā throughout — descriptor norms, their
//!    projections and ZoomOut's C = Φ̄_Aᵀ Ā_A Φ̄_B[T], as the upstream's
//!    `p2p_to_FM(…, A2=Ab2)`, which keeps Φ̄ orthonormal in the inner product used (with
//!    Ā's row sums instead the AGE on wolf + centaur is within 5 % of this at factor 2,
//!    `--nn approx`: 1.17 / 1.54 against 1.23 / 1.58). The FMaps initialisation is taco's
//!    choice for TOSCA's unaligned poses (the paper's is not stated).
//! 7. taco's addition: `dense_iterations` (2 by default) ZoomOut steps at k = 100 on the
//!    dense meshes, T → C = (U Φ̄_A)ᵀ M_A (U Φ̄_B)[T] → T. U Φ̄ is exactly M-orthonormal
//!    ((U Φ̄)ᵀ M U Φ̄ = Φ̄ᵀ Ā Φ̄ = I), so this is ZoomOut's own step on the dense vertex map,
//!    where the samples' map can only hit samples. Wolf + centaur, exact NN, AGE ×10⁻²
//!    TOSCA / TACO: 0 steps 1.08 / 1.35, 1 step 1.03 / 1.33, 2 steps 1.01 / 1.32 (ZoomOut
//!    0.95 / 1.28); each step is one more dense nearest-neighbour query, on michael (52 565
//!    vertices, `--nn approx`) about 1.5 s: a pair takes 2.9 s with 0 steps, 5.6–6.1 s with
//!    2, FMaps + ZoomOut 24–30 s.

use anyhow::{bail, Context, Result};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::rematching::LowShape;
use super::{ShapeMass, SpectralShape};
use crate::geodesics::{farthest_point_samples, EdgeGraph};
use crate::mesh::Mesh;
use crate::spectral::{EigenSettings, Eigenbasis, Laplacian, MassKind, SparseSym};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ScalableSettings {
    /// Samples p (a vertex no hat function reaches adds one).
    pub samples: usize,
    /// ρ over the mean sample radius √(area / (π p)).
    pub dist_ratio: f64,
    /// Steps T → C → T on the dense meshes through U Φ̄ after the conversion (step 7 of
    /// the module documentation; 0: the upstream's plain conversion, and what records
    /// written before the steps existed read as).
    #[serde(default)]
    pub dense_iterations: usize,
}

impl Default for ScalableSettings {
    fn default() -> Self {
        ScalableSettings {
            samples: 3000,
            dist_ratio: 4.0,
            dense_iterations: 2,
        }
    }
}

/// The hat function of the upstream's 'poly' interpolation.
fn hat(t: f64) -> f64 {
    1.0 - 3.0 * t * t + 2.0 * t * t * t
}

/// The reduced basis of one shape: the samples, U (per vertex its (sample, weight) entries,
/// rows summing to 1), the reduced eigenbasis and the mesh's lumped masses, at unit area.
pub struct Reduced {
    pub samples: Vec<u32>,
    pub u: Vec<Vec<(u32, f64)>>,
    pub basis: Eigenbasis,
    pub mass: Vec<f64>,
}

/// Steps 1–5 of the module documentation.
pub fn reduce(mesh: &Mesh, s: &ScalableSettings) -> Result<Reduced> {
    let n = mesh.n_vertices();
    let area = mesh.area();
    if area.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) || n == 0 {
        bail!("the mesh has no area");
    }
    if s.samples < 102 {
        bail!(
            "Scalable FMaps needs at least 102 samples for 101 eigenpairs, not {}",
            s.samples
        );
    }
    let mut samples = farthest_point_samples(mesh, s.samples.min(n));
    let rho = s.dist_ratio * (area / (std::f64::consts::PI * samples.len() as f64)).sqrt();
    let graph = EdgeGraph::new(mesh);
    let mut balls: Vec<Vec<(u32, f64)>> =
        samples.par_iter().map(|&v| graph.within(v, rho)).collect();
    let mut reached = vec![false; n];
    for ball in &balls {
        for &(v, _) in ball {
            reached[v as usize] = true;
        }
    }
    for v in 0..n as u32 {
        if !reached[v as usize] {
            let ball = graph.within(v, rho);
            for &(w, _) in &ball {
                reached[w as usize] = true;
            }
            samples.push(v);
            balls.push(ball);
        }
    }
    let mut u: Vec<Vec<(u32, f64)>> = vec![Vec::new(); n];
    for (j, ball) in balls.iter().enumerate() {
        for &(v, d) in ball {
            u[v as usize].push((j as u32, hat(d / rho)));
        }
    }
    for row in &mut u {
        let sum: f64 = row.iter().map(|e| e.1).sum();
        for e in row.iter_mut() {
            e.1 /= sum;
        }
    }
    let lap = Laplacian::new(mesh, MassKind::Lumped, 1.0 / area);
    let mass = lap
        .mass
        .as_diagonal()
        .context("the lumped mass is diagonal")?;
    let p = samples.len();
    // Column j of U: (vertex, U_xj) by increasing vertex.
    let mut columns: Vec<Vec<(u32, f64)>> = vec![Vec::new(); p];
    for (x, row) in u.iter().enumerate() {
        for &(j, w) in row {
            columns[j as usize].push((x as u32, w));
        }
    }
    // W U, row by row: (W U)_x = Σ_y W_xy U_y (W symmetric: column x holds row x).
    let w = &lap.stiffness;
    let wu: Vec<Row> = (0..n)
        .into_par_iter()
        .map_init(
            || SparseRow::new(p),
            |acc, x| {
                for k in w.col_start[x] as usize..w.col_start[x + 1] as usize {
                    let (y, wxy) = (w.row[k] as usize, w.val[k]);
                    for &(j, uyj) in &u[y] {
                        acc.add(j, wxy * uyj);
                    }
                }
                acc.take()
            },
        )
        .collect();
    // Row i of Ā = Uᵀ M U and of Uᵀ (W U): Σ over the vertices x of column i of
    // U_xi M_x U_x and U_xi (W U)_x.
    let rows: Vec<(Row, Row)> = columns
        .par_iter()
        .map_init(
            || (SparseRow::new(p), SparseRow::new(p)),
            |(a, b), column| {
                for &(x, uxi) in column {
                    let x = x as usize;
                    for &(j, uxj) in &u[x] {
                        a.add(j, mass[x] * uxi * uxj);
                    }
                    for &(j, v) in &wu[x] {
                        b.add(j, uxi * v);
                    }
                }
                (a.take(), b.take())
            },
        )
        .collect();
    let mut a_bar = Vec::new();
    let mut w_bar = Vec::new();
    for (i, (a, b)) in rows.into_iter().enumerate() {
        a_bar.extend(a.into_iter().map(|(j, v)| (i as u32, j, v)));
        // Symmetrised: half to (i, j), half to (j, i).
        for (j, v) in b {
            w_bar.push((i as u32, j, 0.5 * v));
            w_bar.push((j, i as u32, 0.5 * v));
        }
    }
    let reduced = Laplacian {
        stiffness: SparseSym::from_triplets(p, w_bar),
        mass: SparseSym::from_triplets(p, a_bar),
        mass_kind: MassKind::Consistent,
        degenerate_faces: 0,
    };
    let settings = EigenSettings {
        mass: MassKind::Consistent,
        ..Default::default()
    };
    let basis = Eigenbasis::compute(&reduced, &settings).with_context(|| {
        format!(
            "reduced eigenproblem ({p} hat functions on {n} vertices{})",
            if 2 * p > n {
                ": with p near n they are nearly dependent; fewer --scalable-samples help"
            } else {
                ""
            }
        )
    })?;
    Ok(Reduced {
        samples,
        u,
        basis,
        mass,
    })
}

/// A sparse row: (column, value) by increasing column.
type Row = Vec<(u32, f64)>;

/// A sparse row accumulated in a dense array of the row's length.
struct SparseRow {
    values: Vec<f64>,
    seen: Vec<bool>,
    touched: Vec<u32>,
}

impl SparseRow {
    fn new(len: usize) -> SparseRow {
        SparseRow {
            values: vec![0.0; len],
            seen: vec![false; len],
            touched: Vec::new(),
        }
    }

    fn add(&mut self, j: u32, v: f64) {
        if !std::mem::replace(&mut self.seen[j as usize], true) {
            self.touched.push(j);
        }
        self.values[j as usize] += v;
    }

    /// The entries by increasing column; the accumulator is left empty.
    fn take(&mut self) -> Row {
        self.touched.sort_unstable();
        let row = self
            .touched
            .iter()
            .map(|&j| {
                self.seen[j as usize] = false;
                (j, std::mem::take(&mut self.values[j as usize]))
            })
            .collect();
        self.touched.clear();
        row
    }
}

impl Reduced {
    /// The shape for [`super::rematching::match_reduced`].
    pub fn into_low_shape(self, mesh: &Mesh) -> Result<LowShape> {
        let low = SpectralShape {
            mass: ShapeMass::Consistent(self.basis.mass),
            values: self.basis.values,
            vectors: self.basis.vectors,
        };
        let positions: Vec<[f64; 3]> = self
            .samples
            .iter()
            .map(|&v| mesh.positions[v as usize])
            .collect();
        LowShape::assemble(
            mesh,
            low,
            &positions,
            |x| &self.u[x][..],
            Some(ShapeMass::Lumped(self.mass)),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_from_before_the_dense_steps_read_as_none() {
        let old: ScalableSettings =
            serde_json::from_str(r#"{"samples":3000,"dist_ratio":4.0}"#).unwrap();
        assert_eq!(old.dense_iterations, 0);
        assert_eq!(ScalableSettings::default().dense_iterations, 2);
    }
}
