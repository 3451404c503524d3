//! `taco eval`: the mesh-quality report of a build folder.

use std::path::PathBuf;

use anyhow::{Context, Result};

use super::progress::Bars;
use super::stage::StageArgs;
use super::Outcome;
use taco::eval::spectral::FMAP_KS;
use taco::eval::{evaluate, EvalOptions, Metric, ShardStage};
use taco::spectral::{EigenSettings, MassKind};

/// The paper's evaluation of a build folder (§4.1, §4.2): distances, spectra, functional maps
///
/// Stages (--metrics): `distances`: topology of originals and remeshes, Hausdorff and
/// Chamfer distances, degrees, connectivity change (Fig. 3); `spectral`: the 101 smallest
/// Laplace–Beltrami eigenpairs of every original and remesh (unit area of the original)
/// and the relative differences D1–D4 of the first 100 spectral offsets (Fig. 5);
/// `fmaps`: for every ordered same-class pair, the ground-truth functional maps of TOSCA
/// (identity) and TACO (pairs/) and their Laplacian commutativity and orthogonality at
/// k = 30, 50, 100 (Fig. 7); `geodesic`: the distortion of eq. 4 of π_MM̂ over 5000
/// geodesic FPS samples of each original (heat method on the intrinsic Delaunay
/// triangulation, t = (2·h_rms)²), a fraction of the sample diameter δ_M (Fig. 6).
///
/// Writes OUT/report/: quality.csv (per shape; columns offsets_d1…offsets_d4, area_ratio
/// from the spectral stage, geodesic_distortion, geodesic_diameter,
/// geodesic_unique_images from the geodesic one), classes.csv (per class, with offsets_d1_mean…), fmaps.csv
/// (dataset, m1, m2, k, comm, orth), summary.md, and figures as SVG and PNG (hausdorff,
/// chamfer, degrees, shared_edges, offsets = Fig. 5, fmaps_comm and fmaps_orth = Fig. 7,
/// geodesic = Fig. 6).
/// Every result is cached in OUT/cache/ under a digest of its inputs: a rerun computes only
/// what is missing or stale, and an interrupted run resumes. Eigenbases are kept as
/// OUT/cache/eigen/NAME.{orig,remesh}.npz (the format of `taco spectrum -o`). Every file
/// read is checked against the sha256 in the manifest: a changed original or remesh is
/// refused (that shape fails, exit code 1).
///
/// Clusters: `--shard K/N` evaluates shard K's part, cached item by item, and writes no
/// report; `--stage shapes` (default) the per-shape stages of the shapes at positions
/// p % N == K of the manifest's shape list, then, once every shape shard finished,
/// `--stage pairs` the fmaps stage of the ordered same-class pairs at p % N == K. Then
/// `taco eval OUT --merge` (same --metrics and options) computes nothing, writes the report
/// (the bytes a single `taco eval` writes) and exits 1 naming every missing item and the
/// shard that owns it.
#[derive(clap::Args)]
#[command(after_help = super::EXIT_CODES)]
pub struct Args {
    /// A folder written by `taco build` (its manifest names the originals).
    build: PathBuf,
    /// Stages to compute, comma-separated (the others contribute what the cache holds).
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "distances,spectral,fmaps,geodesic"
    )]
    metrics: Vec<Metric>,
    /// Geodesic FPS samples of eq. 4 per shape (all vertices of smaller meshes).
    #[arg(long, default_value_t = EvalOptions::default().geodesic_samples as u64, value_parser = clap::value_parser!(u64).range(2..))]
    geodesic_samples: u64,
    /// Mass matrix of the spectral stages (results of the two are never mixed).
    #[arg(long, value_enum, default_value_t = MassKind::Lumped)]
    mass: MassKind,
    /// With --shard: the per-shape stages (shapes) or, after them, the pair stage (pairs).
    #[arg(long, value_enum, default_value_t = ShardStage::Shapes, requires = "shard")]
    stage: ShardStage,
    #[command(flatten)]
    common: StageArgs,
}

pub fn run(args: Args) -> Result<Outcome> {
    let opts = EvalOptions {
        jobs: args.common.jobs(),
        input: args.common.input.clone(),
        metrics: args.metrics,
        eigen: EigenSettings {
            mass: args.mass,
            ..Default::default()
        },
        geodesic_samples: args.geodesic_samples as usize,
        only: args.common.only.clone(),
        portion: args.common.portion(),
        shard_stage: args.stage,
    };
    let e = evaluate(&args.build, &opts, &Bars::new())
        .with_context(|| format!("evaluating {}", args.build.display()))?;
    if opts.portion.reports() {
        taco::report::write_evaluation(&args.build, &e, &opts.eigen)?;
        let methods = taco::report::drawn_methods(&args.build)?;
        taco::report::write_pictures(&args.build, opts.input.as_deref(), &methods, opts.jobs)?;
    }
    if let Some(shard) = args.common.shard {
        for (n, err) in &e.failures {
            eprintln!("failed: {n}: {err}");
        }
        let (what, done) = match args.stage {
            ShardStage::Shapes => ("shapes", e.evaluated),
            ShardStage::Pairs => ("ordered pairs", e.fmaps.len() / (2 * FMAP_KS.len())),
        };
        say!(
            "shard {shard} ({}): {done} {what} evaluated, {} failed; then `taco eval {} --merge`",
            match args.stage {
                ShardStage::Shapes => "shape stage",
                ShardStage::Pairs => "pair stage",
            },
            e.failures.len(),
            args.build.display()
        );
        return Ok(Outcome::from_failures(e.failures.len()));
    }
    print_summary(&e)?;
    say!("report in {}", args.build.join("report").display());
    Ok(Outcome::from_failures(e.failures.len()))
}

/// The evaluation's summary on stdout (unless -q), its failures on stderr.
pub fn print_summary(e: &taco::eval::Evaluation) -> Result<()> {
    for s in e.shapes.iter().filter(|s| !s.topology_kept()) {
        eprintln!("topology changed: {}", s.name);
    }
    for (n, err) in &e.failures {
        eprintln!("failed: {n}: {err}");
    }
    let kept = e.shapes.iter().filter(|s| s.topology_kept()).count();
    say!(
        "{} shapes evaluated, {kept} keep their topology, {} failed",
        e.shapes.len(),
        e.failures.len()
    );
    say!(
        "{:<10} {:>6} {:>12} {:>12} {:>12}",
        "class",
        "shapes",
        "Hausdorff",
        "Chamfer",
        "H/diag"
    );
    for c in &e.classes {
        say!(
            "{:<10} {:>6} {:>12.3e} {:>12.3e} {:>12.3e}",
            c.name,
            c.shapes,
            c.hausdorff_mean,
            c.chamfer_mean,
            c.hausdorff_rel_diag_mean
        );
    }
    if !e.spectral_classes.is_empty() {
        say!(
            "{:<10} {:>6} {:>10} {:>10} {:>10}",
            "class",
            "shapes",
            "offsets D1",
            "D1 floored",
            "D2"
        );
        for c in &e.spectral_classes {
            say!(
                "{:<10} {:>6} {:>10.4} {:>10.4} {:>10.4}",
                c.name,
                c.shapes,
                c.d[0],
                c.d1_floored,
                c.d[1]
            );
        }
    }
    if !e.geodesic.is_empty() {
        let worst = e
            .geodesic
            .iter()
            .max_by(|a, b| a.distortion.total_cmp(&b.distortion))
            .expect("non-empty");
        say!(
            "geodesic distortion (eq. 4) over {} shapes: max {:.3}% ({}), the paper's bound 2.2%",
            e.geodesic.len(),
            100.0 * worst.distortion,
            worst.name
        );
    }
    if !e.fmaps.is_empty() {
        let median = |dataset: &str, f: fn(&taco::eval::spectral::FmapRow) -> f64| {
            let mut v: Vec<f64> = e
                .fmaps
                .iter()
                .filter(|r| r.dataset == dataset && r.k == 100)
                .map(f)
                .collect();
            v.sort_by(f64::total_cmp);
            v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
        };
        say!(
            "ground-truth functional maps, k = 100, median over {} ordered pairs: comm TOSCA {:.4} / TACO {:.4}, orth TOSCA {:.4} / TACO {:.4}",
            e.fmaps.iter().filter(|r| r.dataset == "taco" && r.k == 100).count(),
            median("tosca", |r| r.comm),
            median("taco", |r| r.comm),
            median("tosca", |r| r.orth),
            median("taco", |r| r.orth)
        );
    }
    Ok(())
}
