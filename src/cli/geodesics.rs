//! `taco geodesics`: geodesic distance fields of one mesh.

use std::path::PathBuf;

use anyhow::{Context, Result};

use super::Outcome;
use taco::geodesics::{exact_distances, HeatGeodesics};
use taco::io::npy::write_npy_streamed;

/// Geodesic distances from source vertices (heat method on the intrinsic Delaunay mesh)
///
/// Distance fields in the mesh's own units from each source (0-based vertex indices) to
/// every vertex: the heat method (Crane et al.) on the intrinsic Delaunay triangulation,
/// time step t = (c·h)² with h the input's root-mean-square edge length, one pair of
/// sparse LDLᵀ factorisations (CHOLMOD) for all sources; or exact geodesics (CGAL's
/// Surface_mesh_shortest_path, slow: about 0.4 s per source on a 4k-vertex mesh) with
/// --exact. Prints one line per vertex (the distances from each source, space-separated)
/// unless -o FILE.npy is given: a float64 array of shape (sources, vertices).
#[derive(clap::Args)]
#[command(after_help = super::EXIT_CODES)]
pub struct Args {
    /// Input mesh.
    mesh: PathBuf,
    /// Source vertices, 0-based, comma-separated.
    #[arg(long, value_delimiter = ',', required = true)]
    from: Vec<u32>,
    /// Exact geodesics (CGAL) instead of the heat method.
    #[arg(long)]
    exact: bool,
    /// Heat method time-step factor c in t = (c·h_rms)²: 1 for point-to-point distances,
    /// 2 smooths more (the distortion evaluation).
    #[arg(short, default_value_t = 1.0, value_parser = positive)]
    c: f64,
    /// Write the distances as NumPy .npy, shape (sources, vertices).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Threads: blocks of 64 sources solved at once (default: all cores; the same values
    /// for any number).
    #[arg(long, short)]
    jobs: Option<usize>,
}

fn positive(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("'{s}' is not a positive number")),
    }
}

pub fn run(args: Args) -> Result<Outcome> {
    taco::runner::pool(super::jobs(args.jobs))?.install(|| fields(args))
}

fn fields(args: Args) -> Result<Outcome> {
    let Some(mesh) = super::read_input(&args.mesh) else {
        return Ok(Outcome::InputsFailed);
    };
    let n = mesh.n_vertices();
    if let Some(bad) = args.from.iter().find(|&&s| s as usize >= n) {
        anyhow::bail!(
            "--from {bad}: {} has {n} vertices (0-based indices 0..{n})",
            args.mesh.display()
        );
    }
    let t = std::time::Instant::now();
    let failed = |e: anyhow::Error| {
        eprintln!("error: {}: {e:#}", args.mesh.display());
        Ok(Outcome::InputsFailed)
    };
    let (b, sources) = (args.from.len(), &args.from);
    let npy_output = args.output.as_ref().filter(|_| !args.exact);
    if let Some(out) = npy_output {
        // The heat method's fields go to the file a block at a time. Column-major n×B is
        // row-major B×n: (sources, vertices) in C order.
        let solver = match HeatGeodesics::new(&mesh, args.c) {
            Ok(h) => h,
            Err(e) => return failed(e),
        };
        let mut solve_failed = false;
        let written = write_npy_streamed(out, &[b as u64, n as u64], |sink| {
            let mut sink_failed = false;
            let result =
                solver.distances_each(sources, |f| sink(f).inspect_err(|_| sink_failed = true));
            solve_failed = result.is_err() && !sink_failed;
            result
        });
        match written {
            Err(e) if solve_failed => return failed(e),
            written => written.with_context(|| format!("writing {}", out.display()))?,
        }
        log_time(&args.mesh, b, t);
        return Ok(Outcome::Success);
    }
    let fields = if args.exact {
        exact_distances(&mesh, sources)
    } else {
        HeatGeodesics::new(&mesh, args.c).and_then(|h| h.distances(sources))
    };
    let fields = match fields {
        Ok(f) => f,
        Err(e) => return failed(e),
    };
    log_time(&args.mesh, b, t);
    match &args.output {
        Some(out) => write_npy_streamed(out, &[b as u64, n as u64], |sink| sink(&fields))
            .with_context(|| format!("writing {}", out.display()))?,
        None => {
            for v in 0..n {
                let row: Vec<String> = (0..b).map(|j| format!("{:e}", fields[j * n + v])).collect();
                data!("{}", row.join(" "));
            }
        }
    }
    Ok(Outcome::Success)
}

fn log_time(mesh: &std::path::Path, fields: usize, since: std::time::Instant) {
    tracing::info!(
        "{}: {fields} distance fields in {:.2} s",
        mesh.display(),
        since.elapsed().as_secs_f64()
    );
}
