//! `taco match` against pyFM, measured in this run, on wolf and centaur pairs of both
//! datasets: per-pair time of FMaps (descriptors, operators, L-BFGS, conversion) and of
//! ZoomOut (the refinement from the FMaps map), one thread each, with the same landmarks
//! and settings (docs/matching.md, `fmaps` and `zoomout`), eigenpairs excluded from both.
//! The agreement of the maps with pyFM's is a test (tests/matching.rs), not this bench.
//!
//! `cargo bench --bench matching_vs_pyfm` (needs `pip install scipy scikit-learn` and a
//! pyFM checkout: `PYFM=/path/to/pyFM-checkout`, the folder that holds `pyFM/`).

mod common;

use std::path::Path;
use std::process::Command;

const PYFM: &str = r#"
import gzip, json, sys, time, numpy as np
from pyFM.mesh import TriMesh
from pyFM.functional import FunctionalMapping
from pyFM.refine.zoomout import mesh_zoomout_refine_p2p
def off(p):
    f = gzip.open(p, 'rt') if p.endswith('.gz') else open(p)
    rows = [l.split() for l in f if l.strip() and not l.startswith('#')]
    nv, nf = int(rows[1][0]), int(rows[1][1])
    return np.array(rows[2:2 + nv], float), np.array([r[1:4] for r in rows[2 + nv:2 + nv + nf]], np.int64)
for job in json.load(open(sys.argv[1])):
    a, b = off(job['a']), off(job['b'])
    m1 = TriMesh(*b, area_normalize=True, center=True)  # pyFM's mesh1 = the target
    m2 = TriMesh(*a, area_normalize=True, center=True)
    m1.process(k=120); m2.process(k=120)
    lm = np.stack([job['lm_b'], job['lm_a']], 1)
    t = time.perf_counter()
    fm = FunctionalMapping(m1, m2)
    fm.preprocess(n_ev=(50, 50), n_descr=100, descr_type='WKS', landmarks=lm, subsample_step=5, k_process=120)
    fm.fit(w_descr=1e-1, w_lap=1e-3, w_dcomm=1, w_orient=0)
    p2p = fm.get_p2p(n_jobs=1)
    t_fm = time.perf_counter() - t
    t = time.perf_counter()
    mesh_zoomout_refine_p2p(p2p, m1, m2, k_init=20, nit=16, step=5, return_p2p=True, n_jobs=1)
    t_zo = time.perf_counter() - t
    print(job['name'], t_fm, t_zo, flush=True)
"#;

fn record(out: &Path, method: &str, name: &str) -> serde_json::Value {
    let p = out.join(format!("matches/{method}/{name}.json"));
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&p).unwrap()).unwrap();
    v["value"].clone()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let tosca = common::tosca_dir();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let taco = env!("CARGO_BIN_EXE_taco");
    let only = "^(wolf[0-2]|centaur[0-2])$";
    let ok = |c: &mut Command| assert!(c.status().unwrap().success(), "{c:?}");
    ok(Command::new(taco)
        .args(["-q", "build"])
        .arg(&tosca)
        .arg("-o")
        .arg(&out)
        .args(["--only", only]));
    // Eigenbases first (excluded from the per-pair times, as in pyFM's reference).
    ok(Command::new(taco)
        .args(["-q", "eval"])
        .arg(&out)
        .args(["--metrics", "spectral"]));
    let t = std::time::Instant::now();
    ok(Command::new(taco)
        .args(["-q", "match"])
        .arg(&out)
        .args(["--method", "zoomout", "--jobs", "1", "--only", only]));
    let wall = t.elapsed().as_secs_f64();
    let mut jobs = Vec::new();
    for dataset in ["tosca", "taco"] {
        for (a, b) in [
            ("wolf0", "wolf1"),
            ("wolf0", "wolf2"),
            ("wolf1", "wolf2"),
            ("centaur0", "centaur1"),
            ("centaur0", "centaur2"),
            ("centaur1", "centaur2"),
        ] {
            let name = format!("{dataset}/{a}/{b}");
            let r = record(&out, "fmaps", &name);
            let mesh = |s: &str| {
                if dataset == "tosca" {
                    tosca.join(format!("{s}.off.gz"))
                } else {
                    out.join(format!("shapes/{s}.off"))
                }
            };
            jobs.push(serde_json::json!({
                "name": name, "a": mesh(a), "b": mesh(b),
                "lm_a": r["landmarks"]["source"], "lm_b": r["landmarks"]["target"],
            }));
        }
    }
    let jobs_file = dir.path().join("jobs.json");
    std::fs::write(&jobs_file, serde_json::to_vec(&jobs).unwrap()).unwrap();
    let pyfm = std::env::var("PYFM").unwrap_or_else(|_| "/tmp/pyfm".into());
    let py = Command::new("python3")
        .arg("-c")
        .arg(PYFM)
        .arg(&jobs_file)
        .env("PYTHONPATH", &pyfm)
        .env("OMP_NUM_THREADS", "1")
        .env("OPENBLAS_NUM_THREADS", "1")
        .output()
        .unwrap();
    if !py.status.success() {
        println!(
            "pyFM unavailable (PYFM={pyfm}): {}",
            String::from_utf8_lossy(&py.stderr)
                .lines()
                .last()
                .unwrap_or("")
        );
    }
    let text = String::from_utf8_lossy(&py.stdout);
    println!(
        "{:<26} {:>9} {:>9} {:>7} {:>9} {:>9} {:>7}",
        "pair", "FMaps s", "pyFM s", "ratio", "ZoomOut s", "pyFM s", "ratio"
    );
    let (mut rf, mut rz) = (Vec::new(), Vec::new());
    for line in text.lines() {
        let v: Vec<&str> = line.split_whitespace().collect();
        let [name, fm, zo] = v[..] else { continue };
        let (fm, zo): (f64, f64) = (fm.parse().unwrap(), zo.parse().unwrap());
        let tf = record(&out, "fmaps", name)["seconds"].as_f64().unwrap();
        let tz = record(&out, "zoomout", name)["seconds"].as_f64().unwrap();
        println!(
            "{name:<26} {tf:>9.2} {fm:>9.2} {:>7.3} {tz:>9.2} {zo:>9.2} {:>7.3}",
            tf / fm,
            tz / zo
        );
        rf.push(tf / fm);
        rz.push(tz / zo);
    }
    if !rf.is_empty() {
        println!(
            "median per-pair time ratio taco/pyFM: FMaps {:.3}, ZoomOut {:.3} (issue 25 target <= 0.15); taco's whole match run ({} pair runs, one thread, FMaps + ZoomOut): {wall:.1} s",
            median(rf),
            median(rz),
            jobs.len()
        );
    }
}
