// Exact point-to-triangle distances with CGAL's AABB tree.
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>

#include <stdexcept>
#include <vector>

#include "taco/plain.h"

namespace taco::plain {
namespace {

using Kernel = CGAL::Simple_cartesian<double>;
using Point = Kernel::Point_3;
using Triangle = Kernel::Triangle_3;
using Iterator = std::vector<Triangle>::const_iterator;
using Primitive = CGAL::AABB_triangle_primitive<Kernel, Iterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;

class CgalTriangleTree final : public TriangleTree {
 public:
  CgalTriangleTree(const Points& points, const Triangles& tris) {
    auto p = [&](std::uint32_t v) {
      if (v >= points.n) throw std::runtime_error("triangle index out of range");
      return Point(points.xyz[3 * v], points.xyz[3 * v + 1], points.xyz[3 * v + 2]);
    };
    triangles_.reserve(tris.n);
    for (std::size_t t = 0; t < tris.n; ++t)
      triangles_.emplace_back(p(tris.idx[3 * t]), p(tris.idx[3 * t + 1]), p(tris.idx[3 * t + 2]));
    tree_.insert(triangles_.cbegin(), triangles_.cend());
    tree_.build();
    // Build the internal search tree now: building it lazily inside a const query is not
    // thread-safe, and queries run from several threads.
    tree_.accelerate_distance_queries();
  }

  ClosestResult closest(const Points& queries) const override {
    ClosestResult out;
    out.sq_dist.resize(queries.n);
    out.closest.resize(3 * queries.n);
    out.triangle.resize(queries.n);
    for (std::size_t i = 0; i < queries.n; ++i) {
      const Point q(queries.xyz[3 * i], queries.xyz[3 * i + 1], queries.xyz[3 * i + 2]);
      const auto hit = tree_.closest_point_and_primitive(q);
      out.sq_dist[i] = CGAL::squared_distance(q, hit.first);
      out.closest[3 * i] = hit.first.x();
      out.closest[3 * i + 1] = hit.first.y();
      out.closest[3 * i + 2] = hit.first.z();
      out.triangle[i] = static_cast<std::uint32_t>(hit.second - triangles_.cbegin());
    }
    return out;
  }

 private:
  std::vector<Triangle> triangles_;
  Tree tree_;
};

}  // namespace

std::unique_ptr<TriangleTree> make_triangle_tree(const Points& points, const Triangles& tris) {
  if (tris.n == 0) throw std::runtime_error("AABB tree over an empty triangle set");
  return std::make_unique<CgalTriangleTree>(points, tris);
}

}  // namespace taco::plain
