#pragma once
// A quadratic form on a pair of unit axes: f(z) = 1/2 z^T M z, z = (j_F, j_T) on S^2 x S^2, M (6x6) symmetric
// positive semi-definite. Eq. (3)'s cost is of this form (M = sum A_t^T A_t, hinge.cpp), so its Gauss-Newton
// quantities and its exact Hessian cost O(1) once M is known.
//
// In the charts (sphere_chart.h) centred at z, with T = blockdiag([t1_F t2_F], [t1_T t2_T]):
//   gradient            g = T^T M z
//   Gauss-Newton matrix G = T^T M T           (J^T J: the residuals are linear in z)
//   Hessian             H = G - diag(mu_F, mu_F, mu_T, mu_T),  mu_B = j_B . (M z)_B
// The correction comes from the retraction's curvature: d^2 j(a, b) / da^2 = d^2 j / db^2 = -j and d^2 j / da db = 0
// at the centre, so the second derivative of f along the chart picks up g_B . (-j_B). At a zero-residual minimum
// mu = 0 and Gauss-Newton is Newton; at a large-residual minimum (Eq. 3's flipped-tibia one) G overstates the
// curvature by mu and Gauss-Newton converges only linearly, which the exact Hessian avoids.
#include <Eigen/Core>

#include "imualign/models/sphere_chart.h"

namespace imualign {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

/// f at the chart centres (clamped at 0 against rounding); fills G and g, and H when `hessian` is given.
double sphere_pair_quadratic(const Matrix6d& m, const SphereChart& femur, const SphereChart& tibia,
                             Eigen::Matrix4d& gauss_newton_matrix, Eigen::Vector4d& gradient,
                             Eigen::Matrix4d* hessian = nullptr);

}  // namespace imualign
