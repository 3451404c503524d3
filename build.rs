//! Builds the C++ side: the heavy library code in `cpp/` through CMake (static library
//! `taco_cpp`), and the thin cxx adapters in `cpp/bridge/` through cxx-build.
//! Everything comes from Debian 12 packages; nothing is downloaded or vendored.

use std::path::Path;
use std::process::{exit, Command};

/// (file that must exist, Debian package that provides it)
const REQUIRED: &[(&str, &str)] = &[
    (
        "/usr/include/OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh",
        "libopenmesh-dev",
    ),
    ("/usr/include/CGAL/version.h", "libcgal-dev"),
    ("/usr/include/flann/flann.hpp", "libflann-dev"),
    ("/usr/include/lz4.h", "liblz4-dev"),
    ("/usr/include/eigen3/Eigen/Dense", "libeigen3-dev"),
    ("/usr/include/boost/version.hpp", "libboost-dev"),
    ("/usr/include/x86_64-linux-gnu/gmp.h", "libgmp-dev"),
    ("/usr/include/mpfr.h", "libmpfr-dev"),
    (
        "/usr/include/Spectra/SymGEigsShiftSolver.h",
        "libspectra-dev",
    ),
];

const BRIDGES: &[&str] = &[
    "src/ffi/flann.rs",
    "src/ffi/cgal.rs",
    "src/ffi/openmesh.rs",
    "src/ffi/spectra.rs",
    "src/ffi/cholmod.rs",
    "src/capi.rs",
];

/// What the source fingerprint covers (recursively for folders).
const SOURCES: &[&str] = &["src", "cpp", "build.rs", "Cargo.toml", "Cargo.lock"];

fn main() {
    check_system_packages();
    println!("cargo:rustc-env=TACO_SOURCE_DIGEST={}", source_digest());

    let native = if std::env::var_os("TACO_PORTABLE").is_some() {
        "OFF"
    } else {
        "ON"
    };
    println!("cargo:rerun-if-env-changed=TACO_PORTABLE");
    println!("cargo:rerun-if-env-changed=CXX");
    println!(
        "cargo:rustc-env=TACO_CPP_TARGET={}",
        cpp_target(native == "ON")
    );
    let dst = cmake::Config::new("cpp")
        .profile("Release")
        .define("TACO_NATIVE", native)
        .build();
    let mut bridge = cxx_build::bridges(BRIDGES);
    bridge
        .files([
            "cpp/bridge/flann_bridge.cc",
            "cpp/bridge/cgal_bridge.cc",
            "cpp/bridge/openmesh_bridge.cc",
            "cpp/bridge/spectra_bridge.cc",
            "cpp/bridge/cholmod_bridge.cc",
        ])
        .include("cpp/include")
        .include("cpp/api")
        .std("c++17")
        .opt_level(2)
        .compile("taco_bridge");

    // Order matters for static linking: the adapters (taco_bridge) come first and need
    // taco_cpp, which needs the system libraries.
    println!("cargo:rustc-link-search=native={}/lib", dst.display());
    println!("cargo:rustc-link-lib=static=taco_cpp");
    println!("cargo:rustc-link-lib=OpenMeshCore");
    println!("cargo:rustc-link-lib=lz4");
    println!("cargo:rustc-link-lib=gmp");
    println!("cargo:rustc-link-lib=mpfr");
    println!("cargo:rustc-link-lib=cholmod");
    println!("cargo:rustc-link-lib=stdc++");

    for s in SOURCES {
        println!("cargo:rerun-if-changed={s}");
    }
}

/// sha256 over the path and bytes of every source file, in path order: the code that
/// produces a build's outputs (see `Versions::source`).
fn source_digest() -> String {
    use sha2::{Digest, Sha256};
    fn walk(p: &Path, acc: &mut Vec<std::path::PathBuf>) {
        if p.is_dir() {
            for e in std::fs::read_dir(p)
                .expect("readable source folder")
                .flatten()
            {
                walk(&e.path(), acc);
            }
        } else if p.is_file() {
            acc.push(p.to_path_buf());
        }
    }
    let mut files = Vec::new();
    for s in SOURCES {
        walk(Path::new(s), &mut files);
    }
    files.sort();
    let mut h = Sha256::new();
    for f in files {
        let bytes = std::fs::read(&f).expect("readable source file");
        h.update(f.to_string_lossy().as_bytes());
        h.update((bytes.len() as u64).to_le_bytes());
        h.update(&bytes);
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// The instruction set the eigensolver's C++ is compiled for: `portable`, or `native`
/// with the `-march` and ISA flags that `-march=native` expands to on this machine (they
/// choose Eigen's kernels and where a multiply and an add fuse, hence the results' last
/// bits, so they belong to the fingerprint that keys cached results).
fn cpp_target(native: bool) -> String {
    if !native {
        return "portable".to_string();
    }
    let cxx = std::env::var("CXX").unwrap_or_else(|_| "c++".to_string());
    let expanded = Command::new(&cxx)
        .args(["-march=native", "-E", "-v", "-x", "c++", "/dev/null"])
        .output();
    let flags: Option<Vec<String>> = expanded.ok().and_then(|o| {
        let log = String::from_utf8_lossy(&o.stderr).into_owned();
        let line = log
            .lines()
            .find(|l| l.contains("cc1") && l.contains(" -march="))?;
        Some(
            line.split_whitespace()
                .filter(|t| t.starts_with("-m") && !t.starts_with("-mtune="))
                .map(str::to_string)
                .collect(),
        )
    });
    match flags {
        Some(f) if !f.is_empty() => format!("native {}", f.join(" ")),
        _ => format!("native (unknown: `{cxx} -march=native -E -v` named no flags)"),
    }
}

/// Stops the build with one line naming the Debian package to install.
fn check_system_packages() {
    if Command::new("cmake").arg("--version").output().is_err() {
        fail("cmake");
    }
    for (file, package) in REQUIRED {
        if !Path::new(file).exists() {
            fail(package);
        }
    }
}

fn fail(package: &str) -> ! {
    eprintln!(
        "error: Debian package `{package}` is missing: run `apt-get install {package}` \
         (or the README's quick-start command)"
    );
    exit(1);
}
