#include "taco/cpp/bridge/flann_bridge.h"

#include "taco/cpp/bridge/common.h"
#include "taco/src/ffi/flann.rs.h"

namespace taco::ffi {

std::unique_ptr<KdTree> kd_tree_new(rust::Slice<const double> points) {
  return plain::make_kd_tree(as_points(points));
}

NearestOut kd_tree_nearest(const KdTree& tree, rust::Slice<const double> queries) {
  plain::NearestResult r = tree.nearest(as_points(queries));
  NearestOut out;
  out.index = to_rust(r.index);
  out.sq_dist = to_rust(r.sq_dist);
  return out;
}

rust::Vec<std::uint32_t> kd_tree_k_nearest(const KdTree& tree, rust::Slice<const double> queries,
                                           std::size_t k) {
  return to_rust(tree.k_nearest(as_points(queries), k));
}

namespace {
plain::RowPoints as_rows(rust::Slice<const double> x, std::size_t dim) {
  if (dim == 0 || x.size() % dim != 0)
    throw std::runtime_error("point array length is not a multiple of the dimension");
  return {x.data(), x.size() / dim, dim};
}
}  // namespace

std::unique_ptr<NdIndex> nd_index_new(rust::Slice<const double> points, std::size_t dim,
                                      std::uint8_t search, std::uint32_t seed) {
  if (search > 1) throw std::runtime_error("unknown search kind");
  return plain::make_nd_index(as_rows(points, dim), static_cast<plain::NdSearch>(search), seed);
}

NdNearestOut nd_index_nearest(const NdIndex& index, rust::Slice<const double> queries) {
  // The index checks the dimension; queries are whole rows of it.
  plain::NdNearest r = index.nearest(as_rows(queries, index.dim()));
  NdNearestOut out;
  out.first = to_rust(r.first);
  out.first_sq_dist = to_rust(r.first_sq_dist);
  out.second = to_rust(r.second);
  out.second_sq_dist = to_rust(r.second_sq_dist);
  out.evaluations = r.evaluations;
  return out;
}

rust::String flann_version() { return plain::flann_version(); }

}  // namespace taco::ffi
