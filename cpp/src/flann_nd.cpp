// Nearest neighbours in any dimension with FLANN (the p2p conversion of functional maps:
// rows of one spectral embedding against rows of another). Exact search by default;
// `approx` mirrors the authors' MATLAB wrapper (4 randomized kd-trees, 32 checks).
#include <flann/flann.hpp>

#include <mutex>
#include <stdexcept>

#include "taco/plain.h"

namespace taco::plain {
namespace {

using Dist = flann::L2<double>;  // squared Euclidean distance

flann::IndexParams params_for(NdSearch search) {
  switch (search) {
    case NdSearch::exact:
      return flann::KDTreeSingleIndexParams(10, false);
    case NdSearch::linear:
      return flann::LinearIndexParams();
    case NdSearch::approx:
      return flann::KDTreeIndexParams(4);
  }
  throw std::runtime_error("unknown search kind");
}

// FLANN draws the randomized trees' split dimensions from the C library's rand(): one
// global generator, so seeding and building happen under one lock.
std::mutex& rand_lock() {
  static std::mutex m;
  return m;
}

class FlannNdIndex final : public NdIndex {
 public:
  FlannNdIndex(const RowPoints& data, NdSearch search, unsigned seed)
      : search_(search),
        dim_(data.dim),
        data_(data.x, data.x + data.n * data.dim),
        matrix_(data_.data(), data.n, data.dim),
        index_(matrix_, params_for(search)) {
    if (search == NdSearch::approx) {
      std::lock_guard<std::mutex> g(rand_lock());
      flann::seed_random(seed);
      index_.buildIndex();
    } else {
      index_.buildIndex();
    }
  }

  std::vector<std::uint32_t> nearest(const RowPoints& queries) const override {
    if (queries.dim != dim_) throw std::runtime_error("query dimension differs from the index's");
    std::vector<std::uint32_t> out(queries.n);
    if (queries.n == 0) return out;
    const bool exact = search_ != NdSearch::approx;
    const std::size_t k = exact ? std::min<std::size_t>(2, matrix_.rows) : 1;
    flann::Matrix<double> q(const_cast<double*>(queries.x), queries.n, dim_);
    std::vector<std::size_t> idx(queries.n * k);
    std::vector<double> dist(queries.n * k);
    flann::Matrix<std::size_t> mi(idx.data(), queries.n, k);
    flann::Matrix<double> md(dist.data(), queries.n, k);
    flann::SearchParams params = exact ? flann::SearchParams(flann::FLANN_CHECKS_UNLIMITED, 0.0f, true)
                                       : flann::SearchParams(32, 0.0f, true);
    index_.knnSearch(q, mi, md, k, params);
    for (std::size_t i = 0; i < queries.n; ++i) {
      std::size_t best = idx[i * k];
      if (k == 2 && dist[i * k + 1] == dist[i * k]) best = lowest_at(queries.x + i * dim_, dist[i * k]);
      out[i] = static_cast<std::uint32_t>(best);
    }
    return out;
  }

  std::size_t dim() const override { return dim_; }

 private:
  // The lowest data index at exactly squared distance d from the query (a tie).
  std::size_t lowest_at(const double* query, double d) const {
    Dist metric;
    for (std::size_t j = 0; j < matrix_.rows; ++j)
      if (metric(query, matrix_[j], dim_) == d) return j;
    throw std::runtime_error("tie resolution found no point at the nearest distance");
  }

  NdSearch search_;
  std::size_t dim_;
  std::vector<double> data_;
  flann::Matrix<double> matrix_;
  flann::Index<Dist> index_;
};

}  // namespace

std::unique_ptr<NdIndex> make_nd_index(const RowPoints& data, NdSearch search, unsigned seed) {
  if (data.n == 0 || data.dim == 0) throw std::runtime_error("nearest-neighbour index over no points");
  return std::make_unique<FlannNdIndex>(data, search, seed);
}

}  // namespace taco::plain
