//! Scores of one vertex map against its ground truth (the doc's §6): per source vertex x
//! the error e(x) = d_B(T(x), G(x)) / diam(B); AGE = mean error; the accuracy curve
//! acc(t) = 100·|{x : e(x) ≤ t}| / n at t = 0, 0.001, …, 0.5 (501 values); AUC = Σ acc(t_i)·0.001
//! (the rectangle rule Table 1 matches; maximum 501 × 0.1 = 50.1) and AUC_trapz (trapezoids, maximum
//! 50). The √area normalisation multiplies every error by diam(B)/√area(B).

use serde::{Deserialize, Serialize};

/// Thresholds of the accuracy curve: t_i = i / 1000, i = 0..=500.
pub const THRESHOLDS: usize = 501;
pub const THRESHOLD_STEP: f64 = 0.001;

pub fn threshold(i: usize) -> f64 {
    i as f64 / 1000.0
}

/// The accuracy curve (percent) of `errors`.
pub fn accuracy_curve(errors: &[f64]) -> Vec<f64> {
    let mut sorted = errors.to_vec();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len().max(1) as f64;
    (0..THRESHOLDS)
        .map(|i| {
            let t = threshold(i);
            100.0 * sorted.partition_point(|&e| e <= t) as f64 / n
        })
        .collect()
}

/// Σ acc(t_i) · 0.001.
pub fn auc_rectangles(curve: &[f64]) -> f64 {
    curve.iter().sum::<f64>() * THRESHOLD_STEP
}

/// The trapezoid rule on the same grid.
pub fn auc_trapezoids(curve: &[f64]) -> f64 {
    curve.windows(2).map(|w| 0.5 * (w[0] + w[1])).sum::<f64>() * THRESHOLD_STEP
}

/// The scores of one error sample under one normalisation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scores {
    pub age: f64,
    pub auc: f64,
    pub auc_trapz: f64,
    /// Percent of errors equal to 0.
    pub acc0: f64,
    /// Share of errors above 0.5.
    pub above_half: f64,
    pub curve: Vec<f64>,
}

/// Scores of `errors` (already normalised).
pub fn scores(errors: &[f64]) -> Scores {
    let curve = accuracy_curve(errors);
    let n = errors.len().max(1) as f64;
    Scores {
        age: errors.iter().sum::<f64>() / n,
        auc: auc_rectangles(&curve),
        auc_trapz: auc_trapezoids(&curve),
        acc0: curve[0],
        above_half: errors.iter().filter(|&&e| e > 0.5).count() as f64 / n,
        curve,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn perfect_map_has_the_maximum_auc() {
        let s = scores(&[0.0; 10]);
        assert_eq!(s.age, 0.0);
        assert!((s.auc - 501.0 * 0.1).abs() < 1e-9);
        assert!((s.auc_trapz - 50.0).abs() < 1e-9);
        assert_eq!(s.acc0, 100.0);
    }

    #[test]
    fn thresholds_count_errors_at_or_below() {
        let c = accuracy_curve(&[0.001, 0.0025, 0.6]);
        assert!((c[0] - 0.0).abs() < 1e-12);
        assert!((c[1] - 100.0 / 3.0).abs() < 1e-12);
        assert!((c[3] - 200.0 / 3.0).abs() < 1e-12);
        assert!((c[500] - 200.0 / 3.0).abs() < 1e-12);
    }

    /// For errors below 0.5, the trapezoid AUC is 100·(0.5 − AGE) up to the grid's
    /// discretisation, the rectangle AUC 0.05·(1 + acc(0)/100) above it.
    #[test]
    fn auc_follows_age() {
        let errors: Vec<f64> = (0..2000)
            .map(|i| (i as f64 * 0.618).fract() * 0.1)
            .collect();
        let s = scores(&errors);
        assert!((s.auc_trapz - 100.0 * (0.5 - s.age)).abs() < 2e-3);
        assert!((s.auc - s.auc_trapz - 0.05 * (1.0 + s.acc0 / 100.0)).abs() < 1e-9);
    }
}
