//! The C++ API: the `extern "Rust"` bridge behind the installed headers (`cpp/api/taco/`,
//! `bash cpp/install.sh PREFIX`, `docs/cpp-api.md`).
//!
//! C++ sees these functions in namespace `taco::bridge`; the public header `taco/taco.h`
//! wraps them with `std::vector` types, defaults and documentation. Conventions: positions
//! are `#V by 3` row-major doubles (x0 y0 z0 x1 …), triangles `#F by 3` row-major 0-based
//! vertex indices, vertex maps one 0-based index per vertex. Every function validates its
//! input and returns errors (a thrown `rust::Error` in C++) rather than panicking; a panic
//! that escapes anyway is turned into an error too, so C++ never sees an abort.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;
use std::sync::Mutex;

use anyhow::{anyhow, bail, Result};

use crate::progress::Observer;
use crate::remesh::{QuadricWeight, Target, Threshold};
use crate::Mesh;

#[cxx::bridge(namespace = "taco::bridge")]
mod ffi {
    /// A triangle mesh: `positions` #V×3 row-major, `triangles` #F×3 row-major, 0-based.
    struct Mesh {
        positions: Vec<f64>,
        triangles: Vec<u32>,
    }

    /// Remeshing options (the public header documents each; `target_kind`: 0 the original
    /// face count, 1 faces, 2 vertices, 3 a fraction of the original face count).
    struct RemeshParams {
        ls3_iterations: u32,
        ls3_threshold: f64,
        ls3_threshold_relative: bool,
        decimate: bool,
        target_kind: u8,
        target_value: f64,
        quality_threshold: f64,
        optimal_placement: bool,
        preserve_boundary: bool,
        boundary_weight: f64,
        preserve_normal: bool,
        planar_quadric: bool,
        planar_weight: f64,
        autoclean: bool,
        area_squared_weight: bool,
    }

    struct RemeshStats {
        ls3_vertices: usize,
        ls3_faces: usize,
        ls3_seconds: f64,
        qecd_seconds: f64,
        collapses: usize,
        refused_link: usize,
        heap_purges: usize,
    }

    struct Remeshed {
        mesh: Mesh,
        stats: RemeshStats,
    }

    struct NearestMaps {
        to_orig: Vec<u32>,
        from_orig: Vec<u32>,
    }

    struct SurfaceReport {
        manifold: bool,
        polygon_mesh: bool,
        non_manifold_edges: usize,
        non_manifold_vertices: usize,
        isolated_vertices: usize,
        degenerate_faces: usize,
        components: usize,
        boundary_loops: usize,
        euler: i64,
        has_genus: bool,
        genus: i64,
    }

    struct Quality {
        hausdorff: f64,
        chamfer: f64,
        hausdorff_rel_diag: f64,
        remesh_to_orig_rel_diag: f64,
        orig_to_remesh_rel_diag: f64,
    }

    struct Eigenpairs {
        values: Vec<f64>,
        vectors: Vec<f64>,
        mass: Vec<f64>,
    }

    /// `method`: 0 FMaps (NO17), 1 ZoomOut from the FMaps map; `nn`: 0 exact, 1 the
    /// authors' approximate FLANN setting (seeded).
    struct MatchParams {
        method: u8,
        landmarks_a: Vec<u32>,
        landmarks_b: Vec<u32>,
        nn: u8,
        seed: u32,
    }

    struct BuildOptions {
        params: RemeshParams,
        jobs: usize,
        only: String,
        class_regex: String,
        pairs: bool,
        vts: String,
        /// `taco build --track`'s syntax; "" = paper.
        track: String,
    }

    struct BuildSummary {
        shapes: usize,
        built: usize,
        reused: usize,
        pairs: usize,
        failures: Vec<String>,
    }

    unsafe extern "C++" {
        include!("taco/progress.h");

        /// Forwards progress to the caller's callback (one call at a time).
        type ProgressSink;
        fn report(self: &ProgressSink, done: usize, total: usize, item: &str) -> Result<()>;
    }

    extern "Rust" {
        fn version() -> String;
        fn paper_params() -> RemeshParams;
        fn strong_params() -> RemeshParams;
        fn read_mesh(path: &str) -> Result<Mesh>;
        fn write_mesh(positions: &[f64], triangles: &[u32], path: &str) -> Result<()>;
        fn remesh(positions: &[f64], triangles: &[u32], params: &RemeshParams) -> Result<Remeshed>;
        fn nearest_maps(original: &[f64], remesh: &[f64]) -> Result<NearestMaps>;
        fn compose(
            to_orig_a: &[u32],
            from_orig_b: &[u32],
            original_vertices: usize,
        ) -> Result<Vec<u32>>;
        fn shared_edge_ratio(
            triangles_a: &[u32],
            vertices_a: usize,
            map: &[u32],
            triangles_b: &[u32],
            vertices_b: usize,
        ) -> Result<f64>;
        fn surface_report(positions: &[f64], triangles: &[u32]) -> Result<SurfaceReport>;
        fn quality(
            original_positions: &[f64],
            original_triangles: &[u32],
            remesh_positions: &[f64],
            remesh_triangles: &[u32],
        ) -> Result<Quality>;
        fn eigenpairs(positions: &[f64], triangles: &[u32], k: usize) -> Result<Eigenpairs>;
        fn geodesic_distances(
            positions: &[f64],
            triangles: &[u32],
            sources: &[u32],
            exact: bool,
        ) -> Result<Vec<f64>>;
        fn match_shapes(
            positions_a: &[f64],
            triangles_a: &[u32],
            positions_b: &[f64],
            triangles_b: &[u32],
            params: &MatchParams,
        ) -> Result<Vec<u32>>;
        fn build_dataset(
            input: &str,
            output: &str,
            options: &BuildOptions,
            progress: &ProgressSink,
        ) -> Result<BuildSummary>;
    }
}

/// Runs `f`, turning a panic into an error (a panic across the bridge would abort).
fn guarded<T>(what: &str, f: impl FnOnce() -> Result<T>) -> Result<T, String> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(format!("{e:#}")),
        Err(p) => {
            let msg = p
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            Err(format!("{what}: internal error: {msg}"))
        }
    }
}

/// A mesh from C++ arrays, checked: whole rows, finite positions, indices in range.
fn mesh_from(positions: &[f64], triangles: &[u32], what: &str) -> Result<Mesh> {
    if positions.len() % 3 != 0 {
        bail!(
            "{what}: {} position values are not whole rows of 3",
            positions.len()
        );
    }
    if triangles.len() % 3 != 0 {
        bail!(
            "{what}: {} triangle indices are not whole rows of 3",
            triangles.len()
        );
    }
    if let Some(i) = positions.iter().position(|x| !x.is_finite()) {
        bail!(
            "{what}: vertex {} has a non-finite coordinate ({})",
            i / 3,
            positions[i]
        );
    }
    let n = positions.len() / 3;
    if let Some(i) = triangles.iter().position(|&v| v as usize >= n) {
        bail!(
            "{what}: triangle {} uses vertex {}, but there are {n} vertices",
            i / 3,
            triangles[i]
        );
    }
    Ok(Mesh::from_flat(positions, triangles))
}

fn to_ffi(mesh: Mesh) -> ffi::Mesh {
    ffi::Mesh {
        positions: mesh.flat_positions().to_vec(),
        triangles: mesh.flat_triangles().to_vec(),
    }
}

fn version() -> String {
    env!("CARGO_PKG_VERSION").to_string()
}

fn params_to_ffi(p: &crate::remesh::RemeshParams) -> ffi::RemeshParams {
    let q = p.decimate.clone().unwrap_or_default();
    let (threshold, relative) = match p.ls3.threshold {
        Threshold::Relative(f) => (f, true),
        Threshold::Absolute(l) => (l, false),
    };
    let (target_kind, target_value) = match q.target {
        Target::OriginalFaces => (0, 0.0),
        Target::Faces(f) => (1, f as f64),
        Target::Vertices(v) => (2, v as f64),
        Target::Fraction(x) => (3, x),
    };
    ffi::RemeshParams {
        ls3_iterations: p.ls3.iterations,
        ls3_threshold: threshold,
        ls3_threshold_relative: relative,
        decimate: p.decimate.is_some(),
        target_kind,
        target_value,
        quality_threshold: q.quality_threshold,
        optimal_placement: q.optimal_placement,
        preserve_boundary: q.preserve_boundary,
        boundary_weight: q.boundary_weight,
        preserve_normal: q.preserve_normal,
        planar_quadric: q.planar_quadric,
        planar_weight: q.planar_weight,
        autoclean: q.autoclean,
        area_squared_weight: q.quadric_weight == QuadricWeight::AreaSquared,
    }
}

fn paper_params() -> ffi::RemeshParams {
    params_to_ffi(&crate::remesh::RemeshParams::preset(
        crate::remesh::Preset::Paper,
    ))
}

fn strong_params() -> ffi::RemeshParams {
    params_to_ffi(&crate::remesh::RemeshParams::preset(
        crate::remesh::Preset::Strong,
    ))
}

/// The library's parameters, every value checked by [`crate::remesh::RemeshParams::validate`]
/// as for the command line.
fn params_from_ffi(p: &ffi::RemeshParams) -> Result<crate::remesh::RemeshParams> {
    let value = p.target_value;
    let count = || -> Result<usize> {
        if !(value >= 1.0 && value.fract() == 0.0 && value < u32::MAX as f64) {
            bail!("remesh parameter target_value is {value}: a face or vertex count must be a positive integer");
        }
        Ok(value as usize)
    };
    let target = match p.target_kind {
        0 => Target::OriginalFaces,
        1 => Target::Faces(count()?),
        2 => Target::Vertices(count()?),
        3 => Target::Fraction(value),
        k => bail!("remesh parameter target_kind is {k}: it must be 0 to 3"),
    };
    let (threshold, quality) = (p.ls3_threshold, p.quality_threshold);
    let mut out = crate::remesh::RemeshParams::preset(crate::remesh::Preset::Paper);
    out.ls3.iterations = p.ls3_iterations;
    out.ls3.threshold = if p.ls3_threshold_relative {
        Threshold::Relative(threshold)
    } else {
        Threshold::Absolute(threshold)
    };
    out.decimate = p.decimate.then_some(crate::remesh::QecdParams {
        target,
        quality_threshold: quality,
        optimal_placement: p.optimal_placement,
        preserve_boundary: p.preserve_boundary,
        boundary_weight: p.boundary_weight,
        preserve_normal: p.preserve_normal,
        planar_quadric: p.planar_quadric,
        planar_weight: p.planar_weight,
        autoclean: p.autoclean,
        quadric_weight: if p.area_squared_weight {
            QuadricWeight::AreaSquared
        } else {
            QuadricWeight::Area
        },
    });
    out.validate()
        .map_err(|e| anyhow!("remesh parameter {e}"))?;
    Ok(out)
}

fn read_mesh(path: &str) -> Result<ffi::Mesh, String> {
    guarded("read_mesh", || {
        Ok(to_ffi(crate::io::read_mesh(Path::new(path))?))
    })
}

fn write_mesh(positions: &[f64], triangles: &[u32], path: &str) -> Result<(), String> {
    guarded("write_mesh", || {
        let mesh = mesh_from(positions, triangles, path)?;
        crate::io::write_mesh(Path::new(path), &mesh)
    })
}

fn remesh(
    positions: &[f64],
    triangles: &[u32],
    params: &ffi::RemeshParams,
) -> Result<ffi::Remeshed, String> {
    guarded("remesh", || {
        let params = params_from_ffi(params)?;
        let mesh = mesh_from(positions, triangles, "remesh input")?;
        let r = crate::remesh::remesh(&mesh, &params)?;
        let stats = ffi::RemeshStats {
            ls3_vertices: r.ls3.n_vertices(),
            ls3_faces: r.ls3.n_faces(),
            ls3_seconds: r.stats.ls3_seconds,
            qecd_seconds: r.stats.qecd_seconds,
            collapses: r.stats.collapses,
            refused_link: r.stats.refused_link,
            heap_purges: r.stats.heap_purges,
        };
        Ok(ffi::Remeshed {
            mesh: to_ffi(r.mesh),
            stats,
        })
    })
}

fn points(positions: &[f64], what: &str) -> Result<Mesh> {
    let mesh = mesh_from(positions, &[], what)?;
    if mesh.n_vertices() == 0 {
        bail!("{what}: no vertices");
    }
    Ok(mesh)
}

fn nearest_maps(original: &[f64], remesh: &[f64]) -> Result<ffi::NearestMaps, String> {
    guarded("nearest_maps", || {
        let maps =
            crate::maps::compute(&points(original, "original")?, &points(remesh, "remesh")?)?;
        Ok(ffi::NearestMaps {
            to_orig: maps.to_orig,
            from_orig: maps.from_orig,
        })
    })
}

fn compose(
    to_orig_a: &[u32],
    from_orig_b: &[u32],
    original_vertices: usize,
) -> Result<Vec<u32>, String> {
    guarded("compose", || {
        if from_orig_b.len() != original_vertices {
            bail!(
                "from_orig_b has {} entries; the original has {original_vertices} vertices",
                from_orig_b.len()
            );
        }
        if let Some(i) = to_orig_a
            .iter()
            .position(|&v| v as usize >= original_vertices)
        {
            bail!("to_orig_a[{i}] = {} is not a vertex of the original ({original_vertices} vertices)", to_orig_a[i]);
        }
        Ok(crate::pairs::compose(to_orig_a, from_orig_b))
    })
}

fn shared_edge_ratio(
    triangles_a: &[u32],
    vertices_a: usize,
    map: &[u32],
    triangles_b: &[u32],
    vertices_b: usize,
) -> Result<f64, String> {
    guarded("shared_edge_ratio", || {
        let a = mesh_from(&vec![0.0; 3 * vertices_a], triangles_a, "mesh A")?;
        let b = mesh_from(&vec![0.0; 3 * vertices_b], triangles_b, "mesh B")?;
        if map.len() != vertices_a {
            bail!(
                "the map has {} entries; mesh A has {vertices_a} vertices",
                map.len()
            );
        }
        if let Some(i) = map.iter().position(|&v| v as usize >= vertices_b) {
            bail!(
                "map[{i}] = {} is not a vertex of mesh B ({vertices_b} vertices)",
                map[i]
            );
        }
        Ok(crate::pairs::shared_edge_ratio(
            &a.edges(),
            map,
            &crate::pairs::Adjacency::new(&b),
        ))
    })
}

fn surface_report(positions: &[f64], triangles: &[u32]) -> Result<ffi::SurfaceReport, String> {
    guarded("surface_report", || {
        let r = crate::surface::check(&mesh_from(positions, triangles, "mesh")?)?;
        Ok(ffi::SurfaceReport {
            manifold: r.manifold(),
            polygon_mesh: r.polygon_mesh,
            non_manifold_edges: r.non_manifold_edges,
            non_manifold_vertices: r.non_manifold_vertices,
            isolated_vertices: r.isolated_vertices,
            degenerate_faces: r.degenerate_faces,
            components: r.components,
            boundary_loops: r.boundary_cycles,
            euler: r.euler,
            has_genus: r.genus.is_some(),
            genus: r.genus.unwrap_or(0),
        })
    })
}

fn quality(
    original_positions: &[f64],
    original_triangles: &[u32],
    remesh_positions: &[f64],
    remesh_triangles: &[u32],
) -> Result<ffi::Quality, String> {
    guarded("quality", || {
        let original = mesh_from(original_positions, original_triangles, "original")?;
        let remesh = mesh_from(remesh_positions, remesh_triangles, "remesh")?;
        if original.n_faces() == 0 || remesh.n_faces() == 0 {
            bail!("quality needs two meshes with triangles");
        }
        let d = crate::eval::surface_distances(&original, &remesh)?;
        Ok(ffi::Quality {
            hausdorff: d.hausdorff,
            chamfer: d.chamfer,
            hausdorff_rel_diag: d.hausdorff_rel_diag,
            remesh_to_orig_rel_diag: d.remesh_to_orig_rel_diag,
            orig_to_remesh_rel_diag: d.orig_to_remesh_rel_diag,
        })
    })
}

fn eigenpairs(positions: &[f64], triangles: &[u32], k: usize) -> Result<ffi::Eigenpairs, String> {
    guarded("eigenpairs", || {
        let mesh = mesh_from(positions, triangles, "mesh")?;
        if k == 0 || k >= mesh.n_vertices() {
            bail!(
                "k = {k} eigenpairs asked of a mesh of {} vertices (need 1 <= k < #V)",
                mesh.n_vertices()
            );
        }
        let basis = unit_area_eigenbasis(&mesh, k)?;
        let mass = basis
            .mass
            .as_diagonal()
            .ok_or_else(|| anyhow!("the lumped mass is not diagonal"))?;
        // Column-major n×k → row-major: the transpose's column-major storage.
        let vectors = basis.vectors.transpose().as_slice().to_vec();
        Ok(ffi::Eigenpairs {
            values: basis.values,
            vectors,
            mass,
        })
    })
}

fn geodesic_distances(
    positions: &[f64],
    triangles: &[u32],
    sources: &[u32],
    exact: bool,
) -> Result<Vec<f64>, String> {
    guarded("geodesic_distances", || {
        let mesh = mesh_from(positions, triangles, "mesh")?;
        if let Some(&s) = sources.iter().find(|&&s| s as usize >= mesh.n_vertices()) {
            bail!(
                "source {s} is not a vertex ({} vertices)",
                mesh.n_vertices()
            );
        }
        // Both return #V × #sources column-major, which is #sources × #V row-major.
        if exact {
            crate::geodesics::exact_distances(&mesh, sources)
        } else {
            crate::geodesics::HeatGeodesics::new(&mesh, 1.0)?.distances(sources)
        }
    })
}

/// `k` eigenpairs of `mesh` scaled to unit area (the evaluation's settings otherwise).
fn unit_area_eigenbasis(mesh: &Mesh, k: usize) -> Result<crate::spectral::Eigenbasis> {
    let area = mesh.area();
    if area.is_nan() || area <= 0.0 {
        bail!("the mesh has no area");
    }
    let settings = crate::spectral::EigenSettings {
        k,
        ..Default::default()
    };
    let lap = crate::spectral::Laplacian::new(mesh, settings.mass, 1.0 / area);
    crate::spectral::Eigenbasis::compute(&lap, &settings)
}

/// A mesh given through the C API as a matching method's input: eigenbases computed on
/// the spot, no cache.
struct GivenShape<'a> {
    mesh: &'a Mesh,
    label: &'static str,
}

impl crate::matching::method::ShapeSource for GivenShape<'_> {
    fn label(&self) -> String {
        self.label.to_string()
    }
    fn mesh(&self) -> Result<Mesh> {
        Ok(self.mesh.clone())
    }
    fn eigenbasis(&self) -> Result<(crate::spectral::Eigenbasis, f64)> {
        let k = crate::spectral::EigenSettings::default().k;
        if k >= self.mesh.n_vertices() {
            bail!("matching needs more than {k} vertices per shape");
        }
        Ok((unit_area_eigenbasis(self.mesh, k)?, 1.0))
    }
    fn cache(&self) -> Option<(&crate::store::cache::Cache, String, &str)> {
        None
    }
}

/// `method` with `settings` on the pair (A, B), as `taco match` runs it.
fn match_with<M: crate::matching::method::Matcher>(
    method: &M,
    (a, b): (&Mesh, &Mesh),
    landmarks: &crate::matching::landmarks::Landmarks,
    settings: &crate::matching::run::MatchSettings,
) -> Result<Vec<u32>> {
    let sa = method.prepare(
        settings,
        &GivenShape {
            mesh: a,
            label: "shape A",
        },
    )?;
    let sb = method.prepare(
        settings,
        &GivenShape {
            mesh: b,
            label: "shape B",
        },
    )?;
    Ok(method.match_pair(settings, &sa, &sb, landmarks, None)?.map)
}

fn match_shapes(
    positions_a: &[f64],
    triangles_a: &[u32],
    positions_b: &[f64],
    triangles_b: &[u32],
    params: &ffi::MatchParams,
) -> Result<Vec<u32>, String> {
    guarded("match_shapes", || {
        let a = mesh_from(positions_a, triangles_a, "shape A")?;
        let b = mesh_from(positions_b, triangles_b, "shape B")?;
        let (lm_a, lm_b) = (&params.landmarks_a, &params.landmarks_b);
        if lm_a.len() != lm_b.len() {
            bail!(
                "{} landmarks on A but {} on B: they come in pairs",
                lm_a.len(),
                lm_b.len()
            );
        }
        for (lm, mesh, what) in [(lm_a, &a, "A"), (lm_b, &b, "B")] {
            if let Some(&v) = lm.iter().find(|&&v| v as usize >= mesh.n_vertices()) {
                bail!(
                    "landmark {v} is not a vertex of {what} ({} vertices)",
                    mesh.n_vertices()
                );
            }
        }
        let nn = match params.nn {
            0 => crate::nn::NnSearch::Exact,
            1 => crate::nn::NnSearch::Approx,
            k => bail!("nearest-neighbour kind {k}: 0 exact or 1 approximate"),
        };
        let settings = crate::matching::run::MatchSettings {
            nn,
            seed: params.seed,
            ..Default::default()
        };
        let landmarks = crate::matching::landmarks::Landmarks {
            source: lm_a.to_vec(),
            target: lm_b.to_vec(),
        };
        use crate::matching::method::{Fmaps, Scalable, Zoomout};
        let pair = (&a, &b);
        match params.method {
            0 => match_with(&Fmaps, pair, &landmarks, &settings),
            1 => match_with(&Zoomout, pair, &landmarks, &settings),
            2 => match_with(&Scalable, pair, &landmarks, &settings),
            m => bail!("matching method {m}: 0 FMaps, 1 ZoomOut or 2 Scalable FMaps"),
        }
    })
}

/// Forwards the build's "shapes" stage to the C++ callback, one call at a time; the first
/// exception the callback throws is kept and ends the build with an error.
struct Forward<'a> {
    sink: &'a ffi::ProgressSink,
    state: Mutex<(usize, usize, Option<String>)>,
}

// SAFETY: the sink is only called while `state` is locked, so never from two threads at
// once; the C++ object outlives the build (it is borrowed for the whole call).
unsafe impl Sync for Forward<'_> {}

impl Observer for Forward<'_> {
    fn begin(&self, stage: &str, total: usize) {
        if stage == "shapes" {
            let mut s = self.state.lock().unwrap_or_else(|e| e.into_inner());
            s.1 = total;
        }
    }

    fn advance(&self, stage: &str, item: &str) {
        if stage != "shapes" {
            return;
        }
        let mut s = self.state.lock().unwrap_or_else(|e| e.into_inner());
        s.0 += 1;
        if s.2.is_none() {
            if let Err(e) = self.sink.report(s.0, s.1, item) {
                s.2 = Some(e.what().to_string());
            }
        }
    }
}

fn build_dataset(
    input: &str,
    output: &str,
    options: &ffi::BuildOptions,
    progress: &ffi::ProgressSink,
) -> Result<ffi::BuildSummary, String> {
    guarded("build_dataset", || {
        let regex = |what: &str, r: &str| -> Result<Option<regex_lite::Regex>> {
            if r.is_empty() {
                return Ok(None);
            }
            regex_lite::Regex::new(r)
                .map(Some)
                .map_err(|e| anyhow!("{what} {r:?} is not a regular expression: {e}"))
        };
        let track: crate::track::Track = match options.track.as_str() {
            "" => Default::default(),
            t => t.parse().map_err(|e: String| anyhow!("track: {e}"))?,
        };
        let base = params_from_ffi(&options.params)?;
        track
            .check_params(&base)
            .map_err(|e| anyhow!("track: {e}"))?;
        let opts = crate::build::BuildOptions {
            params: track.params(&base),
            track,
            jobs: if options.jobs == 0 {
                std::thread::available_parallelism().map_or(1, |n| n.get())
            } else {
                options.jobs
            },
            only: regex("only", &options.only)?,
            class_regex: regex("class_regex", &options.class_regex)?,
            pairs: options.pairs,
            vts: (!options.vts.is_empty()).then(|| options.vts.clone().into()),
            shard: None,
        };
        let forward = Forward {
            sink: progress,
            state: Mutex::new((0, 0, None)),
        };
        let report = crate::build::build(Path::new(input), Path::new(output), &opts, &forward)?;
        if let Some(e) = forward
            .state
            .into_inner()
            .unwrap_or_else(|e| e.into_inner())
            .2
        {
            bail!("the progress callback threw: {e}");
        }
        let m = &report.manifest;
        Ok(ffi::BuildSummary {
            shapes: m.shapes.len(),
            built: report.built,
            reused: report.reused,
            pairs: m.pairs.len(),
            failures: m
                .failures
                .iter()
                .map(|f| format!("{}: {}", f.name, f.error))
                .collect(),
        })
    })
}
