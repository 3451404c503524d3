//! Functional maps with descriptor commutativity (Nogneng & Ovsjanikov 2017, pyFM's
//! `FunctionalMapping.fit`; the doc's §2).
//!
//! With D_X = Φ_Xᵀ M_X F_X (k × d, the projected descriptors), Op_X,i = Φ_Xᵀ M_X diag(f_X,i) Φ_X
//! (k × k, symmetric) and Δ_ab = (λ_B,b − λ_A,a)² / Σ Δ, the map C (k × k) minimises
//!
//! E(C) = w_descr ½‖C D_B − D_A‖² + w_lap ½ Σ Δ_ab C_ab² + w_dcomm Σ_i ½‖C Op_B,i − Op_A,i C‖²
//!
//! with its first column fixed to (s·√(area_A/area_B), 0, …)ᵀ, s = sign(φ_A,0(0) φ_B,0(0))
//! (constants to constants; both areas are 1 here), the rest starting at zero. L-BFGS
//! (argmin, memory 10, Moré–Thuente line search with scipy's c₁ = 1e-3, c₂ = 0.9) stops as
//! scipy's `fmin_l_bfgs_b` does by default: when the relative decrease of the energy
//! (f_k − f_{k+1}) / max(|f_k|, |f_{k+1}|, 1) is at most `factr`·ε = 1e7·ε ≈ 2.2e-9, or the
//! gradient norm is below 1e-5; at most 15 000 iterations.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use anyhow::{anyhow, Result};
use argmin::core::{
    CostFunction, Error, Executor, Gradient, IterState, Problem as ArgminProblem, Solver, State,
    TerminationReason, TerminationStatus, KV,
};
use argmin::solver::linesearch::MoreThuenteLineSearch;
use argmin::solver::quasinewton::LBFGS;
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use super::descriptors::{descriptor_blocks, descriptors, DescriptorSettings, Signature};
use super::{ShapeMass, SpectralShape};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FmapsSettings {
    pub descriptors: DescriptorSettings,
    /// Weight of descriptor preservation.
    pub w_descr: f64,
    /// Weight of Laplacian commutativity.
    pub w_lap: f64,
    /// Weight of descriptor (multiplication operator) commutativity.
    pub w_dcomm: f64,
    pub max_iterations: u64,
}

impl Default for FmapsSettings {
    fn default() -> Self {
        FmapsSettings {
            descriptors: DescriptorSettings::default(),
            w_descr: 1e-1,
            w_lap: 1e-3,
            w_dcomm: 1.0,
            max_iterations: 15_000,
        }
    }
}

/// The optimised functional map and how the optimiser ended.
#[derive(Clone, Debug)]
pub struct FmapsResult {
    /// k × k, coefficients on B to coefficients on A.
    pub c: DMatrix<f64>,
    pub energy: f64,
    pub iterations: u64,
    /// argmin's termination reason.
    pub termination: String,
}

/// The last evaluation: free variables, energy, gradient of the free variables.
type Evaluated = (Vec<f64>, f64, Vec<f64>);

/// The NO17 energy of one pair, with everything that does not depend on C precomputed.
pub struct Energy {
    k: usize,
    w: (f64, f64, f64),
    /// D_A, D_B (k × d).
    da: DMatrix<f64>,
    db: DMatrix<f64>,
    /// [Op_A,1 … Op_A,d] and [Op_B,1 … Op_B,d] side by side (k × dk).
    ops_a: DMatrix<f64>,
    ops_b: DMatrix<f64>,
    /// Σ_i Op_A,i² and Σ_i Op_B,i².
    sq_a: DMatrix<f64>,
    sq_b: DMatrix<f64>,
    delta: DMatrix<f64>,
    first_column: f64,
    last: Mutex<Option<Evaluated>>,
}

/// A shape's descriptor operators [Φᵀ M diag(f_i) Φ]_i (k × ck per block of c columns),
/// kept across the pairs the shape is in: the WKS block once, and the block of each
/// landmark (vertex, position) once, up to [`CACHED_LANDMARK_BLOCKS`] of them. A cached
/// block is the very matrix an uncached computation gives (a block is always computed
/// alone, the same way), so maps do not depend on what was cached.
#[derive(Default)]
pub struct OperatorCache {
    blocks: Mutex<HashMap<BlockKey, Arc<DMatrix<f64>>>>,
}

/// A block of operators is named by its descriptors and the settings they were made with.
type BlockKey = (Signature, DescriptorSettings);

/// Landmark blocks an [`OperatorCache`] keeps: a shape's own landmarks (5 by default) on
/// both datasets, and some of the pair-dependent ones of TACO's target side (400 kB each on
/// michael).
pub const CACHED_LANDMARK_BLOCKS: usize = 16;

impl OperatorCache {
    fn get(&self, key: &BlockKey) -> Option<Arc<DMatrix<f64>>> {
        self.blocks
            .lock()
            .expect("operator cache")
            .get(key)
            .cloned()
    }

    /// Keeps `block` unless the cache already holds its limit of landmark blocks.
    fn keep(&self, key: BlockKey, block: Arc<DMatrix<f64>>) {
        let mut blocks = self.blocks.lock().expect("operator cache");
        let landmarks = blocks
            .keys()
            .filter(|(sig, _)| *sig != Signature::Wks)
            .count();
        if key.0 == Signature::Wks || landmarks < CACHED_LANDMARK_BLOCKS {
            blocks.insert(key, block);
        }
    }
}

/// A shape ready for FMaps: its eigenbasis and its cached operators.
pub struct FmapsShape {
    pub spectral: SpectralShape,
    pub operators: OperatorCache,
}

impl FmapsShape {
    pub fn new(spectral: SpectralShape) -> FmapsShape {
        FmapsShape {
            spectral,
            operators: OperatorCache::default(),
        }
    }
}

/// Rows of Φ at a time in [`operators`]: their pairwise products are a rows × k(k+1)/2
/// matrix (2048 × 1275 values, 21 MB, at k = 50).
const OPERATOR_ROWS: usize = 2048;

/// The operators Φᵀ M diag(f_j) Φ of the columns f_j of `f` (n × count) side by side
/// (k × count·k), from Φ (`phi`, n × ≥k) and M Φ (`mphi`, n × k); a column's block is the
/// same whatever columns it is computed with. With a lumped mass (`symmetric`), entry
/// (a, b) of block j is Σ_x f_j(x) (MΦ)_xa φ_b(x) for a ≤ b, mirrored below the diagonal
/// (exactly symmetric), from one GEMM of Fᵀ against the pairwise products (MΦ)_a φ_b
/// accumulated over row chunks of [`OPERATOR_ROWS`]: half the flops of k × n × k products.
/// With a consistent mass (Scalable FMaps' reduced basis: small n) each block is the
/// product (MΦ)ᵀ (diag(f_j) Φ).
fn operators(
    phi: &DMatrix<f64>,
    mphi: &DMatrix<f64>,
    symmetric: bool,
    f: &DMatrix<f64>,
) -> DMatrix<f64> {
    let (n, k, count) = (f.nrows(), mphi.ncols(), f.ncols());
    let mut ops = DMatrix::zeros(k, count * k);
    if !symmetric {
        let mphi_t = mphi.transpose();
        for j in 0..count {
            let fphi = DMatrix::from_fn(n, k, |x, b| f[(x, j)] * phi[(x, b)]);
            ops.columns_mut(j * k, k).copy_from(&(&mphi_t * fphi));
        }
        return ops;
    }
    if count == 0 {
        return ops;
    }
    let pairs: Vec<(usize, usize)> = (0..k).flat_map(|b| (0..=b).map(move |a| (a, b))).collect();
    let mut packed = DMatrix::zeros(count, pairs.len());
    for start in (0..n).step_by(OPERATOR_ROWS) {
        let rows = OPERATOR_ROWS.min(n - start);
        let products = DMatrix::from_fn(rows, pairs.len(), |x, p| {
            let (a, b) = pairs[p];
            mphi[(start + x, a)] * phi[(start + x, b)]
        });
        let f_t = f.rows(start, rows).transpose();
        packed.gemm(1.0, &f_t, &products, 1.0);
    }
    for j in 0..count {
        for (p, &(a, b)) in pairs.iter().enumerate() {
            let v = packed[(j, p)];
            ops[(a, j * k + b)] = v;
            ops[(b, j * k + a)] = v;
        }
    }
    ops
}

/// Φᵀ M F (k × d) and the side-by-side operators [Φᵀ M diag(f_i) Φ]_i (k × dk) of the
/// descriptors `f` (n × d, blocks `blocks` of [`descriptor_blocks`]), their blocks from
/// `cache` where it has them.
fn projections(
    shape: &SpectralShape,
    f: &DMatrix<f64>,
    k: usize,
    blocks: &[(Signature, usize, usize)],
    settings: &DescriptorSettings,
    cache: Option<&OperatorCache>,
) -> (DMatrix<f64>, DMatrix<f64>) {
    let phi = shape.vectors.columns(0, k).clone_owned();
    let mphi = shape.mass.times(phi.clone());
    let symmetric = matches!(shape.mass, ShapeMass::Lumped(_));
    // (M Φ)ᵀ as a k × n matrix: products with it go through the blocked GEMM
    // (`tr_mul` would take column dot products).
    let proj = mphi.transpose() * f;
    // The blocks the cache lacks are computed together: one pass over Φ's pairwise products.
    let key = |signature: Signature| (signature, settings.clone());
    let found: Vec<Option<Arc<DMatrix<f64>>>> = blocks
        .iter()
        .map(|&(signature, _, _)| cache.and_then(|c| c.get(&key(signature))))
        .collect();
    let missing: Vec<usize> = blocks
        .iter()
        .zip(&found)
        .filter(|(_, block)| block.is_none())
        .flat_map(|(&(_, first, count), _)| first..first + count)
        .collect();
    let computed = operators(&phi, &mphi, symmetric, &f.select_columns(&missing));
    let mut ops = DMatrix::zeros(k, f.ncols() * k);
    let mut next = 0;
    for (&(signature, first, count), block) in blocks.iter().zip(found) {
        let block = block.unwrap_or_else(|| {
            let block = Arc::new(computed.columns(next * k, count * k).clone_owned());
            next += count;
            if let Some(c) = cache {
                c.keep(key(signature), block.clone());
            }
            block
        });
        ops.columns_mut(first * k, count * k).copy_from(&*block);
    }
    (proj, ops)
}

fn sum_of_squares(ops: &DMatrix<f64>, k: usize) -> DMatrix<f64> {
    let mut s = DMatrix::zeros(k, k);
    for i in 0..ops.ncols() / k {
        let o = ops.columns(i * k, k);
        s += o * o;
    }
    s
}

impl Energy {
    /// The energy of the pair (A, B) with landmark vertices `lm_a[i] ↔ lm_b[i]`.
    /// `cache_a`, `cache_b`: the shapes' operator caches, if they have them.
    pub fn new(
        (a, cache_a): (&SpectralShape, Option<&OperatorCache>),
        (b, cache_b): (&SpectralShape, Option<&OperatorCache>),
        lm_a: &[u32],
        lm_b: &[u32],
        s: &FmapsSettings,
    ) -> Result<Energy> {
        let k = s.descriptors.k;
        a.require(k)?;
        b.require(k)?;
        if lm_a.len() != lm_b.len() {
            return Err(anyhow!(
                "{} landmarks on A, {} on B",
                lm_a.len(),
                lm_b.len()
            ));
        }
        let fa = descriptors(a, lm_a, &s.descriptors);
        let fb = descriptors(b, lm_b, &s.descriptors);
        let d = &s.descriptors;
        let (da, ops_a) = projections(a, &fa, k, &descriptor_blocks(lm_a, d), d, cache_a);
        let (db, ops_b) = projections(b, &fb, k, &descriptor_blocks(lm_b, d), d, cache_b);
        let mut delta = DMatrix::from_fn(k, k, |i, j| (b.values[j] - a.values[i]).powi(2));
        let total = delta.sum();
        if total > 0.0 {
            delta /= total;
        }
        let sign = (a.vectors[(0, 0)] * b.vectors[(0, 0)]).signum();
        Ok(Energy {
            k,
            w: (s.w_descr, s.w_lap, s.w_dcomm),
            sq_a: sum_of_squares(&ops_a, k),
            sq_b: sum_of_squares(&ops_b, k),
            da,
            db,
            ops_a,
            ops_b,
            delta,
            first_column: sign,
            last: Mutex::new(None),
        })
    }

    /// C from the free variables (columns 1… of C, column-major).
    fn map(&self, free: &[f64]) -> DMatrix<f64> {
        let k = self.k;
        let mut c = DMatrix::zeros(k, k);
        c[(0, 0)] = self.first_column;
        c.as_mut_slice()[k..].copy_from_slice(free);
        c
    }

    /// Energy and full gradient at C.
    fn evaluate(&self, c: &DMatrix<f64>) -> (f64, DMatrix<f64>) {
        let k = self.k;
        let (w_descr, w_lap, w_dcomm) = self.w;
        let r = c * &self.db - &self.da;
        let mut energy = w_descr * 0.5 * r.norm_squared();
        let mut grad = w_descr * r * self.db.transpose();
        let lap = c.component_mul(&self.delta);
        energy += w_lap * 0.5 * lap.dot(c);
        grad += w_lap * lap;
        // Σ_i ½‖C B_i − A_i C‖² is the quadratic form ½⟨C, H(C)⟩ with
        // H(C) = (Σ A_i²) C + C (Σ B_i²) − 2 Σ_i A_i C B_i (the operators are symmetric).
        let cb = c * &self.ops_b; // [C B_1 … C B_d]
        let d = cb.ncols() / k;
        let mut stacked = DMatrix::zeros(d * k, k); // C B_i stacked vertically
        for i in 0..d {
            stacked.rows_mut(i * k, k).copy_from(&cb.columns(i * k, k));
        }
        let cross = &self.ops_a * stacked;
        let h = &self.sq_a * c + c * &self.sq_b - 2.0 * cross;
        energy += w_dcomm * 0.5 * h.dot(c);
        grad += w_dcomm * h;
        (energy, grad)
    }

    fn cached(&self, free: &[f64]) -> (f64, Vec<f64>) {
        let mut last = self.last.lock().expect("energy cache");
        if let Some((x, e, g)) = last.as_ref() {
            if x.as_slice() == free {
                return (*e, g.clone());
            }
        }
        let (e, g) = self.evaluate(&self.map(free));
        let g = g.as_slice()[self.k..].to_vec();
        *last = Some((free.to_vec(), e, g.clone()));
        (e, g)
    }

    /// Minimises the energy from C = first column only.
    pub fn solve(self, max_iterations: u64) -> Result<FmapsResult> {
        let k = self.k;
        let x0 = vec![0.0; k * (k - 1)];
        let line = MoreThuenteLineSearch::new()
            .with_c(1e-3, 0.9)
            .map_err(|e| anyhow!("line search: {e}"))?;
        let solver = RelativeDecrease(
            LBFGS::new(line, 10)
                .with_tolerance_grad(1e-5)
                .and_then(|s| s.with_tolerance_cost(0.0))
                .map_err(|e| anyhow!("L-BFGS: {e}"))?,
        );
        let res = Executor::new(Problem(&self), solver)
            .configure(|st| st.param(x0).max_iters(max_iterations))
            .run()
            .map_err(|e| anyhow!("L-BFGS: {e}"))?;
        let st = res.state();
        let best = st
            .get_best_param()
            .ok_or_else(|| anyhow!("L-BFGS returned no parameters"))?;
        Ok(FmapsResult {
            c: self.map(best),
            energy: st.get_best_cost(),
            iterations: st.get_iter(),
            termination: st
                .get_termination_reason()
                .map(|r| r.text().to_string())
                .unwrap_or_default(),
        })
    }
}

type Lbfgs = LBFGS<MoreThuenteLineSearch<Vec<f64>, Vec<f64>, f64>, Vec<f64>, Vec<f64>, f64>;
type LbfgsState = IterState<Vec<f64>, Vec<f64>, (), (), (), f64>;

/// argmin's L-BFGS with scipy's relative stopping rule on the energy (`factr` = 1e7).
struct RelativeDecrease(Lbfgs);

impl<O> Solver<O, LbfgsState> for RelativeDecrease
where
    O: CostFunction<Param = Vec<f64>, Output = f64>
        + Gradient<Param = Vec<f64>, Gradient = Vec<f64>>,
{
    fn name(&self) -> &str {
        "L-BFGS (relative decrease)"
    }

    fn init(
        &mut self,
        p: &mut ArgminProblem<O>,
        s: LbfgsState,
    ) -> Result<(LbfgsState, Option<KV>), Error> {
        self.0.init(p, s)
    }

    fn next_iter(
        &mut self,
        p: &mut ArgminProblem<O>,
        s: LbfgsState,
    ) -> Result<(LbfgsState, Option<KV>), Error> {
        self.0.next_iter(p, s)
    }

    fn terminate(&mut self, s: &LbfgsState) -> TerminationStatus {
        let inner = <Lbfgs as Solver<O, LbfgsState>>::terminate(&mut self.0, s);
        if inner.terminated() {
            return inner;
        }
        let (prev, cost) = (s.get_prev_cost(), s.get_cost());
        if prev.is_finite()
            && (prev - cost) <= 1e7 * f64::EPSILON * prev.abs().max(cost.abs()).max(1.0)
        {
            return TerminationStatus::Terminated(TerminationReason::SolverConverged);
        }
        TerminationStatus::NotTerminated
    }
}

struct Problem<'a>(&'a Energy);

impl CostFunction for Problem<'_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, x: &Vec<f64>) -> Result<f64, Error> {
        Ok(self.0.cached(x).0)
    }
}

impl Gradient for Problem<'_> {
    type Param = Vec<f64>;
    type Gradient = Vec<f64>;
    fn gradient(&self, x: &Vec<f64>) -> Result<Vec<f64>, Error> {
        Ok(self.0.cached(x).1)
    }
}

/// The NO17 functional map of the pair (A, B).
pub fn fmaps(
    a: &SpectralShape,
    b: &SpectralShape,
    lm_a: &[u32],
    lm_b: &[u32],
    s: &FmapsSettings,
) -> Result<FmapsResult> {
    Energy::new((a, None), (b, None), lm_a, lm_b, s)?.solve(s.max_iterations)
}

/// [`fmaps`] of shapes that keep their operators across pairs (the same map).
pub fn fmaps_cached(
    a: &FmapsShape,
    b: &FmapsShape,
    lm_a: &[u32],
    lm_b: &[u32],
    s: &FmapsSettings,
) -> Result<FmapsResult> {
    let started = std::time::Instant::now();
    let energy = Energy::new(
        (&a.spectral, Some(&a.operators)),
        (&b.spectral, Some(&b.operators)),
        lm_a,
        lm_b,
        s,
    )?;
    let prepared = started.elapsed();
    let result = energy.solve(s.max_iterations)?;
    // TACO_LOG=taco::matching=trace: descriptors and operators, then L-BFGS.
    tracing::trace!(
        descriptors_and_operators = prepared.as_secs_f64(),
        optimisation = (started.elapsed() - prepared).as_secs_f64(),
        "fmaps"
    );
    Ok(result)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::matching::ShapeMass;

    /// The expanded commutativity term equals the direct sum of residuals, and the
    /// gradient matches finite differences.
    #[test]
    fn energy_and_gradient_are_consistent() {
        let k = 4;
        let sym = |seed: f64| {
            let m = DMatrix::from_fn(k, k, |i, j| ((i * 7 + j * 3) as f64 * seed).sin());
            &m + m.transpose()
        };
        let (a1, a2, b1, b2) = (sym(0.3), sym(0.7), sym(1.1), sym(1.9));
        let mut ops_a = DMatrix::zeros(k, 2 * k);
        ops_a.columns_mut(0, k).copy_from(&a1);
        ops_a.columns_mut(k, k).copy_from(&a2);
        let mut ops_b = DMatrix::zeros(k, 2 * k);
        ops_b.columns_mut(0, k).copy_from(&b1);
        ops_b.columns_mut(k, k).copy_from(&b2);
        let e = Energy {
            k,
            w: (0.1, 1e-3, 1.0),
            da: DMatrix::from_fn(k, 3, |i, j| (i + 2 * j) as f64 * 0.1),
            db: DMatrix::from_fn(k, 3, |i, j| ((i * j) as f64).cos()),
            sq_a: sum_of_squares(&ops_a, k),
            sq_b: sum_of_squares(&ops_b, k),
            ops_a,
            ops_b,
            delta: DMatrix::from_fn(k, k, |i, j| ((i as f64) - (j as f64)).powi(2) / 40.0),
            first_column: 1.0,
            last: Mutex::new(None),
        };
        let c = DMatrix::from_fn(k, k, |i, j| ((i * 5 + j) as f64 * 0.37).sin());
        let (energy, grad) = e.evaluate(&c);
        let direct = 0.1 * 0.5 * (&c * &e.db - &e.da).norm_squared()
            + 1e-3 * 0.5 * c.component_mul(&c).dot(&e.delta)
            + 0.5 * (&c * &b1 - &a1 * &c).norm_squared()
            + 0.5 * (&c * &b2 - &a2 * &c).norm_squared();
        assert!((energy - direct).abs() < 1e-12 * direct.abs());
        let h = 1e-6;
        for idx in 0..k * k {
            let (mut cp, mut cm) = (c.clone(), c.clone());
            cp.as_mut_slice()[idx] += h;
            cm.as_mut_slice()[idx] -= h;
            let fd = (e.evaluate(&cp).0 - e.evaluate(&cm).0) / (2.0 * h);
            assert!(
                (fd - grad.as_slice()[idx]).abs() < 1e-6,
                "entry {idx}: {fd} vs {}",
                grad.as_slice()[idx]
            );
        }
    }

    /// A made-up shape: n vertices, k "eigenpairs" (not orthonormal; the operators do not
    /// need it), lumped masses.
    fn shape(n: usize, k: usize, seed: f64) -> SpectralShape {
        SpectralShape {
            values: (0..k).map(|j| (j * j) as f64 * 0.5).collect(),
            vectors: DMatrix::from_fn(n, k, |x, j| ((x * 13 + j * 7) as f64 * seed).sin()),
            mass: ShapeMass::Lumped((0..n).map(|x| 1.0 + (x % 3) as f64).collect()),
        }
    }

    /// The operators of the pairwise-product GEMM are Φᵀ M diag(f) Φ, exactly symmetric,
    /// and a column's block does not depend on the columns computed with it.
    #[test]
    fn operators_are_the_projected_products_whatever_they_are_computed_with() {
        // n = 5000 > OPERATOR_ROWS: the products are accumulated over three row chunks.
        let (n, k) = (5000, 6);
        let lumped = shape(n, k, 0.013);
        let ShapeMass::Lumped(m) = &lumped.mass else {
            unreachable!()
        };
        // The same masses as a consistent (sparse) matrix, with neighbours coupled.
        let entries = (0..n as u32)
            .map(|x| (x, x, m[x as usize]))
            .chain((1..n as u32).flat_map(|x| [(x - 1, x, 0.1), (x, x - 1, 0.1)]))
            .collect();
        let consistent =
            ShapeMass::Consistent(crate::spectral::SparseSym::from_triplets(n, entries));
        let f = DMatrix::from_fn(n, 3, |x, j| ((x * (j + 2)) as f64 * 0.001).cos());
        let phi = &lumped.vectors;
        for (mass, symmetric) in [(&lumped.mass, true), (&consistent, false)] {
            let mphi = mass.times(phi.clone());
            let together = operators(phi, &mphi, symmetric, &f);
            for j in 0..3 {
                let block = together.columns(j * k, k);
                if symmetric {
                    assert_eq!(block, block.transpose(), "block {j} symmetric");
                }
                let direct =
                    mphi.transpose() * DMatrix::from_fn(n, k, |x, b| f[(x, j)] * phi[(x, b)]);
                assert!((&direct - block).abs().max() < 1e-9 * direct.abs().max());
                let alone = operators(phi, &mphi, symmetric, &f.columns(j, 1).clone_owned());
                assert_eq!(alone.as_slice(), block.clone_owned().as_slice());
            }
        }
    }

    /// Operators from the cache are the very matrices an uncached energy computes, and the
    /// cache keeps the WKS block and each (landmark, position) block once.
    #[test]
    fn cached_operators_are_the_uncached_ones() {
        let s = FmapsSettings {
            descriptors: DescriptorSettings {
                k: 6,
                energies: 10,
                step: 3,
            },
            ..FmapsSettings::default()
        };
        let (a, b, c) = (
            FmapsShape::new(shape(40, 8, 0.11)),
            FmapsShape::new(shape(40, 8, 0.23)),
            FmapsShape::new(shape(40, 8, 0.37)),
        );
        let energy = |x: &FmapsShape, y: &FmapsShape, lx: &[u32], ly: &[u32], cached: bool| {
            let (cx, cy) = if cached {
                (Some(&x.operators), Some(&y.operators))
            } else {
                (None, None)
            };
            Energy::new((&x.spectral, cx), (&y.spectral, cy), lx, ly, &s).unwrap()
        };
        // a → b fills both caches; a → c and b → c reuse a's and b's blocks.
        energy(&a, &b, &[3, 17], &[5, 17], true);
        for (x, y, lx, ly) in [(&a, &c, [3u32, 17], [9u32, 2]), (&b, &c, [5, 17], [9, 2])] {
            let (warm, cold) = (energy(x, y, &lx, &ly, true), energy(x, y, &lx, &ly, false));
            assert_eq!(warm.ops_a.as_slice(), cold.ops_a.as_slice());
            assert_eq!(warm.ops_b.as_slice(), cold.ops_b.as_slice());
            assert_eq!(warm.sq_a.as_slice(), cold.sq_a.as_slice());
            assert_eq!(warm.da.as_slice(), cold.da.as_slice());
        }
        // 30 descriptor columns kept of 10 × 3 (every 3rd): 4 WKS, 3 + 3 landmark ones.
        assert_eq!(
            descriptor_blocks(&[3, 17], &s.descriptors),
            [
                (Signature::Wks, 0, 4),
                (
                    Signature::Landmark {
                        vertex: 3,
                        position: 0
                    },
                    4,
                    3
                ),
                (
                    Signature::Landmark {
                        vertex: 17,
                        position: 1
                    },
                    7,
                    3
                ),
            ]
        );
        let blocks = |x: &FmapsShape| x.operators.blocks.lock().unwrap().len();
        assert_eq!((blocks(&a), blocks(&b), blocks(&c)), (3, 3, 3));
    }
}
