// The plain CSC view as an Eigen sparse matrix (shared by the numeric translation units).
#pragma once
#include <Eigen/Sparse>

#include <stdexcept>
#include <vector>

#include "taco/plain.h"

namespace taco::plain {

using SpMat = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;

inline SpMat to_eigen(const Csc& m) {
  const std::size_t nnz = m.col_start[m.n];
  std::vector<Eigen::Triplet<double, int>> t;
  t.reserve(nnz);
  for (std::size_t j = 0; j < m.n; ++j)
    for (std::uint32_t p = m.col_start[j]; p < m.col_start[j + 1]; ++p) {
      if (m.row[p] >= m.n) throw std::runtime_error("sparse matrix: row index out of range");
      t.emplace_back(static_cast<int>(m.row[p]), static_cast<int>(j), m.val[p]);
    }
  SpMat out(static_cast<int>(m.n), static_cast<int>(m.n));
  out.setFromTriplets(t.begin(), t.end());
  return out;
}

}  // namespace taco::plain
