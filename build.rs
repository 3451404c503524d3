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
];

const BRIDGES: &[&str] = &["src/ffi/flann.rs", "src/ffi/cgal.rs", "src/ffi/openmesh.rs"];

fn main() {
    check_system_packages();

    let dst = cmake::Config::new("cpp").profile("Release").build();
    let mut bridge = cxx_build::bridges(BRIDGES);
    bridge
        .files([
            "cpp/bridge/flann_bridge.cc",
            "cpp/bridge/cgal_bridge.cc",
            "cpp/bridge/openmesh_bridge.cc",
        ])
        .include("cpp/include")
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
    println!("cargo:rustc-link-lib=stdc++");

    println!("cargo:rerun-if-changed=cpp");
    for b in BRIDGES {
        println!("cargo:rerun-if-changed={b}");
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
