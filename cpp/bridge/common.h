// Conversions shared by the cxx adapters: rust slices to plain views, std vectors to
// rust vectors.
#pragma once
#include <stdexcept>
#include <vector>

#include "rust/cxx.h"
#include "taco/plain.h"

namespace taco::ffi {

inline plain::Points as_points(rust::Slice<const double> xyz) {
  if (xyz.size() % 3 != 0) throw std::runtime_error("point array length is not a multiple of 3");
  return {xyz.data(), xyz.size() / 3};
}

inline plain::Triangles as_triangles(rust::Slice<const std::uint32_t> idx) {
  if (idx.size() % 3 != 0) throw std::runtime_error("triangle array length is not a multiple of 3");
  return {idx.data(), idx.size() / 3};
}

template <typename T>
rust::Vec<T> to_rust(const std::vector<T>& v) {
  rust::Vec<T> out;
  out.reserve(v.size());
  for (const T& x : v) out.push_back(x);
  return out;
}

}  // namespace taco::ffi
