// Generalized symmetric eigenpairs W phi = lambda M phi by shift-invert Lanczos:
// Spectra 1.0 (SymGEigsShiftSolver, GEigsMode::ShiftInvert) on one sparse LDL^T
// factorisation of W - sigma M (Eigen's SimplicialLDLT). Measured on michael0 (52k
// vertices, k = 101): 5.1 s, against 7.0 s with Debian's CHOLMOD supernodal LL^T (it calls
// the reference BLAS). Lanczos' dense re-orthogonalisation dominates: this file is built
// for the host CPU (see CMakeLists.txt).
//
// Built with other vector instructions than the rest of taco and than a C++ program that
// links libtaco.a, its Eigen code must not merge with theirs: Eigen's inline functions
// would exist twice under one name with different allocation and packet code, and the
// linker keeps one (a C++ consumer using Eigen crashed in free()). Here Eigen lives in a
// namespace of its own; nothing of this file's interface involves Eigen types.
#define Eigen taco_native_eigen
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <Spectra/MatOp/SparseSymMatProd.h>
#include <Spectra/SymGEigsShiftSolver.h>
#include <Spectra/Util/Version.h>

#include <stdexcept>
#include <string>

#include "eigen_csc.h"
#include "taco/plain.h"

namespace taco::plain {
namespace {

// y = (W - sigma M)^-1 x through one factorisation (the OpType Spectra expects).
class ShiftInvert {
 public:
  using Scalar = double;
  ShiftInvert(const SpMat& w, const SpMat& m) : w_(w), m_(m) {}
  Eigen::Index rows() const { return w_.rows(); }
  Eigen::Index cols() const { return w_.cols(); }
  void set_shift(const double& sigma) {
    const SpMat k = w_ - sigma * m_;
    factor_.compute(k);
    if (factor_.info() != Eigen::Success)
      throw std::runtime_error(
          "the LDL^T factorisation of W - sigma M failed (matrix not positive definite: "
          "degenerate faces, or a shift above the smallest eigenvalue)");
  }
  void perform_op(const double* x, double* y) const {
    Eigen::Map<const Eigen::VectorXd> xv(x, w_.rows());
    Eigen::Map<Eigen::VectorXd>(y, w_.rows()) = factor_.solve(xv);
  }

 private:
  const SpMat& w_;
  const SpMat& m_;
  Eigen::SimplicialLDLT<SpMat> factor_;
};

EigenResult solve(const SpMat& w, const SpMat& m, const EigenParams& p) {
  using Op = ShiftInvert;
  using BOp = Spectra::SparseSymMatProd<double>;
  Op op(w, m);
  BOp bop(m);
  const auto n = static_cast<Eigen::Index>(w.rows());
  Spectra::SymGEigsShiftSolver<Op, BOp, Spectra::GEigsMode::ShiftInvert> eigs(
      op, bop, static_cast<Eigen::Index>(p.k), static_cast<Eigen::Index>(p.ncv), p.sigma);
  eigs.init();  // Spectra's SimpleRandom residual, fixed seed: reproducible
  const Eigen::Index nconv =
      eigs.compute(Spectra::SortRule::LargestMagn, static_cast<Eigen::Index>(p.max_restarts), p.tol,
                   Spectra::SortRule::SmallestAlge);
  if (eigs.info() != Spectra::CompInfo::Successful || nconv < static_cast<Eigen::Index>(p.k))
    throw std::runtime_error("Lanczos did not converge: " + std::to_string(nconv) + " of " +
                             std::to_string(p.k) + " eigenpairs after " +
                             std::to_string(eigs.num_iterations()) + " restarts");
  EigenResult r;
  const Eigen::VectorXd values = eigs.eigenvalues();
  const Eigen::MatrixXd vectors = eigs.eigenvectors();
  r.values.assign(values.data(), values.data() + values.size());
  r.vectors.assign(vectors.data(), vectors.data() + n * vectors.cols());
  r.restarts = static_cast<std::size_t>(eigs.num_iterations());
  r.operations = static_cast<std::size_t>(eigs.num_operations());
  return r;
}

}  // namespace

EigenResult smallest_eigenpairs(const Csc& stiffness, const Csc& mass,
                                const EigenParams& params) {
  if (stiffness.n != mass.n) throw std::runtime_error("W and M differ in size");
  if (params.k == 0 || params.k >= stiffness.n || params.ncv <= params.k || params.ncv > stiffness.n)
    throw std::runtime_error("need 0 < k < ncv <= n (k = " + std::to_string(params.k) +
                             ", ncv = " + std::to_string(params.ncv) +
                             ", n = " + std::to_string(stiffness.n) + ")");
  const SpMat w = to_eigen(stiffness);
  const SpMat m = to_eigen(mass);
  return solve(w, m, params);
}

std::size_t count_eigenvalues_below(const Csc& stiffness, const Csc& mass, double tau) {
  const SpMat w = to_eigen(stiffness);
  const SpMat m = to_eigen(mass);
  const SpMat k = w - tau * m;
  Eigen::SimplicialLDLT<SpMat> ldlt(k);
  if (ldlt.info() != Eigen::Success)
    throw std::runtime_error("the LDL^T factorisation of W - tau M failed (zero pivot)");
  const Eigen::VectorXd d = ldlt.vectorD();
  std::size_t negative = 0;
  for (Eigen::Index i = 0; i < d.size(); ++i) {
    if (!(d[i] != 0.0)) throw std::runtime_error("zero pivot in W - tau M: tau is an eigenvalue");
    if (d[i] < 0.0) ++negative;
  }
  return negative;
}

std::string spectra_version() {
  return std::to_string(SPECTRA_MAJOR_VERSION) + "." + std::to_string(SPECTRA_MINOR_VERSION) + "." +
         std::to_string(SPECTRA_PATCH_VERSION);
}

}  // namespace taco::plain
