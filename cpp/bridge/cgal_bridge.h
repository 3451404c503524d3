#pragma once
#include <memory>

#include "rust/cxx.h"
#include "taco/plain.h"

namespace taco::ffi {
using TriangleTree = taco::plain::TriangleTree;
struct SurfaceOut;
struct ClosestOut;
SurfaceOut surface_report(rust::Slice<const double> points, rust::Slice<const std::uint32_t> triangles);
std::unique_ptr<TriangleTree> triangle_tree_new(rust::Slice<const double> points,
                                                rust::Slice<const std::uint32_t> triangles);
ClosestOut triangle_tree_closest(const TriangleTree& tree, rust::Slice<const double> queries);
rust::Vec<double> exact_geodesic_distances(rust::Slice<const double> points,
                                           rust::Slice<const std::uint32_t> triangles,
                                           rust::Slice<const std::uint32_t> sources);
rust::String cgal_version();
}  // namespace taco::ffi
