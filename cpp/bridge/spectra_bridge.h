#pragma once
#include "rust/cxx.h"
#include "taco/plain.h"

namespace taco::ffi {
struct CscView;
struct EigenParams;
struct EigenOut;
EigenOut smallest_eigenpairs(CscView stiffness, CscView mass, const EigenParams& params);
rust::String spectra_version();
}  // namespace taco::ffi
