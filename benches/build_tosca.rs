//! The full TOSCA build (76 shapes, every ordered same-class pair) against the MeshLab
//! anchor (`../shared/anchors/meshlab_taco.py`), both measured in this run, then an
//! independent recomputation of taco's maps and pairs with scipy's exact kd-tree.
//!
//! `cargo bench --bench build_tosca` (needs `pip install pymeshlab scipy` for the anchor).

mod common;

use std::process::Command;

/// Recomputes maps from the written meshes with scipy and composes the pairs; prints the
/// disagreements that are not ties.
const CHECK: &str = r#"
import gzip, json, os, sys
import numpy as np
from scipy.spatial import cKDTree
src, out = sys.argv[1], sys.argv[2]
def load(p):
    op = gzip.open if p.endswith('.gz') else open
    with op(p, 'rt') as f:
        rows = [l.split('#')[0].split() for l in f]
    rows = [r for r in rows if r]
    nv, nf = int(rows[1][0]), int(rows[1][1])
    return np.array(rows[2:2 + nv], dtype=float)
m = json.load(open(os.path.join(out, 'manifest.json')))
maps, bad, total = {}, 0, 0
for s in m['shapes']:
    V = load(os.path.join(src, s['input'])); W = load(os.path.join(out, 'shapes', s['name'] + '.off'))
    to = np.loadtxt(os.path.join(out, 'maps', s['name'] + '.to_orig.txt'), dtype=np.int64)
    fr = np.loadtxt(os.path.join(out, 'maps', s['name'] + '.from_orig.txt'), dtype=np.int64)
    for q, data, got in ((W, V, to), (V, W, fr)):
        d, i = cKDTree(data).query(q)
        mine = np.sum((data[got] - q) ** 2, axis=1)
        bad += int(np.sum((i != got) & (mine != d ** 2) & (np.abs(mine - d ** 2) > 1e-12 * (1 + d ** 2))))
        total += len(q)
    maps[s['name']] = (to, fr)
pair_bad = 0
for rel in m['pairs']:
    a, b = rel[len('pairs/'):-len('.txt')].split('/')
    pi = np.loadtxt(os.path.join(out, rel), dtype=np.int64)
    pair_bad += int(np.sum(pi != maps[b][1][maps[a][0]]))
print(f"independent check: {bad} of {total} map entries disagree beyond ties; {pair_bad} pair entries differ from the composition over {len(m['pairs'])} pair files")
"#;

fn main() {
    let tosca = common::tosca_dir();
    let out = tempfile::tempdir().unwrap();
    let taco_out = out.path().join("taco");
    let taco = common::run(
        Command::new(common::taco_bin())
            .args(["-q", "build"])
            .arg(&tosca)
            .arg("-o")
            .arg(&taco_out),
    );
    assert!(taco.success, "taco build failed");
    let m = taco::manifest::Manifest::read(&taco_out).unwrap();
    let pairs: usize = m.classes.iter().map(|c| c.pairs).sum();
    println!(
        "taco build: {} shapes, {pairs} pair maps, {} failures, {:.1} s wall, peak {:.0} MB (jobs = all {} cores)",
        m.shapes.len(),
        m.failures.len(),
        taco.seconds,
        taco.max_rss_mb,
        std::thread::available_parallelism().map_or(1, |n| n.get())
    );
    for c in &m.classes {
        let r = c.shared_edge_ratio.as_ref().unwrap();
        println!(
            "  {:<9} shared-edge ratio {:.3} [{:.3}, {:.3}]",
            c.name, r.mean, r.min, r.max
        );
    }
    if !common::anchor_available() {
        println!("anchor skipped: pymeshlab/scipy not importable (pip install pymeshlab scipy)");
        return;
    }
    let check = Command::new("python3")
        .args(["-c", CHECK])
        .arg(&tosca)
        .arg(&taco_out)
        .output()
        .unwrap();
    print!("{}", String::from_utf8_lossy(&check.stdout));
    let anchor = common::run(
        Command::new("python3")
            .arg(common::anchor())
            .arg(&tosca)
            .arg(out.path().join("meshlab")),
    );
    assert!(anchor.success, "the anchor failed");
    println!(
        "meshlab anchor: {:.1} s wall, peak {:.0} MB",
        anchor.seconds, anchor.max_rss_mb
    );
    println!(
        "ratio taco/meshlab: wall {:.3}, peak memory {:.3}",
        taco.seconds / anchor.seconds,
        taco.max_rss_mb / anchor.max_rss_mb
    );
}
