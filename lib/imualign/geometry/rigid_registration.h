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
/// Solved by the quaternion eigenproblem (geometry/rigid_registration_quat.h, Horn 1987).
RigidFit fit_rigid(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target);

/// The same least-squares fit by the 3x3 SVD of the cross-covariance with the det(V U^T) reflection correction
/// (Kabsch 1976): the reference implementation the quaternion solver is tested against.
RigidFit fit_rigid_svd(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target);

/// Second-largest singular value of the centred point set divided by its largest: ~0 for collinear (or
/// coincident) points. (The smallest singular value would be 0 for every planar set, e.g. any 3 markers,
/// which register fine.) Columns with a NaN are skipped; 0 for fewer than 2 usable points.
double point_spread_ratio(const Eigen::Matrix3Xd& points);

/// fit_rigid refuses source sets with point_spread_ratio below this: the rotation about the line through
/// (near-)collinear points is then undetermined. 1e-3 is a 0.1 mm offset from a line over a 10 cm cluster.
constexpr double kMinPointSpreadRatio = 1e-3;

}  // namespace imualign
