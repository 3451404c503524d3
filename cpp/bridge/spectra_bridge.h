#pragma once
#include "rust/cxx.h"
#include "taco/plain.h"

namespace taco::ffi {
struct CscView;
struct EigenParams;
struct EigenOut;
EigenOut smallest_eigenpairs(CscView stiffness, CscView mass, const EigenParams& params);
std::size_t count_eigenvalues_below(CscView stiffness, CscView mass, double tau);
rust::String spectra_version();
}  // namespace taco::ffi
