#include "imualign/core/small_decompositions.h"
#include "imualign/geometry/rigid_registration.h"

#include <Eigen/SVD>
#include <cmath>
#include <vector>

#include "imualign/core/error.h"
#include "imualign/geometry/rigid_registration_quat.h"

namespace imualign {
namespace {

bool column_finite(const Eigen::Matrix3Xd& m, Eigen::Index i) {
  return m.col(i).allFinite();
}

Eigen::Matrix3Xd finite_columns(const Eigen::Matrix3Xd& points) {
  std::vector<Eigen::Index> keep;
  for (Eigen::Index i = 0; i < points.cols(); ++i)
    if (column_finite(points, i)) keep.push_back(i);
  Eigen::Matrix3Xd out(3, static_cast<Eigen::Index>(keep.size()));
  for (std::size_t k = 0; k < keep.size(); ++k) out.col(static_cast<Eigen::Index>(k)) = points.col(keep[k]);
  return out;
}

double spread_ratio_of_finite(const Eigen::Matrix3Xd& p) {
  if (p.cols() < 2) return 0.0;
  const Eigen::Vector3d centroid = p.rowwise().mean();
  const Eigen::Matrix3Xd centred = p.colwise() - centroid;
  const Eigen::Vector3d sv = Eigen::JacobiSVD<Eigen::Matrix3Xd>(centred).singularValues();
  if (!(sv[0] > 0.0)) return 0.0;
  return sv[1] / sv[0];
}

}  // namespace

double point_spread_ratio(const Eigen::Matrix3Xd& points) {
  return spread_ratio_of_finite(finite_columns(points));
}

RigidFit fit_rigid(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target) {
  return fit_rigid_quat(source, target).as_rigid_fit();
}

RigidFit fit_rigid_svd(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target) {
  require(source.cols() == target.cols(), "fit_rigid_svd: source has " + std::to_string(source.cols()) +
                                              " points, target " + std::to_string(target.cols()));
  std::vector<Eigen::Index> used;
  for (Eigen::Index i = 0; i < source.cols(); ++i)
    if (column_finite(source, i) && column_finite(target, i)) used.push_back(i);
  RigidFit fit;
  const auto n = static_cast<Eigen::Index>(used.size());
  if (n < 3) {
    fit.rms_m = std::nan("");
    return fit;
  }
  Eigen::Matrix3Xd src(3, n), dst(3, n);
  for (Eigen::Index k = 0; k < n; ++k) {
    src.col(k) = source.col(used[k]);
    dst.col(k) = target.col(used[k]);
  }
  if (spread_ratio_of_finite(src) < kMinPointSpreadRatio) {
    fit.rms_m = std::nan("");
    return fit;
  }
  const Eigen::Vector3d src_centroid = src.rowwise().mean();
  const Eigen::Vector3d dst_centroid = dst.rowwise().mean();
  const Eigen::Matrix3Xd src_c = src.colwise() - src_centroid;
  const Eigen::Matrix3Xd dst_c = dst.colwise() - dst_centroid;
  // Kabsch: H = sum s_i t_i^T = U S V^T, R = V diag(1, 1, d) U^T with d = sign det(V U^T).
  const Eigen::Matrix3d h = src_c * dst_c.transpose();
  const Svd3 svd = svd3(h);
  const Eigen::Matrix3d& u = svd.u;
  const Eigen::Matrix3d& v = svd.v;
  Eigen::Vector3d d(1.0, 1.0, (v * u.transpose()).determinant() < 0.0 ? -1.0 : 1.0);
  const Eigen::Matrix3d r = v * d.asDiagonal() * u.transpose();
  fit.target_from_source.linear() = r;
  fit.target_from_source.translation() = dst_centroid - r * src_centroid;
  const Eigen::Matrix3Xd residual = (r * src).colwise() + fit.target_from_source.translation() - dst;
  fit.rms_m = std::sqrt(residual.colwise().squaredNorm().mean());
  fit.ok = true;
  return fit;
}

}  // namespace imualign
