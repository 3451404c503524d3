//! Wave-kernel descriptors (pyFM's scaled `auto_WKS` and `lm_WKS`, the doc's §1).
//!
//! From the first k eigenpairs of a unit-area shape (|λ| ascending): e_min = ln|λ₁|,
//! e_max = ln|λ_{k−1}|, σ = 7 (e_max − e_min)/E, then e_min += 2σ, e_max −= 2σ and
//! energies e_t = linspace(e_min, e_max, E); weights c_tj = exp(−(e_t − ln λ_j)²/(2σ²)).
//! - WKS(x, t) = Σ_j c_tj φ_j(x)² / Σ_j c_tj over eigenpairs with λ > 1e-5;
//! - WKM_ℓ(x, t) = Σ_j c_tj φ_j(ℓ) φ_j(x) / Σ_j c_tj over eigenpairs with λ > 1e-2.
//!
//! The descriptor set of a shape is the columns [WKS | WKM_ℓ1 | … | WKM_ℓp] (landmark-major),
//! every `step`-th column kept (0, step, 2·step, …), each divided by its L²(M) norm on its
//! own shape.

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use super::SpectralShape;

#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct DescriptorSettings {
    /// Eigenpairs used (φ₀ included): the functional map's size.
    pub k: usize,
    /// Energies E per signature.
    pub energies: usize,
    /// Keep every `step`-th column.
    pub step: usize,
}

impl Default for DescriptorSettings {
    fn default() -> Self {
        DescriptorSettings {
            k: 50,
            energies: 100,
            step: 5,
        }
    }
}

/// Eigenvalue floors of the two signatures.
const WKS_MIN_EIGENVALUE: f64 = 1e-5;
const WKM_MIN_EIGENVALUE: f64 = 1e-2;

/// The energies and σ of `auto_WKS` for eigenvalues `values` (the first k).
fn energies(values: &[f64], count: usize) -> (Vec<f64>, f64) {
    let mut abs: Vec<f64> = values.iter().map(|v| v.abs()).collect();
    abs.sort_by(f64::total_cmp);
    let (mut lo, mut hi) = (abs[1].ln(), abs[abs.len() - 1].ln());
    let sigma = 7.0 * (hi - lo) / count as f64;
    lo += 2.0 * sigma;
    hi -= 2.0 * sigma;
    let e = (0..count)
        .map(|t| {
            if count == 1 {
                lo
            } else {
                lo + (hi - lo) * t as f64 / (count - 1) as f64
            }
        })
        .collect();
    (e, sigma)
}

/// Normalised weights c_tj / Σ_j c_tj for energies `ts` over the eigenpairs `js`
/// (|js| × |ts|).
fn weights(
    values: &[f64],
    js: &[usize],
    energies: &[f64],
    ts: &[usize],
    sigma: f64,
) -> DMatrix<f64> {
    let mut w = DMatrix::from_fn(js.len(), ts.len(), |j, t| {
        let d = energies[ts[t]] - values[js[j]].abs().ln();
        (-d * d / (2.0 * sigma * sigma)).exp()
    });
    for mut col in w.column_iter_mut() {
        let s = col.sum();
        col /= s;
    }
    w
}

/// What a block of consecutive columns of [`descriptors`] holds: the WKS columns, or the
/// WKM columns of the landmark at `vertex`, the `position`-th (0-based) of the pair's
/// landmarks. A block's columns depend on the shape, the settings and this only.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Signature {
    Wks,
    Landmark { vertex: u32, position: usize },
}

/// The blocks of [`descriptors`]' columns, in order: (what, first column, columns).
pub fn descriptor_blocks(
    landmarks: &[u32],
    s: &DescriptorSettings,
) -> Vec<(Signature, usize, usize)> {
    let e = s.energies;
    let kept: Vec<usize> = (0..e * (1 + landmarks.len()))
        .step_by(s.step.max(1))
        .collect();
    let in_range = |lo: usize, hi: usize| kept.iter().filter(|&&c| c >= lo && c < hi).count();
    let mut blocks = vec![(Signature::Wks, 0, in_range(0, e))];
    for (position, &vertex) in landmarks.iter().enumerate() {
        let start = blocks.last().map_or(0, |&(_, first, count)| first + count);
        let count = in_range(e * (1 + position), e * (2 + position));
        blocks.push((Signature::Landmark { vertex, position }, start, count));
    }
    blocks
}

/// The descriptor set (n × d) of `shape` with landmark vertices `landmarks`.
pub fn descriptors(
    shape: &SpectralShape,
    landmarks: &[u32],
    s: &DescriptorSettings,
) -> DMatrix<f64> {
    let k = s.k.min(shape.k());
    let values = &shape.values[..k];
    let (energies, sigma) = energies(values, s.energies);
    let e = s.energies;
    let kept: Vec<usize> = (0..e * (1 + landmarks.len()))
        .step_by(s.step.max(1))
        .collect();
    let n = shape.n();
    let mut out = DMatrix::<f64>::zeros(n, kept.len());

    // WKS columns: (Φ ∘ Φ) W.
    let wks_cols: Vec<usize> = kept.iter().copied().filter(|&c| c < e).collect();
    let js: Vec<usize> = (0..k).filter(|&j| values[j] > WKS_MIN_EIGENVALUE).collect();
    if !wks_cols.is_empty() && !js.is_empty() {
        let sq = DMatrix::from_fn(n, js.len(), |x, j| shape.vectors[(x, js[j])].powi(2));
        let w = weights(values, &js, &energies, &wks_cols, sigma);
        out.columns_mut(0, wks_cols.len()).copy_from(&(sq * w));
    }
    // Landmark columns: Φ diag(φ(ℓ)) W, landmark-major.
    let js: Vec<usize> = (0..k).filter(|&j| values[j] > WKM_MIN_EIGENVALUE).collect();
    let phi = DMatrix::from_fn(n, js.len(), |x, j| shape.vectors[(x, js[j])]);
    let mut col = wks_cols.len();
    for (l, &vertex) in landmarks.iter().enumerate() {
        let ts: Vec<usize> = kept
            .iter()
            .filter(|&&c| c >= e * (1 + l) && c < e * (2 + l))
            .map(|&c| c - e * (1 + l))
            .collect();
        if ts.is_empty() || js.is_empty() {
            continue;
        }
        let mut w = weights(values, &js, &energies, &ts, sigma);
        for (j, mut row) in w.row_iter_mut().enumerate() {
            row *= shape.vectors[(vertex as usize, js[j])];
        }
        out.columns_mut(col, ts.len()).copy_from(&(&phi * w));
        col += ts.len();
    }
    // L²(M) normalisation on this shape.
    for mut c in out.column_iter_mut() {
        let norm = shape.mass.norm_squared(c.as_slice()).sqrt();
        if norm > 0.0 {
            c /= norm;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn energies_follow_auto_wks() {
        let values = [0.0, 1.0, 2.0, 4.0, 8.0];
        let (e, sigma) = energies(&values, 3);
        let span = 8f64.ln();
        assert!((sigma - 7.0 * span / 3.0).abs() < 1e-12);
        assert!((e[0] - 2.0 * sigma).abs() < 1e-12);
        assert!((e[2] - (span - 2.0 * sigma)).abs() < 1e-12);
        assert!((e[1] - span / 2.0).abs() < 1e-12);
    }
}
