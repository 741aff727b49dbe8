#include "imualign/models/sphere_quadratic.h"

#include <gtest/gtest.h>

#include "support/matchers.h"

namespace imualign {
namespace {

using testing::SeededRng;

// Central differences of f(retract(...)) with step h = 1e-4: truncation ~h^2 = 1e-8 of the scale |M|, rounding
// ~1e-16 / h = 1e-12 (gradient) and ~1e-16 / h^2 = 1e-8 (Hessian) of it; the bounds leave two to three decades.
constexpr double kStep = 1e-4;
constexpr double kGradientTol = 1e-6;
constexpr double kHessianTol = 1e-5;

// A random positive semi-definite M = sum A_t^T A_t with Eq. (3)'s residual structure e_t = A_t z.
Matrix6d random_moment(SeededRng& rng, int samples) {
  Matrix6d m = Matrix6d::Zero();
  for (int t = 0; t < samples; ++t) {
    Eigen::Matrix<double, 3, 6> a;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 6; ++c) a(r, c) = rng.uniform(-1.0, 1.0);
    }
    m.noalias() += a.transpose() * a;
  }
  return m;
}

double value_at(const Matrix6d& m, const SphereChart& cf, const SphereChart& ct, const Eigen::Vector4d& x) {
  Eigen::Matrix<double, 6, 1> z;
  z << retract(cf, x(0), x(1)), retract(ct, x(2), x(3));
  return 0.5 * z.dot(m * z);
}

TEST(SpherePairQuadratic, GradientAndHessianMatchCentralDifferences) {
  SeededRng rng(5);
  for (int trial = 0; trial < 20; ++trial) {
    const Matrix6d m = random_moment(rng, 10);
    const SphereChart cf = chart_at(rng.unit_vector());
    const SphereChart ct = chart_at(rng.unit_vector());
    Eigen::Matrix4d g_matrix, hessian;
    Eigen::Vector4d gradient;
    const double f = sphere_pair_quadratic(m, cf, ct, g_matrix, gradient, &hessian);
    EXPECT_NEAR(f, value_at(m, cf, ct, Eigen::Vector4d::Zero()), 1e-12 * f);
    const double scale = m.norm();
    for (int i = 0; i < 4; ++i) {
      const Eigen::Vector4d ei = kStep * Eigen::Vector4d::Unit(i);
      const double d1 = (value_at(m, cf, ct, ei) - value_at(m, cf, ct, -ei)) / (2.0 * kStep);
      EXPECT_NEAR(gradient(i), d1, kGradientTol * scale) << "gradient " << i;
      for (int j = 0; j < 4; ++j) {
        const Eigen::Vector4d ej = kStep * Eigen::Vector4d::Unit(j);
        const double d2 = (value_at(m, cf, ct, ei + ej) - value_at(m, cf, ct, ei - ej) - value_at(m, cf, ct, ej - ei) +
                           value_at(m, cf, ct, -ei - ej)) /
                          (4.0 * kStep * kStep);
        EXPECT_NEAR(hessian(i, j), d2, kHessianTol * scale) << "Hessian " << i << "," << j;
      }
    }
  }
}

TEST(SpherePairQuadratic, GaussNewtonMatrixIsJTJOfTheLinearResiduals) {
  // e_t(x) = A_t z(x): J^T J = sum (A_t T)^T (A_t T), summed directly, against the block formula from M.
  SeededRng rng(6);
  for (int trial = 0; trial < 10; ++trial) {
    Matrix6d m = Matrix6d::Zero();
    Eigen::Matrix4d direct = Eigen::Matrix4d::Zero();
    const SphereChart cf = chart_at(rng.unit_vector());
    const SphereChart ct = chart_at(rng.unit_vector());
    Eigen::Matrix<double, 6, 4> tangents = Eigen::Matrix<double, 6, 4>::Zero();
    tangents.block<3, 1>(0, 0) = cf.t1;
    tangents.block<3, 1>(0, 1) = cf.t2;
    tangents.block<3, 1>(3, 2) = ct.t1;
    tangents.block<3, 1>(3, 3) = ct.t2;
    for (int t = 0; t < 8; ++t) {
      Eigen::Matrix<double, 3, 6> a;
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 6; ++c) a(r, c) = rng.uniform(-1.0, 1.0);
      }
      m.noalias() += a.transpose() * a;
      const Eigen::Matrix<double, 3, 4> jac = a * tangents;
      direct.noalias() += jac.transpose() * jac;
    }
    Eigen::Matrix4d g_matrix;
    Eigen::Vector4d gradient;
    sphere_pair_quadratic(m, cf, ct, g_matrix, gradient);
    EXPECT_LT((g_matrix - direct).norm(), 1e-12 * direct.norm());
  }
}

}  // namespace
}  // namespace imualign
