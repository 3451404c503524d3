// One sparse LDL^T factorisation by CHOLMOD (simplicial, its default fill-reducing ordering),
// handed over as plain arrays: taco solves it itself, for blocks of right-hand sides stored
// by rows (the heat method of src/geodesics.rs). The simplicial factorisation calls no BLAS.
#include <cholmod.h>

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "taco/plain.h"

namespace taco::plain {
namespace {

// Frees what CHOLMOD allocated, in reverse order, whatever the way out.
struct Cholmod {
  cholmod_common common{};
  cholmod_sparse* matrix = nullptr;
  cholmod_factor* factor = nullptr;
  Cholmod() { cholmod_start(&common); }
  Cholmod(const Cholmod&) = delete;
  Cholmod& operator=(const Cholmod&) = delete;
  ~Cholmod() {
    cholmod_free_factor(&factor, &common);
    cholmod_free_sparse(&matrix, &common);
    cholmod_finish(&common);
  }
};

}  // namespace

LdltFactor ldlt_factor(const Csc& m, const std::vector<std::uint32_t>& order) {
  if (!order.empty() && order.size() != m.n)
    throw std::runtime_error("the given ordering does not have one entry per row");
  Cholmod c;
  c.common.supernodal = CHOLMOD_SIMPLICIAL;
  c.common.final_asis = 0;  // an LDL^T factor, packed, columns in order
  c.common.final_ll = 0;
  c.common.final_pack = 1;
  c.common.final_monotonic = 1;
  c.common.print = 0;
  c.common.error_handler = nullptr;
  // The upper triangle, as CHOLMOD's symmetric matrices (stype = 1) take it.
  std::size_t upper = 0;
  for (std::size_t j = 0; j < m.n; ++j)
    for (std::uint32_t p = m.col_start[j]; p < m.col_start[j + 1]; ++p) {
      if (m.row[p] >= m.n) throw std::runtime_error("sparse matrix: row index out of range");
      upper += m.row[p] <= j;
    }
  c.matrix = cholmod_allocate_sparse(m.n, m.n, upper, 1, 1, 1, CHOLMOD_REAL, &c.common);
  if (c.matrix == nullptr) throw std::runtime_error("CHOLMOD: out of memory for the matrix");
  auto* const ap = static_cast<int*>(c.matrix->p);
  auto* const ai = static_cast<int*>(c.matrix->i);
  auto* const ax = static_cast<double*>(c.matrix->x);
  std::size_t at = 0;
  for (std::size_t j = 0; j < m.n; ++j) {
    ap[j] = static_cast<int>(at);
    for (std::uint32_t p = m.col_start[j]; p < m.col_start[j + 1]; ++p)
      if (m.row[p] <= j) {
        ai[at] = static_cast<int>(m.row[p]);
        ax[at++] = m.val[p];
      }
  }
  ap[m.n] = static_cast<int>(at);
  std::vector<int> given(order.begin(), order.end());
  if (!given.empty()) {
    // Exactly this ordering: no other method tried, no postordering on top of it.
    c.common.nmethods = 1;
    c.common.method[0].ordering = CHOLMOD_GIVEN;
    c.common.postorder = 0;
  }
  c.factor = cholmod_analyze_p(c.matrix, given.empty() ? nullptr : given.data(), nullptr, 0,
                               &c.common);
  if (c.factor == nullptr)
    throw std::runtime_error("CHOLMOD's analysis failed (status " + std::to_string(c.common.status) +
                             (c.common.status == CHOLMOD_OUT_OF_MEMORY ? ": out of memory)" : ")"));
  const bool factorised = cholmod_factorize(c.matrix, c.factor, &c.common);
  if (!factorised || c.common.status < CHOLMOD_OK)
    throw std::runtime_error("CHOLMOD's factorisation failed (status " + std::to_string(c.common.status) +
                             (c.common.status == CHOLMOD_OUT_OF_MEMORY ? ": out of memory)" : ")"));
  if (c.common.status != CHOLMOD_OK || c.factor->minor < m.n)
    throw std::runtime_error("the LDL^T factorisation failed (matrix not positive definite)");
  const cholmod_factor& f = *c.factor;
  if (f.is_super || f.is_ll || !f.is_monotonic)
    throw std::runtime_error("CHOLMOD returned another kind of factor than a packed LDL^T");
  const auto* const lp = static_cast<const int*>(f.p);
  const auto* const lnz = static_cast<const int*>(f.nz);
  const auto* const li = static_cast<const int*>(f.i);
  const auto* const lx = static_cast<const double*>(f.x);
  const auto* const perm = static_cast<const int*>(f.Perm);
  LdltFactor out;
  out.perm.assign(perm, perm + m.n);
  if (!order.empty() && out.perm != order)
    throw std::runtime_error("CHOLMOD did not keep the given ordering");
  out.col_start.resize(m.n + 1);
  std::size_t entries = 0;
  for (std::size_t j = 0; j < m.n; ++j) entries += static_cast<std::size_t>(lnz[j]);
  out.row.reserve(entries);
  out.val.reserve(entries);
  for (std::size_t j = 0; j < m.n; ++j) {
    out.col_start[j] = static_cast<std::uint32_t>(out.row.size());
    // CHOLMOD keeps the diagonal first in each column: D_jj, then L's entries below it.
    if (lnz[j] < 1 || li[lp[j]] != static_cast<int>(j))
      throw std::runtime_error("CHOLMOD's factor has no leading diagonal entry");
    if (!(lx[lp[j]] > 0.0))
      throw std::runtime_error("the LDL^T factorisation failed (matrix not positive definite)");
    for (int p = lp[j]; p < lp[j] + lnz[j]; ++p) {
      if (p > lp[j] && (li[p] <= static_cast<int>(j) || li[p] >= static_cast<int>(m.n)))
        throw std::runtime_error("CHOLMOD's factor has an entry outside the lower triangle");
      out.row.push_back(static_cast<std::uint32_t>(li[p]));
      out.val.push_back(lx[p]);
    }
  }
  out.col_start[m.n] = static_cast<std::uint32_t>(out.row.size());
  return out;
}

std::string cholmod_version() {
  return std::to_string(CHOLMOD_MAIN_VERSION) + "." + std::to_string(CHOLMOD_SUB_VERSION) + "." +
         std::to_string(CHOLMOD_SUBSUB_VERSION);
}

}  // namespace taco::plain
