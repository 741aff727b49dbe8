#include "imualign/core/small_decompositions.h"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

namespace imualign {

template <int N>
SymmetricEigen<N> symmetric_eigen(const SquareMatrix<N>& a) {
  const Eigen::SelfAdjointEigenSolver<SquareMatrix<N>> eig(a);
  return {eig.eigenvalues(), eig.eigenvectors()};
}

template <int N>
ColumnVector<N> symmetric_eigenvalues(const SquareMatrix<N>& a) {
  return Eigen::SelfAdjointEigenSolver<SquareMatrix<N>>(a, Eigen::EigenvaluesOnly).eigenvalues();
}

template SymmetricEigen<2> symmetric_eigen<2>(const SquareMatrix<2>&);
template SymmetricEigen<3> symmetric_eigen<3>(const SquareMatrix<3>&);
template SymmetricEigen<4> symmetric_eigen<4>(const SquareMatrix<4>&);
template SymmetricEigen<6> symmetric_eigen<6>(const SquareMatrix<6>&);
template SymmetricEigen<10> symmetric_eigen<10>(const SquareMatrix<10>&);
template ColumnVector<2> symmetric_eigenvalues<2>(const SquareMatrix<2>&);
template ColumnVector<4> symmetric_eigenvalues<4>(const SquareMatrix<4>&);

Svd3 svd3(const Eigen::Matrix3d& a) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(a, Eigen::ComputeFullU | Eigen::ComputeFullV);
  return {svd.matrixU(), svd.singularValues(), svd.matrixV()};
}

Eigen::Vector3d singular_values3(const Eigen::Matrix3d& a) {
  return Eigen::JacobiSVD<Eigen::Matrix3d>(a).singularValues();
}

}  // namespace imualign
