// Exact nearest neighbours with FLANN's single kd-tree (no approximation: KDTreeSingleIndex
// searches every leaf that could hold a closer point).
#include <flann/flann.hpp>

#include <algorithm>
#include <stdexcept>
#include <utility>

#include "taco/plain.h"

namespace taco::plain {
namespace {

using Dist = flann::L2_Simple<double>;  // squared Euclidean distance

class FlannKdTree final : public KdTree {
 public:
  explicit FlannKdTree(const Points& data)
      : data_(data.xyz, data.xyz + 3 * data.n),
        matrix_(data_.data(), data.n, 3),
        index_(matrix_, flann::KDTreeSingleIndexParams(10, false)) {
    index_.buildIndex();
  }

  NearestResult nearest(const Points& queries) const override {
    NearestResult out;
    out.index.resize(queries.n);
    out.sq_dist.resize(queries.n);
    if (queries.n == 0) return out;
    const std::size_t k = std::min<std::size_t>(2, matrix_.rows);
    std::vector<std::size_t> idx;
    std::vector<double> dist;
    search(queries, k, idx, dist);
    const flann::SearchParams params(flann::FLANN_CHECKS_UNLIMITED, 0.0f, true);
    for (std::size_t i = 0; i < queries.n; ++i) {
      std::size_t best = idx[i * k];
      const double d = dist[i * k];
      if (k == 2 && dist[i * k + 1] == d) {
        // Several points at exactly the same distance: take the lowest index among all
        // of them, so the answer does not depend on the tree's traversal order.
        std::vector<std::vector<std::size_t>> ri;
        std::vector<std::vector<double>> rd;
        flann::Matrix<double> qi(const_cast<double*>(queries.xyz) + 3 * i, 1, 3);
        // radiusSearch keeps points with distance < radius: widen by one ulp.
        const float radius = std::nextafter(static_cast<float>(d), INFINITY);
        index_.radiusSearch(qi, ri, rd, radius, params);
        for (std::size_t j = 0; j < ri[0].size(); ++j)
          if (rd[0][j] == d && ri[0][j] < best) best = ri[0][j];
      }
      out.index[i] = static_cast<std::uint32_t>(best);
      out.sq_dist[i] = d;
    }
    return out;
  }

  std::vector<std::uint32_t> k_nearest(const Points& queries, std::size_t k) const override {
    if (k == 0 || k > matrix_.rows)
      throw std::runtime_error("k nearest: k must be between 1 and the number of points");
    std::vector<std::uint32_t> out(queries.n * k);
    if (queries.n == 0) return out;
    std::vector<std::size_t> idx;
    std::vector<double> dist;
    search(queries, k, idx, dist);
    for (std::size_t i = 0; i < queries.n; ++i) {
      // Sorted by distance; equal distances in ascending index, whatever the traversal.
      std::vector<std::pair<double, std::size_t>> row(k);
      for (std::size_t j = 0; j < k; ++j) row[j] = {dist[i * k + j], idx[i * k + j]};
      std::sort(row.begin(), row.end());
      for (std::size_t j = 0; j < k; ++j) out[i * k + j] = static_cast<std::uint32_t>(row[j].second);
    }
    return out;
  }

 private:
  // The exact k nearest data points of every query (FLANN's order), k per query.
  void search(const Points& queries, std::size_t k, std::vector<std::size_t>& idx,
              std::vector<double>& dist) const {
    idx.resize(queries.n * k);
    dist.resize(queries.n * k);
    // FLANN's Matrix takes a non-const pointer but only reads the queries.
    flann::Matrix<double> q(const_cast<double*>(queries.xyz), queries.n, 3);
    flann::Matrix<std::size_t> mi(idx.data(), queries.n, k);
    flann::Matrix<double> md(dist.data(), queries.n, k);
    const flann::SearchParams params(flann::FLANN_CHECKS_UNLIMITED, 0.0f, true);
    index_.knnSearch(q, mi, md, k, params);
  }

  std::vector<double> data_;
  flann::Matrix<double> matrix_;
  flann::Index<Dist> index_;
};

}  // namespace

std::unique_ptr<KdTree> make_kd_tree(const Points& data) {
  if (data.n == 0) throw std::runtime_error("kd-tree over an empty point set");
  return std::make_unique<FlannKdTree>(data);
}

std::string flann_version() { return FLANN_VERSION_; }

}  // namespace taco::plain
