#include "taco/cpp/bridge/spectra_bridge.h"

#include <stdexcept>

#include "taco/cpp/bridge/common.h"
#include "taco/src/ffi/spectra.rs.h"

namespace taco::ffi {

namespace {
plain::Csc as_csc(const CscView& m) {
  if (m.col_start.size() != m.n + 1 || m.row.size() != m.val.size() ||
      m.row.size() != m.col_start[m.n])
    throw std::runtime_error("inconsistent compressed sparse column arrays");
  return {m.n, m.col_start.data(), m.row.data(), m.val.data()};
}
}  // namespace

EigenOut smallest_eigenpairs(CscView stiffness, CscView mass, const EigenParams& params) {
  plain::EigenParams p{params.k, params.ncv, params.sigma, params.tol, params.max_restarts};
  plain::EigenResult r =
      plain::smallest_eigenpairs(as_csc(stiffness), as_csc(mass), p);
  EigenOut out;
  out.values = to_rust(r.values);
  out.vectors = to_rust(r.vectors);
  out.restarts = r.restarts;
  out.operations = r.operations;
  return out;
}

std::size_t count_eigenvalues_below(CscView stiffness, CscView mass, double tau) {
  return plain::count_eigenvalues_below(as_csc(stiffness), as_csc(mass), tau);
}

rust::String spectra_version() { return plain::spectra_version(); }

}  // namespace taco::ffi
