//! The C++ API as a lab uses it: `bash cpp/install.sh PREFIX` into a temporary prefix,
//! then `examples/cpp` built from a clean folder with `find_package(taco)` and with plain
//! `g++ $(pkg-config --cflags --libs taco)`, both warning-free under -Wall -Wextra, their
//! output checked against `taco remesh` and `taco eval` on wolf0; then a C++ program that
//! exercises errors (malformed file, NaN parameter), the other entry points, the Eigen
//! adapter and the build with its progress callback.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{run_ok, taco};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// Installs the API once; the prefix is moved after installation (it must be relocatable).
fn install(dir: &Path) -> PathBuf {
    let staged = dir.join("staged");
    run_ok(
        Command::new("bash")
            .arg(Path::new(ROOT).join("cpp/install.sh"))
            .arg(&staged),
    );
    let prefix = dir.join("prefix");
    std::fs::rename(&staged, &prefix).unwrap();
    for f in [
        "lib/libtaco.a",
        "include/taco/taco.h",
        "include/taco/bridge.h",
        "include/taco/eigen.h",
        "include/rust/cxx.h",
        "lib/cmake/taco/tacoConfig.cmake",
        "lib/cmake/taco/tacoConfigVersion.cmake",
        "lib/pkgconfig/taco.pc",
    ] {
        assert!(prefix.join(f).is_file(), "{f} not installed");
    }
    prefix
}

fn pkg_config(prefix: &Path) -> Vec<String> {
    let out = run_ok(
        Command::new("pkg-config")
            .args(["--cflags", "--libs", "taco"])
            .env("PKG_CONFIG_PATH", prefix.join("lib/pkgconfig")),
    );
    String::from_utf8(out.stdout)
        .unwrap()
        .split_whitespace()
        .map(String::from)
        .collect()
}

/// g++ -std=c++17 -Wall -Wextra -Werror SOURCE EXTRA… -o OUT $(pkg-config …).
fn gxx(source: &Path, out: &Path, prefix: &Path, extra: &[&str]) {
    let o = run_ok(
        Command::new("g++")
            .args(["-std=c++17", "-Wall", "-Wextra", "-Werror"])
            .arg(source)
            .args(extra)
            .arg("-o")
            .arg(out)
            .args(pkg_config(prefix)),
    );
    assert!(
        o.stderr.is_empty(),
        "g++ warned: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

fn stdout_of(cmd: &mut Command) -> String {
    String::from_utf8(run_ok(cmd).stdout).unwrap()
}

/// `taco eval`'s hausdorff_rel_diag of wolf0, at full precision (its cache entry; the CSV
/// rounds to 10 significant digits).
fn cli_hausdorff(dir: &Path, tosca: &Path) -> f64 {
    let out = dir.join("build");
    common::build_ok(tosca, &out, &["--only", "^wolf0$"]);
    run_ok(
        taco()
            .arg("-q")
            .arg("eval")
            .arg(&out)
            .args(["--metrics", "distances"]),
    );
    let entry: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("cache/distances/wolf0.json")).unwrap())
            .unwrap();
    let csv = std::fs::read_to_string(out.join("report/quality.csv")).unwrap();
    let h = entry["value"]["hausdorff_rel_diag"].as_f64().unwrap();
    assert!(
        csv.contains(&format!("{:.6e}", h)[..6]),
        "the cache entry is the report's value"
    );
    h
}

#[test]
fn installed_package_builds_consumers_that_match_the_command_line() {
    let Some(tosca) = common::tosca_dir() else {
        return;
    };
    let wolf0 = tosca.join("wolf0.off.gz");
    let dir = tempfile::tempdir().unwrap();
    let prefix = install(dir.path());

    // CMake consumer from a clean folder.
    let build = dir.path().join("cmake-build");
    let configure = run_ok(
        Command::new("cmake")
            .arg("-S")
            .arg(Path::new(ROOT).join("examples/cpp"))
            .arg("-B")
            .arg(&build)
            .arg(format!("-DCMAKE_PREFIX_PATH={}", prefix.display())),
    );
    assert!(configure.status.success());
    let compiled = run_ok(Command::new("cmake").arg("--build").arg(&build));
    let log = String::from_utf8_lossy(&compiled.stdout).to_string()
        + &String::from_utf8_lossy(&compiled.stderr);
    assert!(
        !log.contains("warning"),
        "the consumer compiles with warnings:\n{log}"
    );

    // The same main.cpp through pkg-config.
    let plain = dir.path().join("remesh_stats_pc");
    gxx(
        &Path::new(ROOT).join("examples/cpp/main.cpp"),
        &plain,
        &prefix,
        &[],
    );

    let cli_remesh = dir.path().join("cli.off");
    run_ok(
        taco()
            .arg("-q")
            .arg("remesh")
            .arg(&wolf0)
            .arg("-o")
            .arg(&cli_remesh),
    );
    let cli = taco::io::read_mesh(&cli_remesh).unwrap();
    let hausdorff = cli_hausdorff(dir.path(), &tosca);
    for (i, exe) in [build.join("remesh_stats"), plain].iter().enumerate() {
        let written = dir.path().join(format!("cpp{i}.off"));
        let line = stdout_of(Command::new(exe).arg(&wolf0).arg(&written));
        let f: Vec<&str> = line.split_whitespace().collect();
        assert_eq!(
            f[..10],
            [
                "vertices",
                "4344",
                "faces",
                "8684",
                "remesh_vertices",
                &cli.n_vertices().to_string(),
                "remesh_faces",
                &cli.n_faces().to_string(),
                "hausdorff",
                f[9]
            ],
            "{line}"
        );
        let h: f64 = f[9].parse().unwrap();
        assert!(
            (h - hausdorff).abs() <= 1e-12 * hausdorff,
            "{exe:?}: Hausdorff {h} vs taco eval's {hausdorff}"
        );
        assert_eq!(
            std::fs::read(&written).unwrap(),
            std::fs::read(&cli_remesh).unwrap(),
            "the C++ remesh differs from `taco remesh`'s"
        );
    }

    // Errors and the other entry points, from C++ (the Eigen adapter included).
    let program = dir.path().join("api_checks.cpp");
    std::fs::write(&program, API_CHECKS).unwrap();
    let exe = dir.path().join("api_checks");
    gxx(&program, &exe, &prefix, &["-I/usr/include/eigen3"]);
    let malformed = dir.path().join("bad.off");
    std::fs::write(&malformed, "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n").unwrap();
    let input = dir.path().join("wolves");
    std::fs::create_dir(&input).unwrap();
    for n in ["wolf0", "wolf1"] {
        std::os::unix::fs::symlink(
            tosca.join(format!("{n}.off.gz")),
            input.join(format!("{n}.off.gz")),
        )
        .unwrap();
    }
    let out = stdout_of(
        Command::new(&exe)
            .arg(&wolf0)
            .arg(&malformed)
            .arg(&input)
            .arg(dir.path().join("wolves-build")),
    );
    let expect = [
        format!(
            "read error: {}:6: face 0: vertex index 7 out of range (0..3)",
            malformed.display()
        ),
        "nan error: remesh parameter quality_threshold: NaN is not a finite number".to_string(),
        "index error: mesh: triangle 0 uses vertex 9, but there are 3 vertices".to_string(),
        "strong: 2 iterations at 0.0015".to_string(),
        "surface: manifold 1 components 1 boundary_loops 0 genus 0".to_string(),
        "compose: identity 1 shared_edge_ratio 1".to_string(),
        "eigen: k 5 lambda0 0 lambda1>0 1 orthonormal 1".to_string(),
        "geodesics: source 0 zero 1 max>0 1".to_string(),
        "match: fmaps identity>90% 1 zoomout identity>99% 1".to_string(),
        "eigen.h: V 4344 F 8684 to_orig 4344".to_string(),
        "build: shapes 2 built 2 pairs 2 progress 2 of 2 failures 0".to_string(),
        "throwing callback: the progress callback threw: stop here".to_string(),
        format!(
            "bad track: track: unknown track 'noisy': the tracks are {}",
            taco::track::TRACKS
        ),
    ];
    let mut lines: Vec<&str> = out.lines().collect();
    // The values, to the bit: λ₁…λ₄ as `taco spectrum` prints them, the distances from
    // vertex 0 to vertices 1, 2000 and 4343 and their maximum as `taco geodesics`'s.
    let values = lines.remove(8);
    let numbers = |text: &str| -> Vec<f64> {
        text.split_whitespace()
            .filter_map(|w| w.parse().ok())
            .collect()
    };
    let spectrum = stdout_of(taco().arg("spectrum").arg(&wolf0).args(["-k", "5"]));
    let distances = numbers(&stdout_of(
        taco().arg("geodesics").arg(&wolf0).args(["--from", "0"]),
    ));
    assert_eq!(distances.len(), 4344);
    let max = distances.iter().copied().fold(0.0, f64::max);
    let mut cli = numbers(&spectrum)[1..5].to_vec();
    cli.extend([distances[1], distances[2000], distances[4343], max]);
    assert_eq!(numbers(values), cli, "{values}");
    assert_eq!(lines, expect.iter().map(String::as_str).collect::<Vec<_>>());
}

/// A C++ program over the rest of the API; prints one line per check.
const API_CHECKS: &str = r#"
#include <taco/eigen.h>
#include <taco/taco.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>

int main(int argc, char** argv) {
  if (argc != 5) return 2;
  const taco::Mesh wolf = taco::read_mesh(argv[1]);
  try {
    taco::read_mesh(argv[2]);
  } catch (const rust::Error& e) {
    std::printf("read error: %s\n", e.what());
  }
  try {
    taco::RemeshParams p;
    p.quality_threshold = std::nan("");
    taco::remesh(wolf, p);
  } catch (const rust::Error& e) {
    std::printf("nan error: %s\n", e.what());
  }
  try {
    taco::Mesh bad{{0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 1, 9}};
    taco::surface_report(bad);
  } catch (const rust::Error& e) {
    std::printf("index error: %s\n", e.what());
  }
  const taco::RemeshParams strong = taco::RemeshParams::strong();
  std::printf("strong: %u iterations at %g\n", strong.ls3_iterations, strong.ls3_threshold);
  const taco::SurfaceReport s = taco::surface_report(wolf);
  std::printf("surface: manifold %d components %zu boundary_loops %zu genus %lld\n", s.manifold, s.components,
              s.boundary_loops,
              static_cast<long long>(s.genus.value_or(-1)));
  std::vector<std::uint32_t> identity(wolf.vertices());
  for (std::uint32_t i = 0; i < identity.size(); ++i) identity[i] = i;
  const std::vector<std::uint32_t> c = taco::compose(identity, identity, wolf.vertices());
  std::printf("compose: identity %d shared_edge_ratio %g\n", c == identity,
              taco::shared_edge_ratio(wolf, identity, wolf));
  const taco::Eigenpairs e = taco::eigenpairs(wolf, 5);
  double gram = 0;  // (phi_1, phi_1)_M at unit area
  for (std::size_t v = 0; v < wolf.vertices(); ++v) gram += e.mass[v] * e.vectors[5 * v + 1] * e.vectors[5 * v + 1];
  std::printf("eigen: k %zu lambda0 %g lambda1>0 %d orthonormal %d\n", e.values.size(), e.values[0],
              e.values[1] > 0, std::abs(gram - 1) < 1e-8);
  const std::vector<double> d = taco::geodesic_distances(wolf, {0});
  double dmax = 0;
  for (double x : d) dmax = std::max(dmax, x);
  std::printf("geodesics: source 0 zero %d max>0 %d\n", d.size() == wolf.vertices() && d[0] == 0.0, dmax > 0);
  std::printf("values: eigen %.17g %.17g %.17g %.17g geodesics %.17g %.17g %.17g %.17g\n", e.values[1], e.values[2],
              e.values[3], e.values[4], d[1], d[2000], d[4343], dmax);
  taco::MatchParams mp;
  mp.landmarks_a = mp.landmarks_b = {0, 1000, 2000, 3000, 4000};
  std::size_t fixed[2] = {0, 0};
  for (int m = 0; m < 2; ++m) {
    mp.method = m == 0 ? taco::Method::fmaps : taco::Method::zoomout;
    const std::vector<std::uint32_t> t = taco::match_shapes(wolf, wolf, mp);
    for (std::size_t v = 0; v < t.size(); ++v) fixed[m] += t[v] == v;
  }
  std::printf("match: fmaps identity>90%% %d zoomout identity>99%% %d\n", fixed[0] * 10 > 9 * wolf.vertices(),
              fixed[1] * 100 > 99 * wolf.vertices());
  Eigen::MatrixXd V, V2;
  Eigen::MatrixXi F, F2;
  taco::read_mesh(argv[1], V, F);
  taco::remesh(V, F, V2, F2);
  Eigen::VectorXi to_orig, from_orig;
  taco::nearest_maps(V, V2, to_orig, from_orig);
  std::printf("eigen.h: V %lld F %lld to_orig %lld\n", static_cast<long long>(V2.rows()),
              static_cast<long long>(F2.rows()), static_cast<long long>(to_orig.size()));
  std::size_t calls = 0, last_done = 0, last_total = 0;
  taco::BuildOptions options;
  options.jobs = 1;
  const taco::BuildSummary b = taco::build_dataset(argv[3], argv[4], options,
      [&](std::size_t done, std::size_t total, const std::string&) {
        ++calls;
        last_done = done;
        last_total = total;
      });
  std::printf("build: shapes %zu built %zu pairs %zu progress %zu of %zu failures %zu\n", b.shapes, b.built,
              b.pairs, last_done, last_total, b.failures.size());
  try {
    taco::build_dataset(argv[3], std::string(argv[4]) + "-again", options,
                        [](std::size_t, std::size_t, const std::string&) { throw std::runtime_error("stop here"); });
  } catch (const rust::Error& e) {
    std::printf("throwing callback: %s\n", e.what());
  }
  options.track = "noisy";
  try {
    taco::build_dataset(argv[3], std::string(argv[4]) + "-track", options);
  } catch (const rust::Error& e) {
    std::printf("bad track: %s\n", e.what());
  }
  return calls == 2 ? 0 : 1;
}
"#;
