//! Shared by the integration tests: where the TOSCA data and MeshLab references live.
#![allow(dead_code)]

pub mod golden;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use taco::io::read_mesh;
use taco::Mesh;

/// `../shared` next to the repository (override with `TACO_SHARED`).
pub fn shared() -> PathBuf {
    std::env::var_os("TACO_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared"))
}

/// A file under `../shared`, or `None` (test skipped) when it is missing outside CI.
/// Under `CI=true` a missing file fails the test loudly.
pub fn shared_file(rel: &str) -> Option<PathBuf> {
    let p = shared().join(rel);
    if p.exists() {
        return Some(p);
    }
    if std::env::var("CI").is_ok_and(|v| v == "true") {
        panic!(
            "{} is missing: CI must provide ../shared (set TACO_SHARED)",
            p.display()
        );
    }
    skipped(&format!("{} not found", p.display()));
    None
}

/// Says on the terminal that a test is skipped, past the harness's capture (`eprintln!` of
/// a passing test is never shown): a skipped test is visible, not a silent pass.
pub fn skipped(why: &str) {
    use std::io::Write;
    let name = std::thread::current()
        .name()
        .unwrap_or("a test")
        .to_string();
    let _ = writeln!(std::io::stderr(), "SKIPPED {name}: {why}");
}

/// Whether this run is CI's (`CI=true`), where nothing may be skipped.
pub fn in_ci() -> bool {
    std::env::var("CI").is_ok_and(|v| v == "true")
}

pub fn tosca(name: &str) -> Option<Mesh> {
    shared_file(&format!("data/tosca/{name}.off.gz"))
        .map(|p| read_mesh(&p).expect("TOSCA mesh reads"))
}

pub fn reference(version: &str, file: &str) -> Option<Mesh> {
    shared_file(&format!("reference/meshlab-{version}/{file}"))
        .map(|p| read_mesh(&p).expect("reference reads"))
}

/// The folder of TOSCA meshes.
pub fn tosca_dir() -> Option<PathBuf> {
    shared_file("data/tosca")
}

/// The `taco` binary under test.
pub fn taco() -> Command {
    Command::new(env!("CARGO_BIN_EXE_taco"))
}

/// Runs a command that must succeed (its stderr shown otherwise).
pub fn run_ok(cmd: &mut Command) -> Output {
    let out = cmd.output().expect("command starts");
    assert!(
        out.status.success(),
        "{:?} failed: {}",
        cmd,
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// `taco -q build INPUT -o OUT EXTRA…`.
pub fn build(input: &Path, out: &Path, extra: &[&str]) -> Output {
    taco()
        .arg("-q")
        .arg("build")
        .arg(input)
        .arg("-o")
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

/// [`build`] that must succeed (exit 0: every shape built): the baseline of a comparison.
pub fn build_ok(input: &Path, out: &Path, extra: &[&str]) -> Output {
    let o = build(input, out, extra);
    assert_eq!(
        o.status.code(),
        Some(0),
        "taco build {} -o {}: {}",
        input.display(),
        out.display(),
        stderr(&o)
    );
    o
}

/// Every file under `dir` (relative path → bytes), the manifest aside.
pub fn tree(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    fn walk(root: &Path, d: &Path, out: &mut BTreeMap<PathBuf, Vec<u8>>) {
        for e in std::fs::read_dir(d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(root, &p, out);
            } else if p.file_name().unwrap() != "manifest.json" {
                out.insert(
                    p.strip_prefix(root).unwrap().to_path_buf(),
                    std::fs::read(&p).unwrap(),
                );
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

/// The synthetic class written into a new folder `dir/in`.
pub fn finger_input(dir: &Path) -> PathBuf {
    let input = dir.join("in");
    std::fs::create_dir(&input).unwrap();
    write_finger_class(&input);
    input
}

/// Writes the synthetic articulated class (finger0 … finger4, one connectivity) into `dir`.
pub fn write_finger_class(dir: &Path) -> Vec<(String, Mesh)> {
    let class = taco::synth::finger_class();
    for (name, mesh) in &class {
        taco::io::write_mesh(&dir.join(format!("{name}.off")), mesh).unwrap();
    }
    class
}

/// A file of one whole number per line (a map, a `.vts` file).
pub fn read_map(p: &Path) -> Vec<u32> {
    std::fs::read_to_string(p)
        .unwrap_or_else(|e| panic!("{}: {e}", p.display()))
        .lines()
        .map(|l| l.parse().unwrap())
        .collect()
}

/// stderr of a finished command, as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Reference eigenvalues (17 digits) of `reference/spectral/FILE`: (name, mesh) → λ₀…λ₁₀₀.
pub fn reference_eigenvalues(file: &str) -> Option<BTreeMap<(String, String), Vec<f64>>> {
    let path = shared_file(&format!("reference/spectral/{file}"))?;
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let l0 = header.iter().position(|c| *c == "l0").unwrap();
    Some(
        lines
            .map(|l| {
                let f: Vec<&str> = l.split(',').collect();
                let v = f[l0..].iter().map(|x| x.parse().unwrap()).collect();
                ((f[0].to_string(), f[2].to_string()), v)
            })
            .collect(),
    )
}

/// A build's manifest without its timings (every `seconds` field), for comparing builds.
pub fn manifest_sans_timings(out: &Path) -> serde_json::Value {
    let mut v = serde_json::from_slice(&std::fs::read(out.join("manifest.json")).unwrap()).unwrap();
    strip_fields(&mut v, &["seconds"]);
    v
}

/// Removes, at any depth, every object field whose name contains one of `parts`.
pub fn strip_fields(v: &mut serde_json::Value, parts: &[&str]) {
    match v {
        serde_json::Value::Object(m) => {
            m.retain(|k, _| !parts.iter().any(|p| k.contains(p)));
            m.values_mut().for_each(|x| strip_fields(x, parts));
        }
        serde_json::Value::Array(a) => a.iter_mut().for_each(|x| strip_fields(x, parts)),
        _ => {}
    }
}

/// A build's files except manifest.json, the shards' parts and the Slurm scripts.
pub fn build_files(out: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut t = tree(out);
    t.retain(|p, _| !p.starts_with("manifest.d") && !p.starts_with("slurm"));
    t
}

/// wolf and centaur of TOSCA (9 shapes) linked into `dir/in`.
pub fn wolves_and_centaurs(dir: &Path) -> Option<PathBuf> {
    linked_tosca(dir, &["wolf", "centaur"])
}

/// The TOSCA shapes whose names start with one of `prefixes`, linked into `dir/in`.
pub fn linked_tosca(dir: &Path, prefixes: &[&str]) -> Option<PathBuf> {
    let tosca = tosca_dir()?;
    let input = dir.join("in");
    std::fs::create_dir(&input).unwrap();
    for e in std::fs::read_dir(&tosca).unwrap().flatten() {
        let name = e.file_name().to_string_lossy().to_string();
        if prefixes.iter().any(|p| name.starts_with(p)) {
            std::os::unix::fs::symlink(e.path(), input.join(&name)).unwrap();
        }
    }
    Some(input)
}

/// A figure's PNG, decoded: (width, height, RGB pixels row by row).
pub fn png_pixels(path: &Path) -> (u32, u32, Vec<[u8; 3]>) {
    let fail = |e: &dyn std::fmt::Display| -> ! { panic!("{}: {e}", path.display()) };
    let file = std::fs::File::open(path).unwrap_or_else(|e| fail(&e));
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .unwrap_or_else(|e| fail(&e));
    let mut buf = vec![0; reader.output_buffer_size()];
    let frame = reader.next_frame(&mut buf).unwrap_or_else(|e| fail(&e));
    assert_eq!(
        (frame.color_type, frame.bit_depth),
        (png::ColorType::Rgb, png::BitDepth::Eight),
        "{}: figures are 8-bit RGB",
        path.display()
    );
    let pixels = buf[..frame.buffer_size()]
        .chunks_exact(3)
        .map(|p| [p[0], p[1], p[2]])
        .collect();
    (frame.width, frame.height, pixels)
}

/// The bars of a bar chart with one class, in the report's bar colour (blue at 85 % on
/// white): the share of the image they cover and their mean x over the width.
pub fn single_bar(path: &Path) -> (f64, f64) {
    let (w, _, px) = png_pixels(path);
    let bar = [98.0, 132.0, 191.0];
    let near = |p: &[u8; 3]| (0..3).all(|k| (p[k] as f64 - bar[k]).abs() < 12.0);
    let xs: Vec<f64> = px
        .iter()
        .enumerate()
        .filter(|(_, p)| near(p))
        .map(|(i, _)| (i % w as usize) as f64)
        .collect();
    let mean_x = xs.iter().sum::<f64>() / xs.len().max(1) as f64;
    (xs.len() as f64 / px.len() as f64, mean_x / w as f64)
}

/// The shares of a PNG's pixels in the report's two series colours, whatever their
/// opacity: blue-ish (originals, TOSCA) and orange-ish (remeshes, TACO); grey axes, grid
/// lines and text count as neither.
pub fn series_shares(path: &Path) -> (f64, f64) {
    let (_, _, px) = png_pixels(path);
    let rgb = |p: &[u8; 3]| (p[0] as i32, p[1] as i32, p[2] as i32);
    let blue = px
        .iter()
        .filter(|p| matches!(rgb(p), (r, g, b) if b > r + 40 && b > g + 20))
        .count();
    let orange = px
        .iter()
        .filter(|p| matches!(rgb(p), (r, g, b) if r > b + 60 && r > g + 30))
        .count();
    let n = px.len() as f64;
    (blue as f64 / n, orange as f64 / n)
}

/// The y-axis tick labels of a plotters SVG (its right-aligned texts), top to bottom as
/// written.
pub fn svg_y_tick_labels(svg: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(svg).unwrap_or_else(|e| panic!("{}: {e}", svg.display()));
    text.split("<text ")
        .skip(1)
        .filter(|t| {
            t.split('>')
                .next()
                .is_some_and(|a| a.contains("text-anchor=\"end\""))
        })
        .filter_map(|t| t.split('>').nth(1))
        .map(|t| t.trim_end_matches("</text").trim().to_string())
        .collect()
}

/// Per vertex of `a`, the index of the vertex nearest to its mirror image across the plane
/// `x = mid` (brute force, for meshes of a few thousand vertices): a left–right swap.
pub fn mirrored(a: &Mesh, mid: f64) -> Vec<u32> {
    a.positions
        .iter()
        .map(|p| {
            let q = [2.0 * mid - p[0], p[1], p[2]];
            (0..a.n_vertices())
                .min_by(|&i, &j| {
                    let d = |k: usize| taco::mesh::dist(a.positions[k], q);
                    d(i).total_cmp(&d(j))
                })
                .unwrap() as u32
        })
        .collect()
}
