// One sparse Cholesky factorisation (CHOLMOD supernodal LL^T through Eigen's
// CholmodSupport), reused for blocks of right-hand sides: the heat method's two solves.
#include <dlfcn.h>

#include <Eigen/CholmodSupport>

#include <algorithm>
#include <mutex>
#include <stdexcept>
#include <string>

#include "eigen_csc.h"
#include "taco/plain.h"

namespace taco::plain {
namespace {

// CHOLMOD's supernodal kernels call the BLAS that Debian's alternatives select: the
// reference BLAS, or OpenBLAS built serial, with pthreads or with OpenMP. taco runs these
// calls from several threads at once. OpenBLAS's threaded builds would start threads of
// their own inside each call (2 cores oversubscribed: bench 7.6 s -> 13.6 s), so they are set
// to one thread per call; its serial build (0.3.21 in Debian 12) is not safe to call from two
// threads at once (seen: factorisations failing as "not positive definite" under
// `taco bench --jobs 2`), so with it every factorisation and solve takes one lock.
struct BlasPolicy {
  std::string description;
  bool serialise;
};

const BlasPolicy& blas_policy() {
  static const BlasPolicy policy = [] {
    using IntFn = int (*)();
    using SetFn = void (*)(int);
    using ConfigFn = char* (*)();
    // The library that dgemm_ resolves to, and OpenBLAS's entry points in it or its
    // dependencies (an OpenBLAS libopenblas.so.0 may be loaded beside another libblas.so.3).
    Dl_info info{};
    void* const dgemm = dlsym(RTLD_DEFAULT, "dgemm_");
    if (dgemm == nullptr || dladdr(dgemm, &info) == 0 || info.dli_fname == nullptr)
      return BlasPolicy{"unknown (dgemm_ not found)", false};
    const std::string file = info.dli_fname;
    void* const lib = dlopen(info.dli_fname, RTLD_NOW | RTLD_NOLOAD);
    const auto get_parallel =
        lib != nullptr ? reinterpret_cast<IntFn>(dlsym(lib, "openblas_get_parallel")) : nullptr;
    if (get_parallel == nullptr) return BlasPolicy{file + ": not OpenBLAS, called from several threads", false};
    const auto config = reinterpret_cast<ConfigFn>(dlsym(lib, "openblas_get_config"));
    const std::string name = file + ": " + (config != nullptr ? config() : "OpenBLAS");
    if (get_parallel() == 0) return BlasPolicy{name + " (serial build: calls serialised)", true};
    if (const auto set = reinterpret_cast<SetFn>(dlsym(lib, "openblas_set_num_threads"))) set(1);
    return BlasPolicy{name + " (set to one thread per call)", false};
  }();
  return policy;
}

// Held for a factorisation or a solve when the BLAS must not be called concurrently.
std::unique_lock<std::mutex> blas_guard() {
  static std::mutex m;
  return blas_policy().serialise ? std::unique_lock<std::mutex>(m) : std::unique_lock<std::mutex>();
}

// Eigen's supernodal LL^T, whose factor (a protected member) is solved through
// cholmod_solve2 with workspaces kept between calls: cholmod_solve is cholmod_solve2 with
// fresh workspaces, so the answers are the same, without allocating ~3 n x cols arrays per
// solve.
class ReusingLLT : public Eigen::CholmodSupernodalLLT<SpMat> {
 public:
  ~ReusingLLT() {
    for (cholmod_dense** d : {&x_, &y_, &e_}) cholmod_free_dense(d, &cholmod());
  }
  // X = A^-1 B for B n x cols (column-major) into `out` (same layout).
  void solve_into(const double* rhs, std::size_t cols, double* out) {
    const std::size_t n = m_cholmodFactor->n;
    cholmod_dense b{};
    b.nrow = n;
    b.ncol = cols;
    b.nzmax = n * cols;
    b.d = n;
    b.x = const_cast<double*>(rhs);
    b.xtype = CHOLMOD_REAL;
    b.dtype = CHOLMOD_DOUBLE;
    if (!cholmod_solve2(CHOLMOD_A, m_cholmodFactor, &b, nullptr, &x_, nullptr, &y_, &e_, &cholmod()))
      throw std::runtime_error("the Cholesky solve failed");
    std::copy_n(static_cast<const double*>(x_->x), n * cols, out);
  }

 private:
  cholmod_dense* x_ = nullptr;
  cholmod_dense* y_ = nullptr;
  cholmod_dense* e_ = nullptr;
};

class CholmodFactor final : public SparseCholesky {
 public:
  explicit CholmodFactor(const Csc& m) {
    const auto guard = blas_guard();
    factor_.compute(to_eigen(m));
    if (factor_.info() != Eigen::Success)
      throw std::runtime_error("the Cholesky factorisation failed (matrix not positive definite)");
  }
  void solve(const double* rhs, std::size_t cols, double* out) const override {
    const auto guard = blas_guard();
    factor_.solve_into(rhs, cols, out);
  }

 private:
  // Mutable: the solve's workspaces (a factorisation serves one thread at a time).
  mutable ReusingLLT factor_;
};

}  // namespace

std::unique_ptr<SparseCholesky> make_sparse_cholesky(const Csc& m) {
  return std::make_unique<CholmodFactor>(m);
}

std::string blas_description() { return blas_policy().description; }

}  // namespace taco::plain
