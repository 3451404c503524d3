//! `taco eval` on the full TOSCA build: its wall time, and `hausdorff_rel_diag` against
//! MeshLab's own Hausdorff filter (pymeshlab, all vertices sampled, both directions) run
//! on taco's output in the same benchmark.
//!
//! `cargo bench --bench eval_vs_meshlab` (needs `pip install pymeshlab`).

mod common;

use std::process::Command;

const MESHLAB_HAUSDORFF: &str = r#"
import csv, gzip, os, sys, tempfile
import pymeshlab as ml
src, out = sys.argv[1], sys.argv[2]
rows = list(csv.DictReader(open(os.path.join(out, 'report', 'quality.csv'))))
worst, worst_name = 0.0, ''
for r in rows:
    name = r['name']
    tmp = tempfile.NamedTemporaryFile(suffix='.off', delete=False)
    tmp.write(gzip.open(os.path.join(src, name + '.off.gz')).read()); tmp.close()
    ms = ml.MeshSet()
    ms.load_new_mesh(tmp.name); os.unlink(tmp.name)
    ms.load_new_mesh(os.path.join(out, 'shapes', name + '.off'))
    diag = ms.mesh(0).bounding_box().diagonal()
    h = 0.0
    for a, b in ((0, 1), (1, 0)):
        res = ms.get_hausdorff_distance(sampledmesh=a, targetmesh=b, samplevert=True, sampleface=False,
                                        samplenum=ms.mesh(a).vertex_number(), maxdist=ml.PercentageValue(50))
        h = max(h, res['max'])
    rel = abs(float(r['hausdorff_rel_diag']) / (h / diag) - 1)
    if rel > worst:
        worst, worst_name = rel, name
print(f"hausdorff_rel_diag vs MeshLab's Hausdorff filter on {len(rows)} shapes: max relative difference {worst:.3e} ({worst_name})")
"#;

fn main() {
    let tosca = common::tosca_dir();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("build");
    let b = common::run(
        Command::new(common::taco_bin())
            .args(["-q", "build"])
            .arg(&tosca)
            .arg("-o")
            .arg(&out)
            .args(["--pairs", "none"]),
    );
    assert!(b.success, "taco build failed");
    let e = common::run(
        Command::new(common::taco_bin())
            .args(["-q", "eval"])
            .arg(&out),
    );
    assert!(e.success, "taco eval failed");
    let rows = std::fs::read_to_string(out.join("report/quality.csv"))
        .unwrap()
        .lines()
        .count()
        - 1;
    println!(
        "taco eval: {rows} shapes in {:.1} s wall, peak {:.0} MB",
        e.seconds, e.max_rss_mb
    );
    if !common::anchor_available() {
        println!("MeshLab comparison skipped: pymeshlab not importable");
        return;
    }
    let r = Command::new("python3")
        .args(["-c", MESHLAB_HAUSDORFF])
        .arg(&tosca)
        .arg(&out)
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    print!("{}", String::from_utf8_lossy(&r.stdout));
}
