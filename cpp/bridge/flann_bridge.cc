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

rust::String flann_version() { return plain::flann_version(); }

}  // namespace taco::ffi
