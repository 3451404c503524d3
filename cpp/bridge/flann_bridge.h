#pragma once
#include <memory>

#include "rust/cxx.h"
#include "taco/plain.h"

namespace taco::ffi {
using KdTree = taco::plain::KdTree;
struct NearestOut;
std::unique_ptr<KdTree> kd_tree_new(rust::Slice<const double> points);
NearestOut kd_tree_nearest(const KdTree& tree, rust::Slice<const double> queries);
rust::Vec<std::uint32_t> kd_tree_k_nearest(const KdTree& tree, rust::Slice<const double> queries,
                                           std::size_t k);
rust::String flann_version();

using NdIndex = taco::plain::NdIndex;
struct NdNearestOut;
std::unique_ptr<NdIndex> nd_index_new(rust::Slice<const double> points, std::size_t dim,
                                      std::uint8_t search, std::uint32_t seed);
NdNearestOut nd_index_nearest(const NdIndex& index, rust::Slice<const double> queries);
}  // namespace taco::ffi
