#pragma once
#include <memory>

#include "rust/cxx.h"
#include "taco/plain.h"

namespace taco::ffi {
using KdTree = taco::plain::KdTree;
struct NearestOut;
std::unique_ptr<KdTree> kd_tree_new(rust::Slice<const double> points);
NearestOut kd_tree_nearest(const KdTree& tree, rust::Slice<const double> queries);
rust::String flann_version();
}  // namespace taco::ffi
