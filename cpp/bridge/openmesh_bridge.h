#pragma once
#include "rust/cxx.h"

namespace taco::ffi {
struct Ls3In;
struct QecdIn;
struct MeshOut;
struct QecdOut;
MeshOut ls3_loop(rust::Slice<const double> positions, rust::Slice<const std::uint32_t> triangles,
                 const Ls3In& params);
QecdOut qecd(rust::Slice<const double> positions, rust::Slice<const std::uint32_t> triangles,
             const QecdIn& params);
rust::String openmesh_version();
}  // namespace taco::ffi
