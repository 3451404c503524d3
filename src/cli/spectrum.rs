//! `taco spectrum`: the smallest Laplace–Beltrami eigenpairs of one mesh.

use std::path::PathBuf;

use anyhow::{Context, Result};

use super::Outcome;
use taco::io::npy::npy_bytes;
use taco::io::{read_points, write_atomic};
use taco::pointcloud::{self, Normals, PointCloudOptions};
use taco::spectral::{EigenSettings, Eigenbasis, Laplacian, MassKind, SparseSym};

/// Laplace–Beltrami eigenvalues of a mesh (cotangent stiffness, lumped mass)
///
/// Solves W φ = λ M φ for the k smallest eigenpairs by shift-invert Lanczos (Spectra) on
/// one sparse LDLᵀ factorisation (Eigen), with the mesh scaled to total area 1.
/// Prints the eigenvalues, one per line, smallest first (λ₀ = 0 included). With -o, also
/// writes them with the M-orthonormal eigenvectors and the matrices: FILE.npz holds `evals`
/// (k), `evecs` (n × k, column j = φ_j), `mass` (n: the diagonal of the lumped mass, the
/// row sums of the consistent one), and M and W as scipy CSC matrices
/// (`scipy.sparse.csc_matrix((d["mass_data"], d["mass_indices"], d["mass_indptr"]))`,
/// likewise `stiffness_*`), all at unit area; FILE.npy holds the eigenvectors only.
///
/// With --point-cloud only the vertices are used (faces, if the file has any, set the
/// unit area only): the Laplacian of Sharp & Crane 2020 (robust_laplacian's
/// `point_cloud_laplacian`), from the local Delaunay triangulations of each point's
/// --neighbours nearest points. Without faces the cloud is scaled to its own unit mass.
/// See docs/pointcloud.md.
#[derive(clap::Args)]
#[command(after_help = super::EXIT_CODES)]
pub struct Args {
    /// Input mesh.
    mesh: PathBuf,
    /// Eigenpairs (λ₀ included).
    #[arg(short, default_value_t = 101, value_parser = clap::value_parser!(u32).range(2..=2000))]
    k: u32,
    /// Mass matrix.
    #[arg(long, value_enum, default_value_t = MassKind::Lumped)]
    mass: MassKind,
    /// Write eigenvalues, eigenvectors and mass (.npz) or the eigenvectors (.npy).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// The point-cloud Laplacian of the vertices (the file may have no faces); its mass is
    /// lumped.
    #[arg(long, conflicts_with = "mass")]
    point_cloud: bool,
    /// Neighbours of each point for --point-cloud.
    #[arg(long, default_value_t = 30, requires = "point_cloud",
          value_parser = clap::value_parser!(u32).range(3..=200))]
    neighbours: u32,
    /// Tangent-plane fit for --point-cloud: `robust-laplacian` reproduces robust_laplacian
    /// 1.1.0's matrices (its fit depends on where the cloud sits).
    #[arg(long, value_enum, default_value_t = Normals::Neighbourhood, requires = "point_cloud")]
    normals: Normals,
}

pub fn run(args: Args) -> Result<Outcome> {
    let mesh = match read_points(&args.mesh) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(Outcome::InputsFailed);
        }
    };
    if !args.point_cloud && mesh.n_faces() == 0 {
        eprintln!(
            "error: {}: no faces (a point cloud? --point-cloud takes its vertices)",
            args.mesh.display()
        );
        return Ok(Outcome::InputsFailed);
    }
    let settings = EigenSettings {
        k: args.k as usize,
        mass: args.mass,
        ..Default::default()
    };
    let lap = if args.point_cloud {
        let options = PointCloudOptions {
            neighbours: args.neighbours as usize,
            normals: args.normals,
            ..Default::default()
        };
        match point_cloud_laplacian(&mesh, &options) {
            Ok(l) => l,
            Err(e) => {
                eprintln!("error: {}: {e:#}", args.mesh.display());
                return Ok(Outcome::InputsFailed);
            }
        }
    } else {
        Laplacian::new(&mesh, args.mass, 1.0 / mesh.area())
    };
    if lap.degenerate_faces > 0 {
        tracing::warn!(
            "{}: {} degenerate faces contribute nothing to the stiffness",
            args.mesh.display(),
            lap.degenerate_faces
        );
    }
    let basis = match Eigenbasis::compute(&lap, &settings) {
        Ok(b) => b,
        Err(e) => {
            eprintln!("error: {}: {e:#}", args.mesh.display());
            return Ok(Outcome::InputsFailed);
        }
    };
    tracing::info!(
        "{}: {} eigenpairs in {:.2} s ({} restarts, {} ops, max |ΦᵀMΦ − I| {:.1e}, residual {:.1e})",
        args.mesh.display(),
        basis.k(),
        basis.checks.seconds,
        basis.checks.restarts,
        basis.checks.operations,
        basis.checks.orthonormality_error,
        basis.checks.relative_residual
    );
    for v in &basis.values {
        data!("{v:e}");
    }
    if let Some(out) = &args.output {
        let is_npy = out
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("npy"));
        let bytes = if is_npy {
            npy_bytes(&basis.vectors_array())?
        } else {
            basis.npz_bytes(&lap.stiffness)?
        };
        write_atomic(out, &bytes).with_context(|| format!("writing {}", out.display()))?;
    }
    Ok(Outcome::Success)
}

/// The point-cloud Laplacian of `mesh`'s vertices at unit area: the faces' area if there
/// are faces, else the cloud's own total mass.
fn point_cloud_laplacian(mesh: &taco::Mesh, options: &PointCloudOptions) -> Result<Laplacian> {
    if mesh.n_faces() > 0 {
        return pointcloud::laplacian(&mesh.positions, options, 1.0 / mesh.area());
    }
    let mut lap = pointcloud::laplacian(&mesh.positions, options, 1.0)?;
    let mass = lap.mass.row_sums();
    let total: f64 = mass.iter().sum();
    lap.mass = SparseSym::diagonal_matrix(&mass.iter().map(|m| m / total).collect::<Vec<_>>());
    Ok(lap)
}
