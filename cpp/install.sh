#!/usr/bin/env bash
# Installs taco's C++ API into PREFIX (relocatable):
#   PREFIX/lib/libtaco.a, PREFIX/include/taco/{taco,bridge,progress,eigen}.h,
#   PREFIX/include/rust/cxx.h, PREFIX/lib/cmake/taco/tacoConfig{,Version}.cmake,
#   PREFIX/lib/pkgconfig/taco.pc
# Usage: bash cpp/install.sh PREFIX     (CARGO_TARGET_DIR is honoured)
set -euo pipefail
if [ $# -ne 1 ]; then
  echo "usage: bash cpp/install.sh PREFIX" >&2
  exit 2
fi
root=$(cd "$(dirname "$0")/.." && pwd)
prefix=$(realpath -m "$1")
# Absolute, so that cxx-build links the generated headers under target/cxxbridge/.
target=$(realpath -m "${CARGO_TARGET_DIR:-$root/target}")
version=$(sed -n 's/^version = "\(.*\)"/\1/p' "$root/Cargo.toml" | head -n 1)
CARGO_TARGET_DIR=$target cargo build --release --lib --locked --manifest-path "$root/Cargo.toml"
cmake -S "$root/cpp/api" -B "$target/cpp-api" -DCMAKE_INSTALL_PREFIX="$prefix" \
  -DTACO_CARGO_TARGET_DIR="$target" -DTACO_VERSION="$version" > /dev/null
cmake --install "$target/cpp-api" > /dev/null
# The Rust standard library comes with debug info; consumers do not need it.
strip --strip-debug "$prefix/lib/libtaco.a"
echo "taco $version installed in $prefix"
