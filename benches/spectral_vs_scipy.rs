//! The spectral machinery against scipy, measured in this run:
//! 1. the eigensolve on michael0 (52 565 vertices, 101 pairs, unit area): taco (Spectra on
//!    one LDLᵀ, single thread) vs scipy `eigsh(W, k=101, M=M, sigma=-0.01)` single-threaded
//!    (`OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1`), best of 2 each, and their eigenvalues;
//! 2. W and M of `taco spectrum -o` against libigl's `cotmatrix` and barycentric
//!    `massmatrix` on wolf0 and michael0 (when `igl` imports);
//! 3. the whole spectral part of `taco eval` on full TOSCA (152 eigenbases, 828 ordered
//!    pairs): wall time and peak memory, then every eigenvalue, D1–D4 and functional-map
//!    measure against `../shared/reference/spectral/`.
//!
//! `cargo bench --bench spectral_vs_scipy` (needs `pip install scipy`, optionally `libigl`).

mod common;

use std::process::Command;

use taco::io::read_mesh;
use taco::spectral::{EigenSettings, Eigenbasis, Laplacian, MassKind};

const SCIPY_EIGSH: &str = r#"
import gzip, sys, time, numpy as np, scipy.sparse as sp
from scipy.sparse.linalg import eigsh
rows = [l.split() for l in gzip.open(sys.argv[1], 'rt') if l.strip() and not l.startswith('#')]
nv, nf = int(rows[1][0]), int(rows[1][1])
V = np.array(rows[2:2 + nv], float); F = np.array([r[1:4] for r in rows[2 + nv:2 + nv + nf]], int)
n = len(V); I, J, X = [], [], []
for c in range(3):
    i, j, l = F[:, (c + 1) % 3], F[:, (c + 2) % 3], F[:, c]
    u, v = V[i] - V[l], V[j] - V[l]
    w = 0.5 * np.sum(u * v, 1) / np.linalg.norm(np.cross(u, v), axis=1)
    I += [i, j, i, j]; J += [j, i, i, j]; X += [-w, -w, w, w]
W = sp.csc_matrix((np.concatenate(X), (np.concatenate(I), np.concatenate(J))), shape=(n, n))
area = 0.5 * np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1)
m = np.zeros(n)
for c in range(3): np.add.at(m, F[:, c], area / 3 / area.sum())
M = sp.diags(m).tocsc()
best = 1e9
for _ in range(2):
    t = time.perf_counter()
    ev, _ = eigsh(W, k=101, M=M, sigma=-0.01, which='LM', tol=0, v0=np.random.default_rng(0).standard_normal(n))
    best = min(best, time.perf_counter() - t)
print(best); print(' '.join(repr(float(x)) for x in np.sort(ev)))
"#;

const IGL_CHECK: &str = r#"
import gzip, sys, numpy as np, scipy.sparse as sp, igl
rows = [l.split() for l in gzip.open(sys.argv[1], 'rt') if l.strip() and not l.startswith('#')]
nv, nf = int(rows[1][0]), int(rows[1][1])
V = np.array(rows[2:2 + nv], float); F = np.array([r[1:4] for r in rows[2 + nv:2 + nv + nf]], np.int64)
d = np.load(sys.argv[2])
W = sp.csc_matrix((d['stiffness_data'], d['stiffness_indices'], d['stiffness_indptr']))
M = sp.csc_matrix((d['mass_data'], d['mass_indices'], d['mass_indptr']))
L = -igl.cotmatrix(V, F); Mi = igl.massmatrix(V, F, igl.MASSMATRIX_TYPE_BARYCENTRIC); Mi = Mi / Mi.diagonal().sum()
print(f"{abs(W - L).max() / abs(L).max():.2e} {abs(M - Mi).max() / abs(Mi).max():.2e}")
"#;

const REFERENCE_CHECK: &str = r#"
import csv, json, os, sys
out, ref = sys.argv[1], sys.argv[2]
ev = {(r['name'], r['mesh']): [float(r[f'l{i}']) for i in range(101)] for r in csv.DictReader(open(os.path.join(ref, 'eigenvalues_lumped.csv')))}
worst, n = 0.0, 0
for f in sorted(os.listdir(os.path.join(out, 'cache', 'eigen'))):
    if not f.endswith('.json'): continue
    name, kind = f[:-5].rsplit('.', 1)
    ours = json.load(open(os.path.join(out, 'cache', 'eigen', f)))['value']['values']
    theirs = ev[(name, 'orig' if kind == 'orig' else 'remesh')]
    worst = max(worst, max(abs(a / b - 1) for a, b in zip(ours[1:], theirs[1:]))); n += 1
print(f"eigenvalues: {n} meshes, max relative difference of l1..l100 to scipy {worst:.2e}")
def offsets(a, b):
    f = [a[i] - a[i - 1] for i in range(1, 101)]; g = [b[i] - b[i - 1] for i in range(1, 101)]
    return sum(abs(y - x) / x for x, y in zip(f, g)) / 100
q = list(csv.DictReader(open(os.path.join(out, 'report', 'quality.csv'))))
by = {}
for r in q:
    by.setdefault(r['class'], []).append((float(r['offsets_d1']), offsets(ev[(r['name'], 'orig')], ev[(r['name'], 'remesh')])))
w = max(abs(o / s - 1) for v in by.values() for o, s in v)
print(f"D1 per shape vs D1 of scipy's eigenvalues: max relative difference {w:.2e}")
for c, v in sorted(by.items()):
    ours = sum(o for o, _ in v) / len(v); theirs = sum(s for _, s in v) / len(v)
    print(f"  {c:<9} D1 {ours:.6f} (scipy's eigenvalues {theirs:.6f}, relative {abs(ours / theirs - 1):.1e})")
fr = {(r['M1'], r['M2'], r['gt'], r['k']): r for r in csv.DictReader(open(os.path.join(ref, 'fmap_pairs.csv')))}
rows = list(csv.DictReader(open(os.path.join(out, 'report', 'fmaps.csv'))))
bad = sum(float('%.6g' % float(r[a])) != float(fr[(r['m1'], r['m2'], r['dataset'], r['k'])][b]) for r in rows for a, b in (('comm', 'comm_F'), ('orth', 'orth_F')))
rel = max(abs(float(r[a]) / float(fr[(r['m1'], r['m2'], r['dataset'], r['k'])][b]) - 1) for r in rows for a, b in (('comm', 'comm_F'), ('orth', 'orth_F')))
checks = [json.load(open(os.path.join(out, 'cache', 'eigen', f)))['value']['checks'] for f in os.listdir(os.path.join(out, 'cache', 'eigen')) if f.endswith('.json')]
print(f"solver checks over {len(checks)} eigenbases: max |PhiT M Phi - I| {max(c['orthonormality_error'] for c in checks):.1e}, max relative residual {max(c['relative_residual'] for c in checks):.1e}, missed eigenvalues {sum(c['missed_eigenvalues'] for c in checks)}, degenerate faces {sum(c['degenerate_faces'] for c in checks)}, solve time {sum(c['seconds'] for c in checks):.0f} s in all")
print(f"fmaps: {len(rows)} rows ({len(rows) // 6} ordered pairs); values differing from the reference's 6 significant digits: {bad}; max relative difference {rel:.1e} (the reference's rounding: up to 5e-6)")
"#;

fn python(script: &str, args: &[&std::path::Path]) -> Option<String> {
    let out = Command::new("python3")
        .arg("-c")
        .arg(script)
        .args(args)
        .env("OMP_NUM_THREADS", "1")
        .env("OPENBLAS_NUM_THREADS", "1")
        .output()
        .ok()?;
    if !out.status.success() {
        eprintln!("python: {}", String::from_utf8_lossy(&out.stderr));
        return None;
    }
    Some(String::from_utf8_lossy(&out.stdout).into_owned())
}

fn main() {
    let tosca = common::tosca_dir();
    let michael = tosca.join("michael0.off.gz");

    // 1. One eigensolve, same run.
    let mesh = read_mesh(&michael).unwrap();
    let lap = Laplacian::new(&mesh, MassKind::Lumped, 1.0 / mesh.area());
    let mut best = f64::INFINITY;
    let mut basis = None;
    for _ in 0..2 {
        let t = std::time::Instant::now();
        let b = Eigenbasis::compute(&lap, &EigenSettings::default()).unwrap();
        best = best.min(t.elapsed().as_secs_f64());
        basis = Some(b);
    }
    let basis = basis.unwrap();
    match python(SCIPY_EIGSH, &[&michael]) {
        Some(s) => {
            let mut lines = s.lines();
            let scipy: f64 = lines.next().unwrap().parse().unwrap();
            let values: Vec<f64> = lines
                .next()
                .unwrap()
                .split(' ')
                .map(|x| x.parse().unwrap())
                .collect();
            let diff = (1..101)
                .map(|i| (basis.values[i] / values[i] - 1.0).abs())
                .fold(0.0, f64::max);
            println!(
                "michael0 eigensolve (101 pairs, one thread, best of 2): taco {best:.2} s, scipy eigsh {scipy:.2} s, ratio {:.3} (target <= 0.5, moonshot 0.25); eigenvalues differ by {diff:.1e} relative; taco's checks: max |PhiT M Phi - I| {:.1e}, residual {:.1e}, {} restarts",
                best / scipy,
                basis.checks.orthonormality_error,
                basis.checks.relative_residual,
                basis.checks.restarts
            );
        }
        None => {
            println!("michael0 eigensolve: taco {best:.2} s (scipy unavailable: pip install scipy)")
        }
    }

    // 2. W and M against libigl.
    let dir = tempfile::tempdir().unwrap();
    for name in ["wolf0", "michael0"] {
        let mesh = tosca.join(format!("{name}.off.gz"));
        let npz = dir.path().join(format!("{name}.npz"));
        let ok = Command::new(common::taco_bin())
            .args(["-q", "spectrum", "-k", "10"])
            .arg(&mesh)
            .arg("-o")
            .arg(&npz)
            .output()
            .unwrap()
            .status
            .success();
        assert!(ok, "taco spectrum {name}");
        match python(IGL_CHECK, &[&mesh, &npz]) {
            Some(s) => {
                let v: Vec<&str> = s.split_whitespace().collect();
                println!(
                    "{name}: W vs libigl cotmatrix {} relative (max abs difference / max abs entry), M vs barycentric massmatrix {}",
                    v[0], v[1]
                );
            }
            None => println!("{name}: libigl unavailable (pip install libigl)"),
        }
    }

    // 3. The spectral part of `taco eval` on full TOSCA.
    let out = dir.path().join("tosca");
    let b = common::run(
        Command::new(common::taco_bin())
            .args(["-q", "build"])
            .arg(&tosca)
            .arg("-o")
            .arg(&out),
    );
    assert!(b.success);
    let e = common::run(
        Command::new(common::taco_bin())
            .args(["-q", "eval", "--metrics", "spectral,fmaps"])
            .arg(&out),
    );
    assert!(e.success, "taco eval failed");
    println!(
        "taco eval --metrics spectral,fmaps on full TOSCA (152 eigenbases, 828 ordered pairs, all {} cores): {:.0} s wall, peak {:.0} MB",
        std::thread::available_parallelism().map_or(1, |n| n.get()),
        e.seconds,
        e.max_rss_mb
    );
    let again = common::run(
        Command::new(common::taco_bin())
            .args(["-q", "eval", "--metrics", "spectral,fmaps"])
            .arg(&out),
    );
    println!("rerun from the cache: {:.1} s", again.seconds);
    let reference = common::shared().join("reference/spectral");
    if let Some(s) = python(REFERENCE_CHECK, &[&out, &reference]) {
        print!("{s}");
    }
}
