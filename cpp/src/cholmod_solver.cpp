// One sparse Cholesky factorisation (CHOLMOD supernodal LL^T through Eigen's
// CholmodSupport), reused for blocks of right-hand sides: the heat method's two solves.
#include <dlfcn.h>

#include <Eigen/CholmodSupport>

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

class CholmodFactor final : public SparseCholesky {
 public:
  explicit CholmodFactor(const Csc& m) : a_(to_eigen(m)) {
    const auto guard = blas_guard();
    factor_.compute(a_);
    if (factor_.info() != Eigen::Success)
      throw std::runtime_error("the Cholesky factorisation failed (matrix not positive definite)");
  }
  std::vector<double> solve(const double* rhs, std::size_t cols) const override {
    const auto n = a_.rows();
    Eigen::Map<const Eigen::MatrixXd> b(rhs, n, static_cast<Eigen::Index>(cols));
    const auto guard = blas_guard();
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

std::string blas_description() { return blas_policy().description; }

}  // namespace taco::plain
