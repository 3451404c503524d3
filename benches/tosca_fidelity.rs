//! All 76 TOSCA shapes against MeshLab's own numbers (`tosca_meshlab.csv`): vertex/face
//! counts after LS3 and QECD, and the Hausdorff distance to the original (both directions,
//! all vertices, exact point–triangle, over the original's bbox diagonal). Then the
//! `strong` preset: shared-edge ratio per class and Hausdorff against the paper preset's.
//!
//! `cargo bench --bench tosca_fidelity`

mod common;

use std::collections::BTreeMap;

use rayon::prelude::*;
use taco::build::{build, BuildOptions};
use taco::eval::shape_quality;
use taco::io::read_mesh;
use taco::manifest::Manifest;
use taco::remesh::{Preset, RemeshParams};

fn run(preset: Preset, out: &std::path::Path) -> (Manifest, BTreeMap<String, f64>) {
    let tosca = common::tosca_dir();
    let opts = BuildOptions {
        params: RemeshParams::preset(preset),
        track: Default::default(),
        jobs: std::thread::available_parallelism().map_or(1, |n| n.get()),
        only: None,
        class_regex: None,
        pairs: false,
        vts: None,
        shard: None,
    };
    let t = std::time::Instant::now();
    let m = build(&tosca, out, &opts, &taco::progress::Silent)
        .unwrap()
        .manifest;
    println!(
        "{preset:?}: built {} shapes in {:.1} s",
        m.shapes.len(),
        t.elapsed().as_secs_f64()
    );
    let h = m
        .shapes
        .par_iter()
        .map(|s| {
            let orig = read_mesh(&tosca.join(&s.input)).unwrap();
            let rem = read_mesh(&out.join(format!("shapes/{}.off", s.name))).unwrap();
            (
                s.name.clone(),
                shape_quality(&orig, &rem, s).unwrap().hausdorff_rel_diag,
            )
        })
        .collect();
    (m, h)
}

fn main() {
    let csv = std::fs::read_to_string(
        common::shared().join("reference/meshlab-2025.7/tosca_meshlab.csv"),
    )
    .unwrap();
    let mut lines = csv.lines();
    let cols: Vec<&str> = lines.next().unwrap().split(',').collect();
    let reference: BTreeMap<String, BTreeMap<&str, String>> = lines
        .map(|l| {
            let row: BTreeMap<&str, String> = cols
                .iter()
                .copied()
                .zip(l.split(',').map(str::to_string))
                .collect();
            (row["name"].clone(), row)
        })
        .collect();
    let dir = tempfile::tempdir().unwrap();
    let (paper, h_paper) = run(Preset::Paper, &dir.path().join("paper"));
    let (mut counts_ok, mut worst_ratio, mut worst_name) = (0, 0.0f64, String::new());
    for s in &paper.shapes {
        let r = &reference[&s.name];
        let n = |k: &str| r[k].parse::<usize>().unwrap();
        let same = (n("V_ls3"), n("V_out"), n("F_out"))
            == (s.ls3_vertices, s.remesh_vertices, s.remesh_faces);
        counts_ok += usize::from(same);
        if !same {
            println!(
                "  counts differ: {} taco V_ls3 {} V {} F {} / meshlab {} {} {}",
                s.name,
                s.ls3_vertices,
                s.remesh_vertices,
                s.remesh_faces,
                n("V_ls3"),
                n("V_out"),
                n("F_out")
            );
        }
        let ratio = h_paper[&s.name] / r["hausdorff_max_rel"].parse::<f64>().unwrap();
        if ratio > worst_ratio {
            (worst_ratio, worst_name) = (ratio, s.name.clone());
        }
    }
    println!(
        "paper preset: counts equal to MeshLab's on {counts_ok}/{} shapes; Hausdorff/MeshLab's at most {worst_ratio:.4} ({worst_name}; csv values have 4 significant digits)",
        paper.shapes.len()
    );

    let (strong, h_strong) = run(Preset::Strong, &dir.path().join("strong"));
    for c in &strong.classes {
        let r = c.shared_edge_ratio.as_ref().unwrap();
        let p = paper
            .classes
            .iter()
            .find(|p| p.name == c.name)
            .unwrap()
            .shared_edge_ratio
            .as_ref()
            .unwrap();
        println!(
            "  {:<9} shared-edge ratio strong {:.3} (max {:.3}) / paper {:.3}",
            c.name, r.mean, r.max, p.mean
        );
    }
    let (worst, name) = h_strong
        .iter()
        .map(|(n, h)| (h / h_paper[n], n.clone()))
        .fold((0.0, String::new()), |a, b| if b.0 > a.0 { b } else { a });
    println!(
        "strong preset: max class shared-edge ratio {:.3}; Hausdorff strong/paper at most {worst:.3} ({name})",
        strong.classes.iter().map(|c| c.shared_edge_ratio.as_ref().unwrap().mean).fold(0.0, f64::max)
    );
}
