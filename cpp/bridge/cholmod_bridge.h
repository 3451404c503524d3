#pragma once
#include <memory>

#include "rust/cxx.h"
#include "taco/plain.h"

namespace taco::ffi {
using SparseCholesky = taco::plain::SparseCholesky;
struct CsView;
std::unique_ptr<SparseCholesky> cholesky_new(CsView matrix);
void cholesky_solve(const SparseCholesky& factor, rust::Slice<const double> rhs, std::size_t cols,
                    rust::Slice<double> out);
rust::String blas_description();
}  // namespace taco::ffi
