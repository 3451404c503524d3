//! A sparse LDLᵀ factorisation (CHOLMOD's simplicial factor and fill-reducing ordering),
//! solved here for blocks of right-hand sides stored by rows: n × b row-major, a vertex's
//! b values side by side, so that every update of the triangular solves is one contiguous
//! b-wide AXPY (the heat method's 64 sources at a time, `crate::geodesics`).
//!
//! On meshes (small supernodes) this is about 2.5× faster than CHOLMOD's supernodal solve
//! with column-major blocks (michael0, 64 right-hand sides: 40 ms against 99 ms), needs
//! no BLAS, and gives the same bits on every CPU: the AVX2 path performs the same
//! operations in the same order as the scalar one (Rust never fuses a multiply and an add).

use anyhow::Result;

use crate::ffi::cholmod as ffi;
use crate::spectral::SparseSym;

/// P A Pᵀ = L D Lᵀ of a symmetric positive definite matrix A.
pub struct Ldlt {
    n: usize,
    /// Row k of P A Pᵀ is row `perm[k]` of A.
    perm: Vec<u32>,
    /// `inverse[perm[k]] = k`.
    inverse: Vec<u32>,
    /// Column j: entries `col_start[j]..col_start[j + 1]` of `row`/`val`, the first being
    /// (j, D_jj), the others L's (rows > j; L's unit diagonal is not stored).
    col_start: Vec<u32>,
    row: Vec<u32>,
    val: Vec<f64>,
}

impl Ldlt {
    /// Factorises `a` (both triangles stored) in an ordering CHOLMOD chooses; an error
    /// when it is not positive definite.
    pub fn new(a: &SparseSym) -> Result<Ldlt> {
        Self::factor(a, &[])
    }

    /// Factorises `a` in the ordering of `like` (a matrix of the same pattern), so that
    /// right-hand sides of both share one row order.
    pub fn in_order_of(a: &SparseSym, like: &Ldlt) -> Result<Ldlt> {
        Self::factor(a, &like.perm)
    }

    fn factor(a: &SparseSym, order: &[u32]) -> Result<Ldlt> {
        let matrix = ffi::CsView {
            n: a.n,
            col_start: &a.col_start,
            row: &a.row,
            val: &a.val,
        };
        let parts = ffi::ldlt_factor(matrix, order)?;
        let mut inverse = vec![0u32; a.n];
        for (k, &p) in parts.perm.iter().enumerate() {
            inverse[p as usize] = k as u32;
        }
        Ok(Ldlt {
            n: a.n,
            perm: parts.perm,
            inverse,
            col_start: parts.col_start,
            row: parts.row,
            val: parts.val,
        })
    }

    /// The position of A's row `i` in the factor's order (where its right-hand side goes).
    pub fn position(&self, i: u32) -> usize {
        self.inverse[i as usize] as usize
    }

    /// Whether `other`'s rows are in this factor's order.
    pub fn same_order(&self, other: &Ldlt) -> bool {
        self.perm == other.perm
    }

    /// Solves P A Pᵀ y = r in place: `y` holds r on entry and y on exit, n × b row-major,
    /// rows in the factor's order ([`Self::position`]). The forward substitution skips
    /// the rows that are still all zero (a right-hand side of a few nonzero rows, such as
    /// the heat method's unit impulses, touches only their elimination-tree paths).
    pub fn solve_permuted(&self, y: &mut [f64], b: usize) {
        assert_eq!(y.len(), self.n * b, "right-hand sides of n × b values");
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (checked just above).
            return unsafe { self.solve_avx2(y, b) };
        }
        self.solve_body(y, b)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn solve_avx2(&self, y: &mut [f64], b: usize) {
        self.solve_body(y, b)
    }

    #[inline(always)]
    fn solve_body(&self, y: &mut [f64], b: usize) {
        let column = |j: usize| self.col_start[j] as usize..self.col_start[j + 1] as usize;
        // L z = r: column by column, z_i -= L_ij z_j for the rows i > j of column j.
        for j in 0..self.n {
            let (done, below) = y.split_at_mut((j + 1) * b);
            let zj = &done[j * b..];
            if zj.iter().all(|&v| v == 0.0) {
                continue;
            }
            for q in column(j).skip(1) {
                let (i, l) = (self.row[q] as usize, self.val[q]);
                let zi = &mut below[(i - j - 1) * b..][..b];
                for (zi, &zj) in zi.iter_mut().zip(zj) {
                    *zi -= l * zj;
                }
            }
        }
        // D w = z.
        for j in 0..self.n {
            let d = self.val[self.col_start[j] as usize];
            y[j * b..(j + 1) * b].iter_mut().for_each(|v| *v /= d);
        }
        // Lᵀ y = w: from the last row up, y_j -= Σ L_ij y_i over the rows i > j, in
        // lanes of LANES values held in registers over the whole column (the same
        // operations in the same order per value as one row update at a time).
        const LANES: usize = 16;
        for j in (0..self.n).rev() {
            let (done, below) = y.split_at_mut((j + 1) * b);
            let yj = &mut done[j * b..];
            let whole = b - b % LANES;
            for c in (0..whole).step_by(LANES) {
                let mut acc: [f64; LANES] = yj[c..c + LANES].try_into().expect("lanes");
                for q in column(j).skip(1) {
                    let (i, l) = (self.row[q] as usize, self.val[q]);
                    let yi = &below[(i - j - 1) * b + c..][..LANES];
                    for (a, &v) in acc.iter_mut().zip(yi) {
                        *a -= l * v;
                    }
                }
                yj[c..c + LANES].copy_from_slice(&acc);
            }
            for q in column(j).skip(1) {
                let (i, l) = (self.row[q] as usize, self.val[q]);
                let yi = &below[(i - j - 1) * b + whole..][..b - whole];
                for (yj, &yi) in yj[whole..].iter_mut().zip(yi) {
                    *yj -= l * yi;
                }
            }
        }
    }
}

/// The version of CHOLMOD, whose ordering and factorisation decide the factors' bits.
pub fn cholmod_version() -> String {
    ffi::cholmod_version()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The 1-D Laplacian plus identity on a path of n vertices (tridiagonal, SPD).
    fn path(n: usize) -> SparseSym {
        let mut t = Vec::new();
        for i in 0..n as u32 {
            t.push((i, i, 3.0));
            if i + 1 < n as u32 {
                t.push((i, i + 1, -1.0));
                t.push((i + 1, i, -1.0));
            }
        }
        SparseSym::from_triplets(n, t)
    }

    fn times(a: &SparseSym, x: &[f64], b: usize) -> Vec<f64> {
        let mut out = vec![0.0; x.len()];
        for j in 0..a.n {
            for q in a.col_start[j] as usize..a.col_start[j + 1] as usize {
                let i = a.row[q] as usize;
                for c in 0..b {
                    out[i * b + c] += a.val[q] * x[j * b + c];
                }
            }
        }
        out
    }

    #[test]
    fn solves_blocks_of_rows_in_the_original_order_through_the_permutation() {
        let (n, b) = (200, 5);
        let a = path(n);
        let f = Ldlt::new(&a).unwrap();
        // Column c of the right-hand sides: a unit impulse at vertex 37c + 3, and a dense one.
        let mut r = vec![0.0; n * b];
        for c in 0..b - 1 {
            r[(37 * c + 3) * b + c] = 1.0;
        }
        for i in 0..n {
            r[i * b + b - 1] = (i as f64 * 0.1).sin();
        }
        let mut y = vec![0.0; n * b];
        for i in 0..n {
            let k = f.position(i as u32);
            y[k * b..(k + 1) * b].copy_from_slice(&r[i * b..(i + 1) * b]);
        }
        f.solve_permuted(&mut y, b);
        let mut x = vec![0.0; n * b];
        for k in 0..n {
            let i = f.perm[k] as usize;
            x[i * b..(i + 1) * b].copy_from_slice(&y[k * b..(k + 1) * b]);
        }
        let ax = times(&a, &x, b);
        let worst = ax
            .iter()
            .zip(&r)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-13, "residual {worst}");
    }

    #[test]
    fn the_dispatched_solve_has_the_bits_of_the_scalar_one_with_remainder_lanes() {
        // 37 right-hand sides: two register chunks of 16 and 5 left over.
        let (n, b) = (300, 37);
        let f = Ldlt::new(&path(n)).unwrap();
        let r: Vec<f64> = (0..n * b)
            .map(|x| {
                if x % 7 == 0 {
                    (x as f64 * 0.37).cos()
                } else {
                    0.0
                }
            })
            .collect();
        let (mut fast, mut plain) = (r.clone(), r);
        f.solve_permuted(&mut fast, b);
        f.solve_body(&mut plain, b);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&fast), bits(&plain));
        assert!(fast.iter().any(|&v| v != 0.0));
    }

    #[test]
    fn a_second_matrix_of_the_pattern_is_factorised_in_the_first_ones_order() {
        let a = path(50);
        let mut b = path(50);
        b.val.iter_mut().for_each(|v| *v *= 2.0);
        let (fa, fb) = (Ldlt::new(&a).unwrap(), Ldlt::new(&b).unwrap());
        let fb_like_a = Ldlt::in_order_of(&b, &fa).unwrap();
        assert_eq!(fb_like_a.perm, fa.perm);
        // 2A = L (2D) Lᵀ, exactly in binary: L's entries the same, D's doubled.
        assert_eq!(fb.perm, fa.perm);
        for j in 0..50 {
            let q = fa.col_start[j] as usize;
            assert_eq!(fb_like_a.val[q], 2.0 * fa.val[q]);
            let rest = q + 1..fa.col_start[j + 1] as usize;
            assert_eq!(fb_like_a.val[rest.clone()], fa.val[rest]);
        }
    }

    #[test]
    fn an_indefinite_matrix_is_an_error() {
        let mut a = path(10);
        for q in 0..a.val.len() {
            if a.row[q] == 4 && a.col_start[4] as usize <= q && q < a.col_start[5] as usize {
                a.val[q] = -3.0;
            }
        }
        let e = Ldlt::new(&a).err().expect("not positive definite");
        assert!(e.to_string().contains("not positive definite"), "{e}");
    }
}
