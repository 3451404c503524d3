// Nearest neighbours in any dimension with FLANN (the p2p conversion of functional maps:
// rows of one spectral embedding against rows of another): the exact single kd-tree, which
// returns the two nearest points so that the caller can resolve near-ties, or the authors'
// approximate setting (4 randomized kd-trees, 32 checks).
#include <cstdlib>
#include <mutex>
#include <random>
#include <stdexcept>

namespace taco::plain {
// Debian's FLANN 1.9.2 (patch replacing std::random_shuffle) shuffles the points before
// building each randomized tree with a std::mt19937 seeded from std::random_device, so
// flann::seed_random alone leaves the trees, and the approximate answers, different on every
// run. In this file FLANN's std::random_device is this device, which draws from rand():
// seeded by flann::seed_random, it makes the trees a function of the seed.
struct SeededDevice {
  using result_type = unsigned int;
  result_type operator()() { return static_cast<result_type>(std::rand()); }
};
}  // namespace taco::plain
namespace std {
using random_device_seeded_by_taco = ::taco::plain::SeededDevice;
}
#define random_device random_device_seeded_by_taco
#include <flann/flann.hpp>
#undef random_device

#include "taco/plain.h"

namespace taco::plain {
namespace {

// Distance evaluations of the searches running on this thread.
thread_local std::size_t distance_evaluations = 0;

// Squared Euclidean distance that counts its evaluations (FLANN's own L2 otherwise).
struct CountingL2 : flann::L2<double> {
  template <typename Iterator1, typename Iterator2>
  ResultType operator()(Iterator1 a, Iterator2 b, std::size_t size, ResultType worst_dist = -1) const {
    ++distance_evaluations;
    return flann::L2<double>::operator()(a, b, size, worst_dist);
  }
};

flann::IndexParams params_for(NdSearch search) {
  switch (search) {
    case NdSearch::kdtree:
      return flann::KDTreeSingleIndexParams(10, false);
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

  NdNearest nearest(const RowPoints& queries) const override {
    if (queries.dim != dim_) throw std::runtime_error("query dimension differs from the index's");
    NdNearest out;
    out.evaluations = 0;
    if (queries.n == 0) return out;
    const bool exact = search_ == NdSearch::kdtree;
    const std::size_t k = exact ? std::min<std::size_t>(2, matrix_.rows) : 1;
    flann::Matrix<double> q(const_cast<double*>(queries.x), queries.n, dim_);
    std::vector<std::size_t> idx(queries.n * k);
    std::vector<double> dist(queries.n * k);
    flann::Matrix<std::size_t> mi(idx.data(), queries.n, k);
    flann::Matrix<double> md(dist.data(), queries.n, k);
    flann::SearchParams params = exact ? flann::SearchParams(flann::FLANN_CHECKS_UNLIMITED, 0.0f, true)
                                       : flann::SearchParams(32, 0.0f, true);
    const std::size_t before = distance_evaluations;
    index_.knnSearch(q, mi, md, k, params);
    out.evaluations = distance_evaluations - before;
    out.first.resize(queries.n);
    out.first_sq_dist.resize(queries.n);
    out.second.resize(queries.n);
    out.second_sq_dist.resize(queries.n);
    for (std::size_t i = 0; i < queries.n; ++i) {
      const std::size_t j = k == 2 ? 1 : 0;
      out.first[i] = static_cast<std::uint32_t>(idx[i * k]);
      out.first_sq_dist[i] = dist[i * k];
      out.second[i] = static_cast<std::uint32_t>(idx[i * k + j]);
      out.second_sq_dist[i] = dist[i * k + j];
    }
    return out;
  }

  std::size_t dim() const override { return dim_; }

 private:
  NdSearch search_;
  std::size_t dim_;
  std::vector<double> data_;
  flann::Matrix<double> matrix_;
  flann::Index<CountingL2> index_;
};

}  // namespace

std::unique_ptr<NdIndex> make_nd_index(const RowPoints& data, NdSearch search, unsigned seed) {
  if (data.n == 0 || data.dim == 0) throw std::runtime_error("nearest-neighbour index over no points");
  return std::make_unique<FlannNdIndex>(data, search, seed);
}

}  // namespace taco::plain
