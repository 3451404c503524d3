//! `taco spectrum`: the smallest Laplace–Beltrami eigenpairs of one mesh.

use std::path::PathBuf;

use anyhow::{Context, Result};

use super::Outcome;
use taco::io::npy::npy_bytes;
use taco::io::write_atomic;
use taco::spectral::{EigenSettings, Eigenbasis, Laplacian, MassKind};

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
}

pub fn run(args: Args) -> Result<Outcome> {
    let Some(mesh) = super::read_input(&args.mesh) else {
        return Ok(Outcome::InputsFailed);
    };
    let settings = EigenSettings {
        k: args.k as usize,
        mass: args.mass,
        ..Default::default()
    };
    let lap = Laplacian::new(&mesh, args.mass, 1.0 / mesh.area());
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
