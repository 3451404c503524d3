// One sparse Cholesky factorisation (CHOLMOD supernodal LL^T through Eigen's
// CholmodSupport), reused for blocks of right-hand sides: the heat method's two solves.
#include <Eigen/CholmodSupport>

#include <stdexcept>

#include "eigen_csc.h"
#include "taco/plain.h"

namespace taco::plain {
namespace {

class CholmodFactor final : public SparseCholesky {
 public:
  explicit CholmodFactor(const Csc& m) : a_(to_eigen(m)) {
    factor_.compute(a_);
    if (factor_.info() != Eigen::Success)
      throw std::runtime_error("the Cholesky factorisation failed (matrix not positive definite)");
  }
  std::vector<double> solve(const double* rhs, std::size_t cols) const override {
    const auto n = a_.rows();
    Eigen::Map<const Eigen::MatrixXd> b(rhs, n, static_cast<Eigen::Index>(cols));
    const Eigen::MatrixXd x = factor_.solve(b);
    if (factor_.info() != Eigen::Success) throw std::runtime_error("the Cholesky solve failed");
    return std::vector<double>(x.data(), x.data() + x.size());
  }

 private:
  SpMat a_;
  Eigen::CholmodSupernodalLLT<SpMat> factor_;
};

}  // namespace

std::unique_ptr<SparseCholesky> make_sparse_cholesky(const Csc& m) {
  return std::make_unique<CholmodFactor>(m);
}

}  // namespace taco::plain
