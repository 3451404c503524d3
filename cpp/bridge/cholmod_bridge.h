#pragma once
#include "rust/cxx.h"
#include "taco/plain.h"

namespace taco::ffi {
struct CsView;
struct LdltParts;
LdltParts ldlt_factor(CsView matrix, rust::Slice<const std::uint32_t> order);
rust::String cholmod_version();
}  // namespace taco::ffi
