// One sparse Cholesky factorisation (CHOLMOD supernodal LL^T through Eigen's
// CholmodSupport), reused for blocks of right-hand sides: the heat method's two solves.
#include <dlfcn.h>

#include <Eigen/CholmodSupport>

#include <algorithm>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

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

// What one solve needs besides the factor: CHOLMOD's workspaces X, Y, E (n x cols each,
// kept between solves: cholmod_solve is cholmod_solve2 with fresh ones, so the answers are
// the same) and a cholmod_common of its own, so that solves on one factor can run on
// several threads at once (the factor itself is only read).
struct SolveSpace {
  cholmod_common common{};
  cholmod_dense* x = nullptr;
  cholmod_dense* y = nullptr;
  cholmod_dense* e = nullptr;
  SolveSpace() { cholmod_start(&common); }
  SolveSpace(const SolveSpace&) = delete;
  SolveSpace& operator=(const SolveSpace&) = delete;
  ~SolveSpace() {
    for (cholmod_dense** d : {&x, &y, &e}) cholmod_free_dense(d, &common);
    cholmod_finish(&common);
  }
};

// Eigen's supernodal LL^T, whose factor (a protected member) is solved through
// cholmod_solve2 with a caller's SolveSpace.
class SolvableLLT : public Eigen::CholmodSupernodalLLT<SpMat> {
 public:
  // X = A^-1 B for B n x cols (column-major) into `out` (same layout).
  void solve_into(const double* rhs, std::size_t cols, double* out, SolveSpace& space) const {
    const std::size_t n = m_cholmodFactor->n;
    cholmod_dense b{};
    b.nrow = n;
    b.ncol = cols;
    b.nzmax = n * cols;
    b.d = n;
    b.x = const_cast<double*>(rhs);
    b.xtype = CHOLMOD_REAL;
    b.dtype = CHOLMOD_DOUBLE;
    if (!cholmod_solve2(CHOLMOD_A, m_cholmodFactor, &b, nullptr, &space.x, nullptr, &space.y, &space.e,
                        &space.common))
      throw std::runtime_error("the Cholesky solve failed");
    std::copy_n(static_cast<const double*>(space.x->x), n * cols, out);
  }
};

// Solve spaces shared by every factor: a solve takes one (or makes one) and gives it back, so
// a thread's heat and Poisson solves reuse the same arrays, and threads never share one.
class SolveSpaces {
 public:
  std::unique_ptr<SolveSpace> take() {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (free_.empty()) return std::make_unique<SolveSpace>();
    auto space = std::move(free_.back());
    free_.pop_back();
    return space;
  }
  void give_back(std::unique_ptr<SolveSpace> space) {
    const std::lock_guard<std::mutex> lock(mutex_);
    free_.push_back(std::move(space));
  }

 private:
  std::mutex mutex_;
  std::vector<std::unique_ptr<SolveSpace>> free_;
};

SolveSpaces& solve_spaces() {
  static SolveSpaces* const spaces = new SolveSpaces();  // never destroyed: no exit-order issue
  return *spaces;
}

class CholmodFactor final : public SparseCholesky {
 public:
  explicit CholmodFactor(const Csc& m) {
    const auto guard = blas_guard();
    factor_.compute(to_eigen(m));
    if (factor_.info() != Eigen::Success)
      throw std::runtime_error("the Cholesky factorisation failed (matrix not positive definite)");
  }
  void solve(const double* rhs, std::size_t cols, double* out) const override {
    auto space = solve_spaces().take();
    {
      const auto guard = blas_guard();
      factor_.solve_into(rhs, cols, out, *space);
    }
    solve_spaces().give_back(std::move(space));
  }

 private:
  SolvableLLT factor_;
};

}  // namespace

std::unique_ptr<SparseCholesky> make_sparse_cholesky(const Csc& m) {
  return std::make_unique<CholmodFactor>(m);
}

std::string blas_description() { return blas_policy().description; }

}  // namespace taco::plain
