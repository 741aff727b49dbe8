#pragma once
// Least-squares rigid registration of corresponding point sets (Kabsch 1976; Umeyama 1991 without scale).
#include <Eigen/Core>
#include <Eigen/Geometry>

namespace imualign {

struct RigidFit {
  Eigen::Isometry3d target_from_source = Eigen::Isometry3d::Identity();  ///< proper rotation (det +1)
  double rms_m = 0.0;  ///< root-mean-square residual distance after the fit, metres
  bool ok = false;     ///< false when fewer than 3 points or the source points are (near-)collinear
};

/// Fits target_i ~ R source_i + t over columns i. Columns with a NaN in either set are skipped.
RigidFit fit_rigid(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target);

/// Smallest singular value of the centred point set divided by its largest: ~0 for collinear points.
double point_spread_ratio(const Eigen::Matrix3Xd& points);

}  // namespace imualign
