#include "imualign/core/small_decompositions.h"
#include "imualign/geometry/rigid_registration_quat.h"

#include <cmath>
#include <string>
#include <vector>

#include "imualign/core/error.h"

namespace imualign {
namespace {

// Newton stops when the error left after its last step, e ~ f'' s^2 / (2 f') (quadratic convergence), moves the
// eigenvector by less than this many radians: e / (lambda_1 - lambda_2) <= e 4 lambda^2 / f'. Two orders below the
// 1e-12 rad at which the solver is tested against the SVD, and above rounding (~1e-16 lambda_1 / gap).
constexpr double kNewtonEigenvectorTolRad = 1e-14;
// Relative rounding of the quartic's value near lambda_1 (Horner over 4 terms of size ~lambda^4, det K by cofactors):
// a few units of 2.2e-16; the root then carries kQuarticRounding lambda^4 / f' of error.
constexpr double kQuarticRounding = 8.0 * std::numeric_limits<double>::epsilon();

/// adj(m) of a 4x4 matrix by Laplace expansion in 2x2 minors of rows (0, 1) and (2, 3): adj(m) m = det(m) I.
Eigen::Matrix4d adjugate(const Eigen::Matrix4d& m) {
  const double s0 = m(0, 0) * m(1, 1) - m(1, 0) * m(0, 1), s1 = m(0, 0) * m(1, 2) - m(1, 0) * m(0, 2);
  const double s2 = m(0, 0) * m(1, 3) - m(1, 0) * m(0, 3), s3 = m(0, 1) * m(1, 2) - m(1, 1) * m(0, 2);
  const double s4 = m(0, 1) * m(1, 3) - m(1, 1) * m(0, 3), s5 = m(0, 2) * m(1, 3) - m(1, 2) * m(0, 3);
  const double c5 = m(2, 2) * m(3, 3) - m(3, 2) * m(2, 3), c4 = m(2, 1) * m(3, 3) - m(3, 1) * m(2, 3);
  const double c3 = m(2, 1) * m(3, 2) - m(3, 1) * m(2, 2), c2 = m(2, 0) * m(3, 3) - m(3, 0) * m(2, 3);
  const double c1 = m(2, 0) * m(3, 2) - m(3, 0) * m(2, 2), c0 = m(2, 0) * m(3, 1) - m(3, 0) * m(2, 1);
  Eigen::Matrix4d a;
  a(0, 0) = m(1, 1) * c5 - m(1, 2) * c4 + m(1, 3) * c3;
  a(0, 1) = -m(0, 1) * c5 + m(0, 2) * c4 - m(0, 3) * c3;
  a(0, 2) = m(3, 1) * s5 - m(3, 2) * s4 + m(3, 3) * s3;
  a(0, 3) = -m(2, 1) * s5 + m(2, 2) * s4 - m(2, 3) * s3;
  a(1, 0) = -m(1, 0) * c5 + m(1, 2) * c2 - m(1, 3) * c1;
  a(1, 1) = m(0, 0) * c5 - m(0, 2) * c2 + m(0, 3) * c1;
  a(1, 2) = -m(3, 0) * s5 + m(3, 2) * s2 - m(3, 3) * s1;
  a(1, 3) = m(2, 0) * s5 - m(2, 2) * s2 + m(2, 3) * s1;
  a(2, 0) = m(1, 0) * c4 - m(1, 1) * c2 + m(1, 3) * c0;
  a(2, 1) = -m(0, 0) * c4 + m(0, 1) * c2 - m(0, 3) * c0;
  a(2, 2) = m(3, 0) * s4 - m(3, 1) * s2 + m(3, 3) * s0;
  a(2, 3) = -m(2, 0) * s4 + m(2, 1) * s2 - m(2, 3) * s0;
  a(3, 0) = -m(1, 0) * c3 + m(1, 1) * c1 - m(1, 2) * c0;
  a(3, 1) = m(0, 0) * c3 - m(0, 1) * c1 + m(0, 2) * c0;
  a(3, 2) = -m(3, 0) * s3 + m(3, 1) * s1 - m(3, 2) * s0;
  a(3, 3) = m(2, 0) * s3 - m(2, 1) * s1 + m(2, 2) * s0;
  return a;
}

/// Unit eigenvector of symmetric k for its simple eigenvalue lambda: the column of adj(k - lambda I) with the
/// largest diagonal entry (adj = prod_{j != 1} (lambda_j - lambda) v v^T, so that column is ~ v_i v with
/// v_i^2 >= 1/4), normalised.
Eigen::Vector4d adjugate_eigenvector(const Eigen::Matrix4d& k, double lambda) {
  const Eigen::Matrix4d a = adjugate(k - lambda * Eigen::Matrix4d::Identity());
  Eigen::Index best = 0;
  a.diagonal().cwiseAbs().maxCoeff(&best);
  const Eigen::Vector4d v = a.col(best);
  return v / v.norm();
}

Eigen::Quaterniond canonical_quaternion(const Eigen::Vector4d& wxyz) {
  const double s = wxyz[0] < 0.0 ? -1.0 : 1.0;
  return Eigen::Quaterniond(s * wxyz[0], s * wxyz[1], s * wxyz[2], s * wxyz[3]);
}

/// Fills the translation and RMS of a fit from centred sets and centroids (the residual is translation-free).
template <class Source, class Target>
void finish_fit(const Source& centred_source, const Target& centred_target, const Eigen::Vector3d& source_centroid,
                const Eigen::Vector3d& target_centroid, QuatRigidFit& fit) {
  const Eigen::Matrix3d r = fit.target_from_source_rotation.toRotationMatrix();
  fit.target_from_source_translation_m = target_centroid - r * source_centroid;
  double sum_sq = 0.0;
  for (Eigen::Index i = 0; i < centred_source.cols(); ++i)
    sum_sq += (r * centred_source.col(i) - centred_target.col(i)).squaredNorm();
  fit.rms_m = std::sqrt(sum_sq / double(centred_source.cols()));
  fit.ok = true;
}

}  // namespace

void QuatEigenOptions::validate() const {
  require(max_newton_iterations >= 0,
          "QuatEigenOptions: max_newton_iterations must be >= 0, got " + std::to_string(max_newton_iterations));
  require(std::isfinite(min_relative_gap) && min_relative_gap >= 0.0 && min_relative_gap < 1.0,
          "QuatEigenOptions: min_relative_gap must be in [0, 1), got " + std::to_string(min_relative_gap));
}

Eigen::Matrix4d horn_matrix(const Eigen::Matrix3d& b) {
  const double sxx = b(0, 0), sxy = b(0, 1), sxz = b(0, 2);
  const double syx = b(1, 0), syy = b(1, 1), syz = b(1, 2);
  const double szx = b(2, 0), szy = b(2, 1), szz = b(2, 2);
  Eigen::Matrix4d k;
  k << sxx + syy + szz, syz - szy, szx - sxz, sxy - syx,  //
      syz - szy, sxx - syy - szz, sxy + syx, szx + sxz,   //
      szx - sxz, sxy + syx, -sxx + syy - szz, syz + szy,  //
      sxy - syx, szx + sxz, syz + szy, -sxx - syy + szz;
  return k;
}

QuatRotation rotation_from_cross_covariance_eigen(const Eigen::Matrix3d& b) {
  const SymmetricEigen<4> eigen = symmetric_eigen<4>(horn_matrix(b));
  QuatRotation out;
  out.lambda_max = eigen.values[3];
  out.target_from_source = canonical_quaternion(eigen.vectors.col(3));
  out.used_eigensolver = true;
  return out;
}

QuatRotation rotation_from_cross_covariance(const Eigen::Matrix3d& b, double lambda_start,
                                            const QuatEigenOptions& options) {
  const Eigen::Matrix4d k = horn_matrix(b);
  const double frobenius_sq = b.squaredNorm();
  const double c2 = -2.0 * frobenius_sq;
  const double c1 = -8.0 * b.determinant();
  const double c0 = k.determinant();
  auto f = [&](double l) { return ((l * l + c2) * l + c1) * l + c0; };
  auto df = [&](double l) { return (4.0 * l * l + 2.0 * c2) * l + c1; };
  // lambda_max = s1 + s2 +- s3 <= sqrt(3) |B|_F: a start from above, where f is convex and increasing, converges
  // monotonically. A start below lambda_max is safe when f is convex from there on (lambda^2 >= -c2 / 6, f'' >= 0)
  // and f' > 0: the one root to its right is then the largest.
  const double upper = std::sqrt(3.0 * frobenius_sq);
  double lambda = upper;
  if (std::isfinite(lambda_start) && lambda_start < upper && lambda_start * lambda_start >= -c2 / 6.0 &&
      lambda_start > 0.0 && df(lambda_start) > 0.0)
    lambda = lambda_start;

  QuatRotation out;
  bool converged = false;
  for (int it = 1; it <= options.max_newton_iterations; ++it) {
    const double slope = df(lambda);
    if (!(slope > 0.0)) break;
    const double step = f(lambda) / slope;
    // 2 f'' s^2 lambda^2 <= tol f'^2, with f'' = 12 lambda^2 + 2 c2 and f' taken before the step (they change by a
    // relative O(s / gap), immaterial to a tolerance, and this keeps them off the iteration's dependency chain).
    const double curvature = 12.0 * lambda * lambda + 2.0 * c2;
    const double test = 2.0 * curvature * lambda * lambda;
    lambda -= step;
    out.newton_iterations = it;
    if (test * step * step <= kNewtonEigenvectorTolRad * slope * slope) {
      converged = true;
      break;
    }
  }
  // f'(lambda_1) = prod_{j>1} (lambda_1 - lambda_j) and lambda_1 - lambda_j <= 2 lambda_1 for j = 3, 4, so
  // f' / (4 lambda_1^3) is a lower bound of the relative gap (lambda_1 - lambda_2) / lambda_1.
  if (!converged || !(lambda > 0.0) || !(df(lambda) >= options.min_relative_gap * 4.0 * lambda * lambda * lambda)) {
    const int iterations = out.newton_iterations;
    out = rotation_from_cross_covariance_eigen(b);
    out.newton_iterations = iterations;
    return out;
  }
  // The quartic's root carries ~1e-16 lambda^4 / f' ~ 1e-16 s1^2 / s2 of rounding (the polynomial is worse conditioned
  // than the eigenproblem), which the adjugate passes to q as error / gap ~ 1e-16 (s1 / s2)^2 rad. The Rayleigh
  // quotient of that q has only ~gap |dq|^2 + 1e-16 lambda of error, and the adjugate at it brings q back to the
  // eigen-solver's ~1e-16 s1 / s2.
  // Refined only where that estimate, 4 kQuarticRounding lambda^6 / f'^2 rad, exceeds kNewtonEigenvectorTolRad.
  const Eigen::Vector4d first = adjugate_eigenvector(k, lambda);
  const double slope = df(lambda), lambda3 = lambda * lambda * lambda;
  if (4.0 * kQuarticRounding * lambda3 * lambda3 <= kNewtonEigenvectorTolRad * slope * slope) {
    out.lambda_max = lambda;
    out.target_from_source = canonical_quaternion(first);
    return out;
  }
  out.lambda_max = first.dot(k * first);
  out.target_from_source = canonical_quaternion(adjugate_eigenvector(k, out.lambda_max));
  return out;
}

RigidFit QuatRigidFit::as_rigid_fit() const {
  RigidFit fit;
  fit.ok = ok;
  fit.rms_m = rms_m;
  if (!ok) return fit;
  fit.target_from_source.linear() = target_from_source_rotation.toRotationMatrix();
  fit.target_from_source.translation() = target_from_source_translation_m;
  return fit;
}

QuatRigidFit fit_rigid_quat(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                            const QuatEigenOptions& options) {
  if (source.cols() != target.cols())
    throw InputError("fit_rigid_quat: source has " + std::to_string(source.cols()) + " points, target " +
                     std::to_string(target.cols()));
  std::vector<Eigen::Index> used;
  for (Eigen::Index i = 0; i < source.cols(); ++i)
    if (source.col(i).allFinite() && target.col(i).allFinite()) used.push_back(i);
  QuatRigidFit fit;
  const auto n = static_cast<Eigen::Index>(used.size());
  if (n < 3) return fit;
  Eigen::Matrix3Xd src(3, n), dst(3, n);
  for (Eigen::Index j = 0; j < n; ++j) {
    src.col(j) = source.col(used[static_cast<std::size_t>(j)]);
    dst.col(j) = target.col(used[static_cast<std::size_t>(j)]);
  }
  if (point_spread_ratio(src) < kMinPointSpreadRatio) return fit;
  const Eigen::Vector3d src_centroid = src.rowwise().mean();
  const Eigen::Vector3d dst_centroid = dst.rowwise().mean();
  const Eigen::Matrix3Xd src_c = src.colwise() - src_centroid;
  const Eigen::Matrix3Xd dst_c = dst.colwise() - dst_centroid;
  const Eigen::Matrix3d b = src_c * dst_c.transpose();
  // (sum |s|^2 + sum |t|^2) / 2 = lambda_max + sum |t - R s|^2 / 2 >= lambda_max: a start from above within the
  // residual, where sqrt(3) |B|_F can be 1.5 lambda_max for elongated clusters.
  fit.solver = rotation_from_cross_covariance(b, 0.5 * (src_c.squaredNorm() + dst_c.squaredNorm()), options);
  fit.target_from_source_rotation = fit.solver.target_from_source;
  finish_fit(src_c, dst_c, src_centroid, dst_centroid, fit);
  return fit;
}

ClusterRegistration::ClusterRegistration(const Eigen::Matrix3Xd& source, const QuatEigenOptions& options)
    : source_(source), options_(options) {
  options_.validate();
  source_finite_ = source_.allFinite();
  source_centroid_ = source_.cols() > 0 ? Eigen::Vector3d(source_.rowwise().mean()) : Eigen::Vector3d::Zero();
  centred_source_ = source_.colwise() - source_centroid_;
  source_sum_sq_ = centred_source_.squaredNorm();
  source_spread_ok_ = source_.cols() >= 3 && point_spread_ratio(source_) >= kMinPointSpreadRatio;
}

QuatRigidFit ClusterRegistration::fit(const Eigen::Matrix3Xd& target) {
  if (target.cols() != source_.cols())  // not require(): its message would be built on every frame
    throw InputError("ClusterRegistration::fit: source has " + std::to_string(source_.cols()) + " points, target " +
                     std::to_string(target.cols()));
  if (!source_finite_ || !target.allFinite()) return fit_rigid_quat(source_, target, options_);
  QuatRigidFit fit;
  if (!source_spread_ok_) return fit;
  const Eigen::Index n = source_.cols();
  Eigen::Vector3d target_centroid = Eigen::Vector3d::Zero();
  for (Eigen::Index i = 0; i < n; ++i) target_centroid += target.col(i);
  target_centroid /= double(n);
  // B = sum_i (s_i - s_bar)(t_i - t_bar)^T; the target is centred too, which keeps B's rounding relative to the
  // cluster size rather than to the lab coordinates.
  Eigen::Matrix3d b = Eigen::Matrix3d::Zero();
  double target_sum_sq = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector3d t = target.col(i) - target_centroid;
    b.noalias() += centred_source_.col(i) * t.transpose();
    target_sum_sq += t.squaredNorm();
  }
  // lambda_max = (sum |s|^2 + sum |t|^2 - sum |t - R s|^2) / 2: the previous frame's residual term is the warm start.
  const double half_sum_sq = 0.5 * (source_sum_sq_ + target_sum_sq);
  const double start = std::isfinite(last_deficit_) ? half_sum_sq - last_deficit_ : half_sum_sq;
  fit.solver = rotation_from_cross_covariance(b, start, options_);
  last_deficit_ = half_sum_sq - fit.solver.lambda_max;
  fit.target_from_source_rotation = fit.solver.target_from_source;
  finish_fit(centred_source_, target.colwise() - target_centroid, source_centroid_, target_centroid, fit);
  return fit;
}

}  // namespace imualign
