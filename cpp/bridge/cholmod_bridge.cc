#include "taco/cpp/bridge/cholmod_bridge.h"

#include <stdexcept>

#include "taco/cpp/bridge/common.h"
#include "taco/src/ffi/cholmod.rs.h"

namespace taco::ffi {

std::unique_ptr<SparseCholesky> cholesky_new(CsView m) {
  if (m.col_start.size() != m.n + 1 || m.row.size() != m.val.size() ||
      m.row.size() != m.col_start[m.n])
    throw std::runtime_error("inconsistent compressed sparse column arrays");
  return plain::make_sparse_cholesky({m.n, m.col_start.data(), m.row.data(), m.val.data()});
}

void cholesky_solve(const SparseCholesky& factor, rust::Slice<const double> rhs, std::size_t cols,
                    rust::Slice<double> out) {
  if (cols == 0 || rhs.size() % cols != 0)
    throw std::runtime_error("right-hand side length is not a multiple of the column count");
  if (out.size() != rhs.size()) throw std::runtime_error("solution length differs from the right-hand side's");
  factor.solve(rhs.data(), cols, out.data());
}

rust::String blas_description() { return plain::blas_description(); }

}  // namespace taco::ffi
