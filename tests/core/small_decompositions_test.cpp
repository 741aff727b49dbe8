// The compiled-once decompositions are Eigen's, bit for bit, and are decompositions: A v = lambda v, A = U S V^T.
#include "imualign/core/small_decompositions.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <random>

namespace imualign {
namespace {

// Residuals of a decomposition of a matrix with entries of order 1, in double precision: well below 1e-12.
constexpr double kDecompositionTolerance = 1e-12;

template <int N>
SquareMatrix<N> random_symmetric(std::mt19937_64& rng, int rank) {
  std::normal_distribution<double> g;
  SquareMatrix<N> a = SquareMatrix<N>::Zero();
  for (int k = 0; k < rank; ++k) {
    ColumnVector<N> v;
    for (int i = 0; i < N; ++i) v(i) = g(rng);
    a += v * v.transpose();
  }
  return a;
}

template <int N>
void check_symmetric(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  // Full rank, rank deficient (a null space, as J^T J of an unconstrained axis) and zero.
  for (const int rank : {N + 2, N - 1, 0}) {
    const SquareMatrix<N> a = random_symmetric<N>(rng, rank);
    const Eigen::SelfAdjointEigenSolver<SquareMatrix<N>> reference(a);
    const SymmetricEigen<N> eig = symmetric_eigen<N>(a);
    EXPECT_EQ(eig.values, reference.eigenvalues()) << "N " << N << " rank " << rank;
    EXPECT_EQ(eig.vectors, reference.eigenvectors()) << "N " << N << " rank " << rank;
    for (int i = 0; i + 1 < N; ++i) EXPECT_LE(eig.values(i), eig.values(i + 1));
    const double scale = std::max(1.0, a.norm());
    EXPECT_LT((a * eig.vectors - eig.vectors * eig.values.asDiagonal()).norm(), kDecompositionTolerance * scale);
    EXPECT_LT((eig.vectors.transpose() * eig.vectors - SquareMatrix<N>::Identity()).norm(), kDecompositionTolerance);
  }
}

template <int N>
void check_eigenvalues_only(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  for (const int rank : {N + 2, N - 1, 0}) {
    const SquareMatrix<N> a = random_symmetric<N>(rng, rank);
    EXPECT_EQ(symmetric_eigenvalues<N>(a),
              (Eigen::SelfAdjointEigenSolver<SquareMatrix<N>>(a, Eigen::EigenvaluesOnly).eigenvalues()));
  }
}

TEST(SmallDecompositions, SymmetricEigenIsEigensBitForBit) {
  check_symmetric<2>(1);
  check_symmetric<3>(2);
  check_symmetric<4>(3);
  check_symmetric<6>(4);
  check_symmetric<10>(5);
  check_eigenvalues_only<2>(6);
  check_eigenvalues_only<4>(7);
}

TEST(SmallDecompositions, Svd3IsEigensBitForBit) {
  std::mt19937_64 rng(8);
  std::normal_distribution<double> g;
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::Matrix3d a;
    for (int i = 0; i < 9; ++i) a(i) = g(rng);
    if (trial % 4 == 1) a.col(2) = a.col(0) + a.col(1);  // rank 2
    if (trial % 4 == 2) a = a.col(0) * a.row(1);         // rank 1
    const Eigen::JacobiSVD<Eigen::Matrix3d> reference(a, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Svd3 svd = svd3(a);
    EXPECT_EQ(svd.u, reference.matrixU());
    EXPECT_EQ(svd.v, reference.matrixV());
    EXPECT_EQ(svd.singular_values, reference.singularValues());
    EXPECT_EQ(singular_values3(a), reference.singularValues());
    EXPECT_LT((svd.u * svd.singular_values.asDiagonal() * svd.v.transpose() - a).norm(),
              kDecompositionTolerance * std::max(1.0, a.norm()));
    EXPECT_GE(svd.singular_values(0), svd.singular_values(1));
    EXPECT_GE(svd.singular_values(1), svd.singular_values(2));
    EXPECT_GE(svd.singular_values(2), 0.0);
  }
}

}  // namespace
}  // namespace imualign
