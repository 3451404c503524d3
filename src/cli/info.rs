//! `taco info`: counts, size and CGAL surface checks per mesh.

use std::path::{Path, PathBuf};

use anyhow::Result;
use rayon::prelude::*;
use serde::Serialize;

use super::progress::Bars;
use super::Outcome;
use taco::io::{mesh_stem, read_mesh};
use taco::progress::Observer;
use taco::surface::{self, SurfaceReport};

/// Counts, size and CGAL surface checks of meshes
///
/// Prints per mesh: vertex/face counts, bbox diagonal, area, and CGAL's surface checks
/// (manifoldness, non-manifold vertices and edges, components, boundary loops, genus).
#[derive(clap::Args)]
#[command(after_help = super::EXIT_CODES)]
pub struct Args {
    /// Mesh files (.off, .obj, .ply, .vert/.tri, optionally .gz), or folders of them.
    #[arg(required = true)]
    meshes: Vec<PathBuf>,
    /// One JSON object per line per mesh instead of a table.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct Row {
    name: String,
    path: String,
    vertices: usize,
    faces: usize,
    bbox_diagonal: f64,
    area: f64,
    manifold: bool,
    non_manifold_vertices: usize,
    non_manifold_edges: usize,
    isolated_vertices: usize,
    degenerate_faces: usize,
    components: usize,
    boundary_cycles: usize,
    euler: i64,
    genus: Option<i64>,
}

fn inspect(path: &Path) -> Result<Row> {
    let mesh = read_mesh(path)?;
    let s: SurfaceReport = surface::check(&mesh)?;
    Ok(Row {
        name: mesh_stem(path).unwrap_or_default(),
        path: path.display().to_string(),
        vertices: mesh.n_vertices(),
        faces: mesh.n_faces(),
        bbox_diagonal: mesh.bbox_diagonal(),
        area: mesh.area(),
        manifold: s.manifold(),
        non_manifold_vertices: s.non_manifold_vertices,
        non_manifold_edges: s.non_manifold_edges,
        isolated_vertices: s.isolated_vertices,
        degenerate_faces: s.degenerate_faces,
        components: s.components,
        boundary_cycles: s.boundary_cycles,
        euler: s.euler,
        genus: s.genus,
    })
}

/// The mesh files named, a folder standing for its shapes in name order.
fn expand(paths: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for p in paths {
        if p.is_dir() {
            out.extend(
                taco::dataset::ShapeFolder::scan(p, None)?
                    .shapes
                    .into_iter()
                    .map(|s| s.path),
            );
        } else {
            out.push(p.clone());
        }
    }
    Ok(out)
}

pub fn run(args: Args) -> Result<Outcome> {
    let meshes = expand(&args.meshes)?;
    let bars = Bars::new();
    if meshes.len() > 1 {
        bars.begin("info", meshes.len());
    }
    let rows: Vec<Result<Row>> = meshes
        .par_iter()
        .map(|p| {
            let r = inspect(p);
            bars.advance("info", &p.display().to_string());
            r
        })
        .collect();
    bars.end("info");
    if !args.json {
        data!(
            "{:<14} {:>8} {:>8} {:>11} {:>11} {:>8} {:>5} {:>5} {:>5} {:>5}",
            "name",
            "V",
            "F",
            "bbox diag",
            "area",
            "manifold",
            "nm-v",
            "nm-e",
            "cc",
            "bnd"
        );
    }
    let mut failed = 0;
    for r in rows {
        match r {
            Ok(r) if args.json => data!("{}", serde_json::to_string(&r)?),
            Ok(r) => data!(
                "{:<14} {:>8} {:>8} {:>11.5} {:>11.5} {:>8} {:>5} {:>5} {:>5} {:>5}  genus {}",
                r.name,
                r.vertices,
                r.faces,
                r.bbox_diagonal,
                r.area,
                if r.manifold { "yes" } else { "NO" },
                r.non_manifold_vertices,
                r.non_manifold_edges,
                r.components,
                r.boundary_cycles,
                r.genus.map_or("-".to_string(), |g| g.to_string())
            ),
            Err(e) => {
                failed += 1;
                eprintln!("error: {e:#}");
            }
        }
    }
    Ok(Outcome::from_failures(failed))
}
