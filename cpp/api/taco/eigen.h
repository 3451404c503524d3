// taco C++ API: overloads for Eigen matrices, as libigl holds meshes (header-only,
// optional; needs Eigen 3 on the include path).
//   V  #V by 3 double positions, one vertex per row
//   F  #F by 3 int triangles, 0-based vertex indices, one triangle per row
#pragma once

#include <Eigen/Core>

#include "taco/taco.h"

namespace taco {

/// (V, F) as a taco::Mesh.
inline Mesh to_mesh(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F) {
  if (V.cols() != 3 || F.cols() != 3) throw std::invalid_argument("taco::to_mesh: V and F must have 3 columns");
  Mesh m;
  m.positions.resize(static_cast<std::size_t>(V.size()));
  m.triangles.resize(static_cast<std::size_t>(F.size()));
  for (Eigen::Index i = 0; i < V.rows(); ++i)
    for (Eigen::Index c = 0; c < 3; ++c) m.positions[static_cast<std::size_t>(3 * i + c)] = V(i, c);
  for (Eigen::Index i = 0; i < F.rows(); ++i)
    for (Eigen::Index c = 0; c < 3; ++c) {
      if (F(i, c) < 0) throw std::invalid_argument("taco::to_mesh: negative vertex index in F");
      m.triangles[static_cast<std::size_t>(3 * i + c)] = static_cast<std::uint32_t>(F(i, c));
    }
  return m;
}

/// A taco::Mesh as (V, F).
inline void from_mesh(const Mesh& m, Eigen::MatrixXd& V, Eigen::MatrixXi& F) {
  V.resize(static_cast<Eigen::Index>(m.vertices()), 3);
  F.resize(static_cast<Eigen::Index>(m.faces()), 3);
  for (Eigen::Index i = 0; i < V.rows(); ++i)
    for (Eigen::Index c = 0; c < 3; ++c) V(i, c) = m.positions[static_cast<std::size_t>(3 * i + c)];
  for (Eigen::Index i = 0; i < F.rows(); ++i)
    for (Eigen::Index c = 0; c < 3; ++c) F(i, c) = static_cast<int>(m.triangles[static_cast<std::size_t>(3 * i + c)]);
}

/// Reads a mesh file into (V, F), keeping the file's vertex order.
inline void read_mesh(const std::string& path, Eigen::MatrixXd& V, Eigen::MatrixXi& F) {
  from_mesh(read_mesh(path), V, F);
}

/// Remeshes (V, F) into (V2, F2) (RemeshParams() = the paper's preset).
inline RemeshStats remesh(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, Eigen::MatrixXd& V2,
                          Eigen::MatrixXi& F2, const RemeshParams& params = RemeshParams()) {
  Remeshed r = remesh(to_mesh(V, F), params);
  from_mesh(r.mesh, V2, F2);
  return r.stats;
}

/// Nearest-vertex maps: to_orig (#V2) remesh -> original, from_orig (#V) original -> remesh.
inline void nearest_maps(const Eigen::MatrixXd& V, const Eigen::MatrixXd& V2, Eigen::VectorXi& to_orig,
                         Eigen::VectorXi& from_orig) {
  NearestMaps m = nearest_maps(to_mesh(V, Eigen::MatrixXi(0, 3)), to_mesh(V2, Eigen::MatrixXi(0, 3)));
  to_orig = Eigen::Map<const Eigen::Matrix<std::uint32_t, Eigen::Dynamic, 1>>(m.to_orig.data(),
                                                                             static_cast<Eigen::Index>(m.to_orig.size()))
                .cast<int>();
  from_orig = Eigen::Map<const Eigen::Matrix<std::uint32_t, Eigen::Dynamic, 1>>(
                  m.from_orig.data(), static_cast<Eigen::Index>(m.from_orig.size()))
                  .cast<int>();
}

/// Hausdorff and Chamfer distances between (V, F) and its remesh (V2, F2).
inline Quality quality(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const Eigen::MatrixXd& V2,
                       const Eigen::MatrixXi& F2) {
  return quality(to_mesh(V, F), to_mesh(V2, F2));
}

/// k eigenpairs at unit area: values (k), vectors (#V by k), mass (#V).
inline void eigenpairs(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, std::size_t k, Eigen::VectorXd& values,
                       Eigen::MatrixXd& vectors, Eigen::VectorXd& mass) {
  Eigenpairs e = eigenpairs(to_mesh(V, F), k);
  values = Eigen::Map<const Eigen::VectorXd>(e.values.data(), static_cast<Eigen::Index>(e.values.size()));
  vectors = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      e.vectors.data(), V.rows(), static_cast<Eigen::Index>(k));
  mass = Eigen::Map<const Eigen::VectorXd>(e.mass.data(), static_cast<Eigen::Index>(e.mass.size()));
}

}  // namespace taco
