#pragma once
// Rigid registration by the quaternion eigenproblem (Horn 1987, JOSA A 4(4):629, Sec. 4; Davenport's q-method):
// the rotation maximising sum_i t_i . R s_i over centred point sets is the unit eigenvector q = (w, x, y, z) of the
// largest eigenvalue lambda_max of Horn's symmetric, traceless 4x4 matrix K(B), B = sum_i s_i t_i^T. lambda_max is
// the largest root of the characteristic quartic (QUEST, Shuster & Oh 1981; FLAE, Wu et al. 2018)
//   det(K - lambda I) = lambda^4 + c2 lambda^2 + c1 lambda + c0,  c2 = -2 |B|_F^2,  c1 = -8 det B,  c0 = det K,
// found by Newton; q is the best-conditioned column of adj(K - lambda_max I), recomputed once at q's Rayleigh quotient
// where the quartic's rounding would reach 1e-14 rad. The exact eigen-solver is the fallback where Newton does not
// converge or the top two eigenvalues nearly coincide. A unit q is always a proper rotation: a mirror-image target
// yields the same rotation as Kabsch with the det(V U^T) correction (lambda_max = s1 + s2 - s3 when det B < 0).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <limits>

#include "imualign/geometry/rigid_registration.h"

namespace imualign {

struct QuatEigenOptions {
  /// Newton steps on the characteristic quartic before falling back to the eigen-solver; default 10 (starts within
  /// the fit residual need 1-3; the bound sqrt(3) |B|_F, used without a start, up to 8 for elongated clusters).
  int max_newton_iterations = 10;
  /// lower bound of (lambda_1 - lambda_2) / lambda_1, dimensionless, below which the adjugate eigenvector is replaced
  /// by Eigen::SelfAdjointEigenSolver; default 1e-6 (the adjugate column then carries a relative error
  /// ~ 1e-16 / 1e-6 = 1e-10, and exactly coincident eigenvalues make it vanish).
  double min_relative_gap = 1e-6;
  void validate() const;
};

struct QuatRotation {
  Eigen::Quaterniond target_from_source = Eigen::Quaterniond::Identity();  ///< unit, w >= 0
  double lambda_max = 0.0;        ///< largest eigenvalue of K: sum_i t_i . R s_i at the optimum, m^2
  int newton_iterations = 0;      ///< Newton steps taken (also when the eigen-solver then took over)
  bool used_eigensolver = false;  ///< Newton did not converge or the top eigenvalues nearly coincide
};

/// Horn's K for B = sum_i s_i t_i^T (source s, target t, centred), quaternion order (w, x, y, z).
Eigen::Matrix4d horn_matrix(const Eigen::Matrix3d& b);

/// Rotation maximising trace(R B), i.e. minimising sum_i |t_i - R s_i|^2. `lambda_start` (m^2) seeds Newton, e.g. the
/// previous frame's lambda_max; it is used only where Newton from it provably converges to the largest root (at or
/// right of the quartic's inflection point with positive slope), otherwise the bound sqrt(3) |B|_F >= lambda_max is.
QuatRotation rotation_from_cross_covariance(const Eigen::Matrix3d& b,
                                            double lambda_start = std::numeric_limits<double>::quiet_NaN(),
                                            const QuatEigenOptions& options = {});

/// Exact-eigen-solver reference of rotation_from_cross_covariance (Eigen::SelfAdjointEigenSolver<Matrix4d>).
QuatRotation rotation_from_cross_covariance_eigen(const Eigen::Matrix3d& b);

/// A rigid fit with its rotation as the solver's quaternion (no matrix round trip) and the solver's diagnostics.
struct QuatRigidFit {
  Eigen::Quaterniond target_from_source_rotation = Eigen::Quaterniond::Identity();  ///< unit, w >= 0
  Eigen::Vector3d target_from_source_translation_m = Eigen::Vector3d::Zero();
  double rms_m = std::numeric_limits<double>::quiet_NaN();  ///< RMS residual distance, metres; NaN when !ok
  bool ok = false;      ///< false when fewer than 3 points or the source points are (near-)collinear
  QuatRotation solver;  ///< lambda_max, Newton iterations, eigen-solver fallback
  RigidFit as_rigid_fit() const;
};

/// fit_rigid by the quaternion solver: same semantics (NaN columns skipped, ok = false for fewer than 3 points or
/// point_spread_ratio below kMinPointSpreadRatio).
QuatRigidFit fit_rigid_quat(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                            const QuatEigenOptions& options = {});

/// Repeated registration of one source cluster onto many target frames (cluster tracking): the centred source, its
/// centroid, squared size and spread check are computed once; each fit warm-starts Newton from the previous full-set
/// frame's lambda_max. Frames with a NaN target column go through fit_rigid_quat on the finite subset.
class ClusterRegistration {
 public:
  explicit ClusterRegistration(const Eigen::Matrix3Xd& source, const QuatEigenOptions& options = {});
  /// Same result as fit_rigid_quat(source, target) up to rounding; target has the source's column count.
  QuatRigidFit fit(const Eigen::Matrix3Xd& target);
  Eigen::Index size() const { return source_.cols(); }

 private:
  Eigen::Matrix3Xd source_;
  Eigen::Matrix3Xd centred_source_;
  Eigen::Vector3d source_centroid_;
  double source_sum_sq_ = 0.0;  ///< sum_i |s_i - s_bar|^2, m^2
  bool source_finite_ = false;
  bool source_spread_ok_ = false;
  /// (sum |s|^2 + sum |t|^2) / 2 - lambda_max of the previous full-set frame, m^2: n rms^2 / 2, which changes slowly
  double last_deficit_ = std::numeric_limits<double>::quiet_NaN();
  QuatEigenOptions options_;
};

}  // namespace imualign
