#include "imualign/models/sphere_quadratic.h"

#include <algorithm>

namespace imualign {

double sphere_pair_quadratic(const Matrix6d& m, const SphereChart& femur, const SphereChart& tibia,
                             Eigen::Matrix4d& gauss_newton_matrix, Eigen::Vector4d& gradient,
                             Eigen::Matrix4d* hessian) {
  // Block by block: T is block-diagonal, so only 3x2 tangent blocks meet the 3x3 blocks of M.
  Eigen::Matrix<double, 3, 2> tf, tt;
  tf << femur.t1, femur.t2;
  tt << tibia.t1, tibia.t2;
  const Eigen::Matrix3d mff = m.topLeftCorner<3, 3>();
  const Eigen::Matrix3d mft = m.topRightCorner<3, 3>();
  const Eigen::Matrix3d mtt = m.bottomRightCorner<3, 3>();
  const Eigen::Vector3d mz_f = mff * femur.j + mft * tibia.j;
  const Eigen::Vector3d mz_t = mft.transpose() * femur.j + mtt * tibia.j;
  gauss_newton_matrix.topLeftCorner<2, 2>() = tf.transpose() * (mff * tf);
  gauss_newton_matrix.bottomRightCorner<2, 2>() = tt.transpose() * (mtt * tt);
  gauss_newton_matrix.topRightCorner<2, 2>() = tf.transpose() * (mft * tt);
  gauss_newton_matrix.bottomLeftCorner<2, 2>() = gauss_newton_matrix.topRightCorner<2, 2>().transpose();
  gradient.head<2>() = tf.transpose() * mz_f;
  gradient.tail<2>() = tt.transpose() * mz_t;
  const double mu_f = femur.j.dot(mz_f);
  const double mu_t = tibia.j.dot(mz_t);
  if (hessian) {
    *hessian = gauss_newton_matrix;
    hessian->diagonal() -= Eigen::Vector4d(mu_f, mu_f, mu_t, mu_t);
  }
  return std::max(0.0, 0.5 * (mu_f + mu_t));
}

}  // namespace imualign
