//! Spectral machinery (paper §4.1 Fig. 5, §4.2 Fig. 7; `docs/metrics.md`): the
//! cotangent Laplacian, its smallest generalized eigenpairs (Spectra on Eigen's sparse LDLᵀ, through
//! [`crate::ffi::spectra`]), spectral offsets and the quality of functional maps.
//!
//! Conventions:
//! - stiffness W: for every triangle and corner l opposite edge (i, j), `w = cot θ_l / 2` is
//!   subtracted from W_ij, W_ji and added to W_ii, W_jj (natural boundary conditions: a
//!   boundary edge gets one term). Symmetric positive semi-definite, rows sum to 0;
//! - mass M: lumped (barycentric, diagonal `m_i = Σ area(t)/3`) by default, or the
//!   consistent linear FEM mass (`M_ii = Σ area/6`, `M_ij = Σ area/12`); never mixed;
//! - units: areas are multiplied by `area_scale`; taco uses `1 / area(original)` for an
//!   original and its remesh alike, so eigenvalues are in units of the original's total
//!   area (λ_raw = λ / area_raw);
//! - eigenvectors are M-orthonormal (`ΦᵀMΦ = I`), stored n×k column-major (nalgebra),
//!   eigenvalues ascending, λ₀ (|λ| < 1e-9·λ_max) clamped to 0.

use anyhow::{bail, Context, Result};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::ffi::spectra as ffi;
use crate::io::npy::{npz_array, npz_bytes, open_npz, Array, Data};
use crate::mesh::{cross, dot, norm, sub, Mesh};

/// Which mass matrix.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum MassKind {
    /// Barycentric lumped (diagonal): what pyFM and the paper's lineage use.
    Lumped,
    /// Consistent linear finite-element mass (sparse).
    Consistent,
}

/// A sparse symmetric n×n matrix in compressed sparse columns, both triangles stored,
/// rows sorted within each column.
#[derive(Clone, Debug, PartialEq)]
pub struct SparseSym {
    pub n: usize,
    pub col_start: Vec<u32>,
    pub row: Vec<u32>,
    pub val: Vec<f64>,
}

impl SparseSym {
    /// From (row, column, value) entries; duplicates are summed in the order given
    /// (deterministic for a deterministic input order). Entries are bucketed by column,
    /// then each column stably by row: O(entries) apart from the short per-column sorts.
    pub fn from_triplets(n: usize, entries: Vec<(u32, u32, f64)>) -> SparseSym {
        let mut bucket_start = vec![0usize; n + 1];
        for &(_, c, _) in &entries {
            bucket_start[c as usize + 1] += 1;
        }
        for j in 0..n {
            bucket_start[j + 1] += bucket_start[j];
        }
        let mut next = bucket_start.clone();
        let mut by_column = vec![(0u32, 0.0f64); entries.len()];
        for (r, c, v) in entries {
            let slot = &mut next[c as usize];
            by_column[*slot] = (r, v);
            *slot += 1;
        }
        let mut col_start = vec![0u32; n + 1];
        let mut row = Vec::with_capacity(by_column.len());
        let mut val: Vec<f64> = Vec::with_capacity(by_column.len());
        for j in 0..n {
            let column = &mut by_column[bucket_start[j]..bucket_start[j + 1]];
            column.sort_by_key(|&(r, _)| r); // stable: keeps the summation order
            let mut last = None;
            for &(r, v) in column.iter() {
                if last == Some(r) {
                    *val.last_mut().expect("an entry") += v;
                } else {
                    row.push(r);
                    val.push(v);
                    last = Some(r);
                }
            }
            col_start[j + 1] = row.len() as u32;
        }
        SparseSym {
            n,
            col_start,
            row,
            val,
        }
    }

    /// b·A + diag(d): A's entries scaled by b, d_j added to the diagonal entry of column j
    /// (inserted where A has none). The same values as [`SparseSym::from_triplets`] of b·A's
    /// entries followed by the diagonal's.
    pub fn scaled_plus_diagonal(&self, b: f64, d: &[f64]) -> SparseSym {
        assert_eq!(d.len(), self.n, "one diagonal value per column");
        let mut col_start = Vec::with_capacity(self.n + 1);
        col_start.push(0u32);
        let mut row = Vec::with_capacity(self.row.len() + self.n);
        let mut val = Vec::with_capacity(self.row.len() + self.n);
        for (j, &dj) in d.iter().enumerate() {
            let (s, e) = (self.col_start[j] as usize, self.col_start[j + 1] as usize);
            let mut added = false;
            for p in s..e {
                let r = self.row[p] as usize;
                if !added && r > j {
                    row.push(j as u32);
                    val.push(dj);
                    added = true;
                }
                row.push(r as u32);
                val.push(if r == j {
                    added = true;
                    b * self.val[p] + dj
                } else {
                    b * self.val[p]
                });
            }
            if !added {
                row.push(j as u32);
                val.push(dj);
            }
            col_start.push(row.len() as u32);
        }
        SparseSym {
            n: self.n,
            col_start,
            row,
            val,
        }
    }

    pub fn diagonal_matrix(d: &[f64]) -> SparseSym {
        SparseSym {
            n: d.len(),
            col_start: (0..=d.len() as u32).collect(),
            row: (0..d.len() as u32).collect(),
            val: d.to_vec(),
        }
    }

    /// y = A x.
    pub fn mul_vec(&self, x: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; self.n];
        for (j, &xj) in x.iter().enumerate().take(self.n) {
            let (s, e) = (self.col_start[j] as usize, self.col_start[j + 1] as usize);
            for p in s..e {
                y[self.row[p] as usize] += self.val[p] * xj;
            }
        }
        y
    }

    /// Y = A X for a dense n×k X.
    pub fn mul_dense(&self, x: &DMatrix<f64>) -> DMatrix<f64> {
        let mut y = DMatrix::zeros(self.n, x.ncols());
        for c in 0..x.ncols() {
            let col = self.mul_vec(x.column(c).as_slice());
            y.column_mut(c).copy_from_slice(&col);
        }
        y
    }

    /// Row sums (the lumped masses of a consistent mass matrix).
    pub fn row_sums(&self) -> Vec<f64> {
        let mut s = vec![0.0; self.n];
        for (p, &r) in self.row.iter().enumerate() {
            s[r as usize] += self.val[p];
        }
        s
    }

    /// The diagonal, when the matrix is diagonal.
    pub fn as_diagonal(&self) -> Option<Vec<f64>> {
        (self.row.len() == self.n
            && (0..self.n).all(|j| self.col_start[j] as usize == j && self.row[j] as usize == j))
        .then(|| self.val.clone())
    }

    fn view(&self) -> ffi::CscView<'_> {
        ffi::CscView {
            n: self.n,
            col_start: &self.col_start,
            row: &self.row,
            val: &self.val,
        }
    }
}

/// Cotangent stiffness and mass of one mesh.
#[derive(Clone, Debug)]
pub struct Laplacian {
    pub stiffness: SparseSym,
    pub mass: SparseSym,
    pub mass_kind: MassKind,
    /// Triangles with `|u×v| ≤ 1e-12·(longest edge)²`: they contribute nothing to W.
    pub degenerate_faces: usize,
}

impl Laplacian {
    /// W and M of `mesh`, every area multiplied by `area_scale` (see the module doc).
    pub fn new(mesh: &Mesh, mass_kind: MassKind, area_scale: f64) -> Laplacian {
        let n = mesh.n_vertices();
        let mut w = Vec::with_capacity(mesh.n_faces() * 12);
        let mut m = Vec::with_capacity(mesh.n_faces() * 9);
        let mut lumped = vec![0.0; n];
        let mut degenerate_faces = 0;
        for t in &mesh.triangles {
            let p = t.map(|v| mesh.positions[v as usize]);
            let longest = (0..3)
                .map(|c| {
                    let e = sub(p[(c + 1) % 3], p[c]);
                    dot(e, e)
                })
                .fold(0.0, f64::max);
            let twice_area = norm(cross(sub(p[1], p[0]), sub(p[2], p[0])));
            if twice_area <= 1e-12 * longest {
                degenerate_faces += 1;
            } else {
                for c in 0..3 {
                    // corner c, opposite edge (i, j)
                    let (i, j) = ((c + 1) % 3, (c + 2) % 3);
                    let (u, v) = (sub(p[i], p[c]), sub(p[j], p[c]));
                    let half_cot = 0.5 * dot(u, v) / norm(cross(u, v));
                    let (a, b) = (t[i], t[j]);
                    w.extend([
                        (a, b, -half_cot),
                        (b, a, -half_cot),
                        (a, a, half_cot),
                        (b, b, half_cot),
                    ]);
                }
            }
            let area = 0.5 * twice_area * area_scale;
            match mass_kind {
                MassKind::Lumped => t.iter().for_each(|&v| lumped[v as usize] += area / 3.0),
                MassKind::Consistent => {
                    for a in 0..3 {
                        for b in 0..3 {
                            let x = if a == b { area / 6.0 } else { area / 12.0 };
                            m.push((t[a], t[b], x));
                        }
                    }
                }
            }
        }
        let mass = match mass_kind {
            MassKind::Lumped => SparseSym::diagonal_matrix(&lumped),
            MassKind::Consistent => SparseSym::from_triplets(n, m),
        };
        Laplacian {
            stiffness: SparseSym::from_triplets(n, w),
            mass,
            mass_kind,
            degenerate_faces,
        }
    }
}

/// How eigenpairs are computed (`docs/metrics.md`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EigenSettings {
    /// Eigenpairs, λ₀ = 0 included.
    pub k: usize,
    /// Shift (unit-area units): W − σM must be positive definite.
    pub sigma: f64,
    /// Lanczos basis size (default 2k + 1, at most n).
    pub ncv: Option<usize>,
    /// Relative tolerance of the Ritz values.
    pub tol: f64,
    pub max_restarts: usize,
    pub mass: MassKind,
}

impl Default for EigenSettings {
    fn default() -> Self {
        EigenSettings {
            k: 101,
            sigma: -0.01,
            ncv: None,
            tol: 1e-10,
            max_restarts: 1000,
            mass: MassKind::Lumped,
        }
    }
}

/// What the checks after a solve measured.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EigenChecks {
    /// max |ΦᵀMΦ − I|.
    pub orthonormality_error: f64,
    /// max_i ‖Wφ_i − λ_i Mφ_i‖ / (λ_max ‖Mφ_i‖).
    pub relative_residual: f64,
    pub restarts: usize,
    pub operations: usize,
    pub seconds: f64,
    pub degenerate_faces: usize,
    /// Sylvester's inertia at τ between λ_{j−1} and λ_j (j = `inertia_index`, the top
    /// clear gap of the computed spectrum) counts the eigenvalues below τ: those the solver
    /// did not return are missed.
    pub inertia_index: usize,
    pub missed_eigenvalues: usize,
}

/// Limits the checks enforce: a solve beyond them is an error, never a result.
pub const MAX_ORTHONORMALITY_ERROR: f64 = 1e-8;
pub const MAX_RELATIVE_RESIDUAL: f64 = 1e-9;

/// The k smallest eigenpairs of one mesh.
#[derive(Clone, Debug)]
pub struct Eigenbasis {
    /// Ascending, λ₀ clamped to 0.
    pub values: Vec<f64>,
    /// n×k, column j = φ_j, M-orthonormal.
    pub vectors: DMatrix<f64>,
    /// The mass matrix of the orthonormality.
    pub mass: SparseSym,
    pub checks: EigenChecks,
}

impl Eigenbasis {
    /// Solves `W φ = λ M φ` for `settings.k` eigenpairs of `lap` and checks the result.
    pub fn compute(lap: &Laplacian, settings: &EigenSettings) -> Result<Eigenbasis> {
        let t = std::time::Instant::now();
        let n = lap.stiffness.n;
        if lap.mass_kind != settings.mass {
            bail!(
                "the Laplacian's mass is {:?}, the settings ask for {:?}",
                lap.mass_kind,
                settings.mass
            );
        }
        if settings.k + 1 > n {
            bail!("{} eigenpairs asked of a mesh of {n} vertices", settings.k);
        }
        let ncv = settings
            .ncv
            .unwrap_or(2 * settings.k + 1)
            .clamp(settings.k + 1, n);
        // Ritz-value convergence at `tol` does not bound the residual, and single-vector
        // Lanczos can miss copies of exactly repeated eigenvalues (symmetric meshes): each
        // solve is checked, and a failed check solves again, tighter or with a larger basis.
        let (mut tol, mut ncv) = (settings.tol, ncv);
        let mut attempts = 0;
        let mut basis = loop {
            attempts += 1;
            let basis = solve_once(lap, settings, ncv, tol)?;
            let c = &basis.checks;
            let accurate = c.orthonormality_error <= MAX_ORTHONORMALITY_ERROR
                && c.relative_residual <= MAX_RELATIVE_RESIDUAL;
            let complete = c.missed_eigenvalues == 0;
            if (accurate && complete) || attempts == 4 {
                break basis;
            }
            if !accurate {
                tracing::debug!(
                    "residual {:.1e} at tol {tol:.0e}: solving again at {:.0e}",
                    c.relative_residual,
                    tol * 1e-3
                );
                tol *= 1e-3;
            }
            if !complete {
                let larger = (ncv * 3 / 2).min(n);
                tracing::debug!(
                    "{} eigenvalues missed (Sylvester inertia): solving again with ncv {larger}",
                    c.missed_eigenvalues
                );
                ncv = larger;
            }
        };
        let lmax = basis.values.iter().copied().fold(0.0, f64::max);
        for v in &mut basis.values {
            if v.abs() < 1e-9 * lmax {
                *v = 0.0;
            }
        }
        basis.checks.seconds = t.elapsed().as_secs_f64();
        let c = &basis.checks;
        if c.missed_eigenvalues > 0 {
            bail!(
                "the eigensolver missed {} eigenvalues below λ_{} (Sylvester inertia), even with \
                 a basis of {ncv} vectors",
                c.missed_eigenvalues,
                c.inertia_index
            );
        }
        if !(c.orthonormality_error <= MAX_ORTHONORMALITY_ERROR
            && c.relative_residual <= MAX_RELATIVE_RESIDUAL)
        {
            bail!(
                "eigenpairs fail their checks: max |ΦᵀMΦ − I| = {:.1e} (limit {MAX_ORTHONORMALITY_ERROR:.0e}), \
                 relative residual {:.1e} (limit {MAX_RELATIVE_RESIDUAL:.0e})",
                c.orthonormality_error,
                c.relative_residual
            );
        }
        Ok(basis)
    }

    pub fn n(&self) -> usize {
        self.vectors.nrows()
    }

    pub fn k(&self) -> usize {
        self.values.len()
    }

    /// M Φ.
    pub fn mass_times_vectors(&self) -> DMatrix<f64> {
        mass_times(&self.mass, self.vectors.clone())
    }
}

/// The arrays of an eigenbasis file (`taco spectrum -o FILE.npz`, and the eval cache).
const NPZ_ARRAYS: &str = "evals, evecs, mass, mass_indptr, mass_indices, mass_data, \
                          stiffness_indptr, stiffness_indices, stiffness_data";

impl Eigenbasis {
    /// The eigenvectors as an n×k array (column j = φ_j).
    pub fn vectors_array(&self) -> Array<'_> {
        Array {
            name: "evecs",
            shape: vec![self.n() as u64, self.k() as u64],
            data: Data::F64(self.vectors.as_slice()),
            fortran: true,
        }
    }

    /// The basis as `.npz` bytes: `evals` (k), `evecs` (n×k), `mass` (n: the lumped
    /// masses, or the consistent mass's row sums), M and W as scipy CSC arrays
    /// (`mass_indptr`, `mass_indices`, `mass_data`, `stiffness_*`).
    pub fn npz_bytes(&self, stiffness: &SparseSym) -> Result<Vec<u8>> {
        let mass = self.mass.row_sums();
        let (w, m) = (stiffness, &self.mass);
        npz_bytes(&[
            Array::vector("evals", Data::F64(&self.values)),
            self.vectors_array(),
            Array::vector("mass", Data::F64(&mass)),
            Array::vector("mass_indptr", Data::U32(&m.col_start)),
            Array::vector("mass_indices", Data::U32(&m.row)),
            Array::vector("mass_data", Data::F64(&m.val)),
            Array::vector("stiffness_indptr", Data::U32(&w.col_start)),
            Array::vector("stiffness_indices", Data::U32(&w.row)),
            Array::vector("stiffness_data", Data::F64(&w.val)),
        ])
    }

    /// Reads [`Eigenbasis::npz_bytes`] back (the checks are not stored: default).
    pub fn from_npz(bytes: &[u8]) -> Result<Eigenbasis> {
        let mut z = open_npz(bytes).with_context(|| format!("an eigenbasis holds {NPZ_ARRAYS}"))?;
        let values = npz_array::<f64>(&mut z, "evals")?.data;
        let v = npz_array::<f64>(&mut z, "evecs")?;
        let (n, k) = match v.shape[..] {
            [n, k] if v.fortran && k as usize == values.len() => (n as usize, k as usize),
            _ => bail!(
                "evecs: shape {:?} is not n × {} (Fortran order)",
                v.shape,
                values.len()
            ),
        };
        let mass = SparseSym {
            n,
            col_start: npz_array::<u32>(&mut z, "mass_indptr")?.data,
            row: npz_array::<u32>(&mut z, "mass_indices")?.data,
            val: npz_array::<f64>(&mut z, "mass_data")?.data,
        };
        if mass.col_start.len() != n + 1 || mass.row.len() != mass.val.len() {
            bail!("mass: inconsistent CSC arrays");
        }
        Ok(Eigenbasis {
            values,
            vectors: DMatrix::from_vec(n, k, v.data),
            mass,
            checks: EigenChecks::default(),
        })
    }
}

/// One shift-invert Lanczos solve and its checks.
fn solve_once(
    lap: &Laplacian,
    settings: &EigenSettings,
    ncv: usize,
    tol: f64,
) -> Result<Eigenbasis> {
    let n = lap.stiffness.n;
    let params = ffi::EigenParams {
        k: settings.k,
        ncv,
        sigma: settings.sigma,
        tol,
        max_restarts: settings.max_restarts,
    };
    let out = ffi::smallest_eigenpairs(lap.stiffness.view(), lap.mass.view(), &params)
        .context("eigensolver")?;
    let vectors = DMatrix::from_vec(n, settings.k, out.vectors);
    let (inertia_index, missed_eigenvalues) = missed_eigenvalues(lap, &out.values)?;
    let checks = EigenChecks {
        orthonormality_error: orthonormality_error(&vectors, &lap.mass),
        relative_residual: relative_residual(&out.values, &vectors, &lap.stiffness, &lap.mass),
        restarts: out.restarts,
        operations: out.operations,
        seconds: 0.0,
        degenerate_faces: lap.degenerate_faces,
        inertia_index,
        missed_eigenvalues,
    };
    Ok(Eigenbasis {
        values: out.values,
        vectors,
        mass: lap.mass.clone(),
        checks,
    })
}

/// (j, missed): τ is put in the highest clear gap (λ_j − λ_{j−1} > 1e-3 λ_j) of the computed
/// values; the inertia of W − τM counts the true eigenvalues below τ, of which j were
/// returned.
fn missed_eigenvalues(lap: &Laplacian, values: &[f64]) -> Result<(usize, usize)> {
    let Some(j) = (1..values.len())
        .rev()
        .find(|&j| values[j] - values[j - 1] > 1e-3 * values[j].abs())
    else {
        return Ok((0, 0));
    };
    let tau = 0.5 * (values[j - 1] + values[j]);
    let below = ffi::count_eigenvalues_below(lap.stiffness.view(), lap.mass.view(), tau)
        .context("inertia check")?;
    Ok((j, below.saturating_sub(j)))
}

/// max |ΦᵀMΦ − I|.
fn orthonormality_error(vectors: &DMatrix<f64>, mass: &SparseSym) -> f64 {
    let g = vectors.transpose() * mass_times(mass, vectors.clone()); // gemm, not k² dots
    let k = vectors.ncols();
    let mut worst = 0.0f64;
    for i in 0..k {
        for j in 0..k {
            let e = g[(i, j)] - if i == j { 1.0 } else { 0.0 };
            worst = worst.max(e.abs());
        }
    }
    worst
}

/// max_i ‖Wφ_i − λ_i Mφ_i‖ / (λ_max ‖Mφ_i‖).
fn relative_residual(values: &[f64], vectors: &DMatrix<f64>, w: &SparseSym, m: &SparseSym) -> f64 {
    let lmax = values
        .iter()
        .copied()
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let wphi = w.mul_dense(vectors);
    let mphi = mass_times(m, vectors.clone());
    (0..values.len())
        .map(|j| {
            let r = wphi.column(j) - mphi.column(j) * values[j];
            r.norm() / (lmax * mphi.column(j).norm())
        })
        .fold(0.0, f64::max)
}

/// M X, in place when M is diagonal.
fn mass_times(mass: &SparseSym, x: DMatrix<f64>) -> DMatrix<f64> {
    match mass.as_diagonal() {
        Some(d) => scale_rows(x, &d),
        None => mass.mul_dense(&x),
    }
}

/// diag(d) X, in place: row x of X times d[x].
pub fn scale_rows(mut x: DMatrix<f64>, d: &[f64]) -> DMatrix<f64> {
    for mut col in x.column_iter_mut() {
        col.iter_mut().zip(d).for_each(|(v, m)| *v *= m);
    }
    x
}

/// The four relative differences of spectral offsets (`spectral.md` §4) between an
/// original's eigenvalues `orig` and its remesh's `remesh` (same units, same k).
/// `f_i = λ_i − λ_{i−1}`, i = 1…k−1. The ratios of D1 and D4 leave out the offsets of
/// numerically repeated eigenvalues of the original (f_i ≤ 1e-6 × mean f: a symmetric mesh's
/// exact multiplicities, where a relative change is undefined); TOSCA has none.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct OffsetDifferences {
    /// mean_i |f̂_i − f_i| / f_i (the paper's Fig. 5).
    pub d1: f64,
    /// The robust variant of D1: mean_i |f̂_i − f_i| / max(f_i, f̄/10) over all offsets
    /// (f̄ = the mean offset), so that near-repeated eigenvalues (tiny f_i) weigh at most
    /// as much as an offset of a tenth of the mean; equal to D1 when no offset is smaller.
    pub d1_floored: f64,
    /// Offsets left out of D1 and D4 (repeated eigenvalues).
    pub repeated: usize,
    /// ‖f̂ − f‖₂ / ‖f‖₂.
    pub d2: f64,
    /// ‖f̂ − f‖₁ / ‖f‖₁.
    pub d3: f64,
    /// mean_i |f̂_i − f_i| / ((f_i + f̂_i)/2).
    pub d4: f64,
}

/// The smallest denominator of [`OffsetDifferences::d1_floored`], in mean offsets.
pub const D1_FLOOR: f64 = 0.1;

pub fn offset_differences(orig: &[f64], remesh: &[f64]) -> OffsetDifferences {
    let k = orig.len().min(remesh.len());
    let f: Vec<f64> = (1..k).map(|i| orig[i] - orig[i - 1]).collect();
    let g: Vec<f64> = (1..k).map(|i| remesh[i] - remesh[i - 1]).collect();
    let diff: Vec<f64> = f.iter().zip(&g).map(|(a, b)| (b - a).abs()).collect();
    let l2 = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let mean_offset = f.iter().sum::<f64>() / f.len().max(1) as f64;
    let floor = 1e-6 * mean_offset;
    let kept: Vec<usize> = (0..f.len()).filter(|&i| f[i] > floor).collect();
    let m = kept.len().max(1) as f64;
    OffsetDifferences {
        d1: kept.iter().map(|&i| diff[i] / f[i]).sum::<f64>() / m,
        d1_floored: (0..f.len())
            .map(|i| diff[i] / f[i].max(D1_FLOOR * mean_offset))
            .sum::<f64>()
            / f.len().max(1) as f64,
        repeated: f.len() - kept.len(),
        d2: l2(&diff) / l2(&f),
        d3: diff.iter().sum::<f64>() / f.iter().map(|x| x.abs()).sum::<f64>(),
        d4: kept
            .iter()
            .map(|&i| diff[i] / ((f[i] + g[i]) / 2.0))
            .sum::<f64>()
            / m,
    }
}

/// The functional map of a point map: `map[x]` is, for vertex x of `to` (M₂), a vertex of
/// `from` (M₁); `C = Φ₂ᵀ M₂ Φ₁[map, :]` (k×k, first k eigenfunctions of each, φ₀
/// included) takes coefficients on M₁ to coefficients on M₂ (pyFM's `p2p_to_FM`).
pub fn functional_map(from: &Eigenbasis, to: &Eigenbasis, map: &[u32], k: usize) -> DMatrix<f64> {
    assert_eq!(
        map.len(),
        to.n(),
        "one image per vertex of the target basis"
    );
    let pulled = DMatrix::from_fn(to.n(), k, |x, j| from.vectors[(map[x] as usize, j)]);
    let weighted = mass_times(&to.mass, pulled);
    to.vectors.columns(0, k).transpose() * weighted
}

/// Lescoat et al.'s measures of a functional map `c` (k×k, from M₁ to M₂) with the
/// eigenvalues of M₁ (`from`) and M₂ (`to`), Frobenius norm: Laplacian commutativity
/// ‖CΛ₁ − Λ₂C‖/‖C‖ and orthogonality ‖CᵀC − I‖/√k.
pub fn fmap_quality(c: &DMatrix<f64>, from: &[f64], to: &[f64]) -> (f64, f64) {
    let k = c.nrows();
    let comm = DMatrix::from_fn(k, k, |i, j| c[(i, j)] * from[j] - to[i] * c[(i, j)]);
    let orth = c.tr_mul(c) - DMatrix::identity(k, k);
    (comm.norm() / c.norm(), orth.norm() / (k as f64).sqrt())
}

pub fn spectra_version() -> String {
    ffi::spectra_version()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn triplets_sum_duplicates_in_the_given_order() {
        // 1e16 + 1 + 1 rounds to 1e16 when summed left to right; 1 + 1 + 1e16 does not.
        let m = SparseSym::from_triplets(
            2,
            vec![
                (1, 0, 1e16),
                (0, 1, 5.0),
                (1, 0, 1.0),
                (0, 0, 1.0),
                (1, 0, 1.0),
            ],
        );
        assert_eq!(m.col_start, [0, 2, 3]);
        assert_eq!(m.row, [0, 1, 0]);
        assert_eq!(m.val, [1.0, 1e16, 5.0]);
        let m = SparseSym::from_triplets(1, vec![(0, 0, 1.0), (0, 0, 1.0), (0, 0, 1e16)]);
        assert_eq!(m.val, [1e16 + 2.0]);
    }

    #[test]
    fn scaled_plus_diagonal_matches_the_triplets_and_inserts_a_missing_diagonal() {
        // Column 1 has no diagonal entry; column 2 has only one above it.
        let entries = vec![
            (0, 0, 2.0),
            (1, 0, -0.3),
            (0, 1, -0.3),
            (2, 1, 0.7),
            (1, 2, 0.7),
        ];
        let a = SparseSym::from_triplets(3, entries.clone());
        let (b, d) = (0.1, [1e-3, 2e-3, 3e-3]);
        let mut composed: Vec<(u32, u32, f64)> =
            entries.iter().map(|&(r, c, v)| (r, c, b * v)).collect();
        composed.extend((0..3u32).map(|j| (j, j, d[j as usize])));
        assert_eq!(
            a.scaled_plus_diagonal(b, &d),
            SparseSym::from_triplets(3, composed)
        );
    }

    #[test]
    fn laplacian_rows_sum_to_zero_and_mass_is_the_area() {
        let m = crate::synth::torus(24, 12, 2.0, 0.6);
        for kind in [MassKind::Lumped, MassKind::Consistent] {
            let lap = Laplacian::new(&m, kind, 1.0);
            let ones = vec![1.0; m.n_vertices()];
            let w1 = lap.stiffness.mul_vec(&ones);
            assert!(w1.iter().all(|x| x.abs() < 1e-12), "{kind:?}");
            let total: f64 = lap.mass.mul_vec(&ones).iter().sum();
            assert!((total - m.area()).abs() < 1e-9 * m.area(), "{kind:?}");
            assert_eq!(lap.degenerate_faces, 0);
        }
        // A flat right triangle: cot 90° = 0, cot 45° = 1.
        let t = Mesh::new(
            vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            vec![[0, 1, 2]],
        );
        let lap = Laplacian::new(&t, MassKind::Lumped, 2.0);
        let dense = |i: usize, j: usize| {
            let s = &lap.stiffness;
            (s.col_start[j]..s.col_start[j + 1])
                .find(|&p| s.row[p as usize] as usize == i)
                .map_or(0.0, |p| s.val[p as usize])
        };
        assert!(
            (dense(1, 2) + 0.0).abs() < 1e-15,
            "edge opposite the right angle"
        );
        assert!((dense(0, 1) + 0.5).abs() < 1e-15 && (dense(0, 2) + 0.5).abs() < 1e-15);
        assert!((dense(0, 0) - 1.0).abs() < 1e-15);
        assert_eq!(lap.mass.as_diagonal().unwrap(), vec![1.0 / 3.0; 3]);
    }

    #[test]
    fn offsets_of_equal_spectra_are_zero_and_scale_free() {
        let a = [0.0, 1.0, 3.0, 6.0];
        let d = offset_differences(&a, &a);
        assert_eq!((d.d1, d.d2, d.d3, d.d4), (0.0, 0.0, 0.0, 0.0));
        assert_eq!(d.repeated, 0);
        // A repeated eigenvalue (offset 0) is left out of D1's ratios, not divided by.
        let r = offset_differences(&[0.0, 1.0, 1.0, 3.0], &[0.0, 1.0, 1.01, 3.0]);
        assert_eq!(r.repeated, 1);
        assert!(
            r.d1.is_finite() && (r.d1 - 0.01 / 2.0 / 2.0).abs() < 1e-12,
            "{r:?}"
        );
        let b = [0.0, 1.1, 3.0, 6.0];
        let d = offset_differences(&a, &b);
        // f = (1, 2, 3), f̂ = (1.1, 1.9, 3): |Δ| = (0.1, 0.1, 0).
        assert!((d.d1 - (0.1 + 0.05) / 3.0).abs() < 1e-12);
        assert!((d.d3 - 0.2 / 6.0).abs() < 1e-12);
        assert!((d.d2 - (0.02f64).sqrt() / 14f64.sqrt()).abs() < 1e-12);
        // No offset below a tenth of the mean (2): the floored D1 is D1.
        assert!((d.d1_floored - d.d1).abs() < 1e-15);
        // A near-repeated pair: f = (1, 0.001, 2), mean 3.001/3; f̂ moves the small offset by
        // 0.01 (and the last by −0.01). D1 ≈ 3.34; floored, 0.01 is divided by a tenth of
        // the mean offset instead of 0.001.
        let (o, r) = ([0.0, 1.0, 1.001, 3.001], [0.0, 1.0, 1.011, 3.001]);
        let d = offset_differences(&o, &r);
        assert!(
            (d.d1 - (0.01 / 0.001 + 0.01 / 2.0) / 3.0).abs() < 1e-9,
            "{d:?}"
        );
        let expected = (0.01 / (0.1 * 3.001 / 3.0) + 0.01 / 2.0) / 3.0;
        assert!((d.d1_floored - expected).abs() < 1e-9, "{d:?}");
    }
}
