#include "taco/cpp/bridge/cholmod_bridge.h"

#include <stdexcept>

#include "taco/cpp/bridge/common.h"
#include "taco/src/ffi/cholmod.rs.h"

namespace taco::ffi {

LdltParts ldlt_factor(CsView m, rust::Slice<const std::uint32_t> order) {
  if (m.col_start.size() != m.n + 1 || m.row.size() != m.val.size() ||
      m.row.size() != m.col_start[m.n])
    throw std::runtime_error("inconsistent compressed sparse column arrays");
  const plain::LdltFactor f = plain::ldlt_factor(
      {m.n, m.col_start.data(), m.row.data(), m.val.data()},
      std::vector<std::uint32_t>(order.begin(), order.end()));
  return LdltParts{to_rust(f.perm), to_rust(f.col_start), to_rust(f.row), to_rust(f.val)};
}

rust::String cholmod_version() { return plain::cholmod_version(); }

}  // namespace taco::ffi
