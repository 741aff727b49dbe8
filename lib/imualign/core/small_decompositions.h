#pragma once
// Eigen's decompositions of the small fixed-size matrices the estimators use, compiled once (here) instead of in
// every file that needs one. Each instantiation of Eigen::SelfAdjointEigenSolver or JacobiSVD costs 2-7 s of
// compiler time, and the models, geometry, calibration and formats stages held eleven of them in eight files
// (BENCHMARKS.md, "Round 2, fifth part"). The functions run Eigen's own code: results are bit for bit Eigen's.
#include <Eigen/Core>

namespace imualign {

template <int N>
using SquareMatrix = Eigen::Matrix<double, N, N>;
template <int N>
using ColumnVector = Eigen::Matrix<double, N, 1>;

/// Eigen decomposition of a symmetric matrix (Eigen::SelfAdjointEigenSolver; its lower triangle is read).
template <int N>
struct SymmetricEigen {
  ColumnVector<N> values;   ///< eigenvalues, ascending
  SquareMatrix<N> vectors;  ///< unit eigenvectors, column i belonging to values(i)
};

/// Eigenvalues and eigenvectors of the symmetric `a`; compiled for N = 2, 3, 4, 6 and 10.
template <int N>
SymmetricEigen<N> symmetric_eigen(const SquareMatrix<N>& a);

/// Eigenvalues only (Eigen::EigenvaluesOnly), ascending; compiled for N = 2 and 4.
template <int N>
ColumnVector<N> symmetric_eigenvalues(const SquareMatrix<N>& a);

/// Singular value decomposition a = U diag(s) V^T of a 3 x 3 matrix (Eigen::JacobiSVD, full U and V).
struct Svd3 {
  Eigen::Matrix3d u;
  Eigen::Vector3d singular_values;  ///< descending, >= 0
  Eigen::Matrix3d v;
};
Svd3 svd3(const Eigen::Matrix3d& a);

/// Singular values of a 3 x 3 matrix, descending (Eigen::JacobiSVD without U and V).
Eigen::Vector3d singular_values3(const Eigen::Matrix3d& a);

}  // namespace imualign
