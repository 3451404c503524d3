//! `taco geodesics`: geodesic distance fields of one mesh.

use std::path::PathBuf;

use anyhow::{Context, Result};

use super::Outcome;
use taco::geodesics::{exact_distances, HeatGeodesics};
use taco::io::npy::{npy_bytes, Array, Data};
use taco::io::write_atomic;

/// Geodesic distances from source vertices (heat method on the intrinsic Delaunay mesh)
///
/// Distance fields in the mesh's own units from each source (0-based vertex indices) to
/// every vertex: the heat method (Crane et al.) on the intrinsic Delaunay triangulation,
/// time step t = (c·h)² with h the input's root-mean-square edge length, one pair of
/// sparse Cholesky factorisations (CHOLMOD) for all sources; or exact geodesics (CGAL's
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
}

fn positive(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("'{s}' is not a positive number")),
    }
}

pub fn run(args: Args) -> Result<Outcome> {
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
    let fields = if args.exact {
        exact_distances(&mesh, &args.from)
    } else {
        HeatGeodesics::new(&mesh, args.c).and_then(|h| h.distances(&args.from))
    };
    let fields = match fields {
        Ok(f) => f,
        Err(e) => {
            eprintln!("error: {}: {e:#}", args.mesh.display());
            return Ok(Outcome::InputsFailed);
        }
    };
    tracing::info!(
        "{}: {} distance fields in {:.2} s",
        args.mesh.display(),
        args.from.len(),
        t.elapsed().as_secs_f64()
    );
    let b = args.from.len();
    match &args.output {
        Some(out) => {
            // Column-major n×B is row-major B×n: (sources, vertices) in C order.
            let bytes = npy_bytes(&Array {
                name: "distances",
                shape: vec![b as u64, n as u64],
                data: Data::F64(&fields),
                fortran: false,
            })?;
            write_atomic(out, &bytes).with_context(|| format!("writing {}", out.display()))?;
        }
        None => {
            for v in 0..n {
                let row: Vec<String> = (0..b).map(|j| format!("{:e}", fields[j * n + v])).collect();
                data!("{}", row.join(" "));
            }
        }
    }
    Ok(Outcome::Success)
}
