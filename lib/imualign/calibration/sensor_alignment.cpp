#include "imualign/core/small_decompositions.h"
#include "imualign/calibration/sensor_alignment.h"

#include <cmath>
#include <limits>
#include <span>

#include "imualign/core/error.h"
#include "imualign/geometry/rotation.h"

namespace imualign {
namespace {

/// A centred cross-covariance below this fraction of sum |a||s| is rounding left by the centring of a constant
/// rate (relative rounding ~1e-16 per sample, summed over up to ~1e5 samples), not motion.
constexpr double kCancellationFloor = 1e-10;

/// Left product matrix of the pure quaternion (0, v): (0, v) (x) q = L(v) q, components (w, x, y, z).
Eigen::Matrix4d left_matrix(const Eigen::Vector3d& v) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
  m.block<1, 3>(0, 1) = -v.transpose();
  m.block<3, 1>(1, 0) = v;
  m.block<3, 3>(1, 1) = skew(v);
  return m;
}

/// Right product matrix of the pure quaternion (0, v): q (x) (0, v) = R(v) q.
Eigen::Matrix4d right_matrix(const Eigen::Vector3d& v) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
  m.block<1, 3>(0, 1) = -v.transpose();
  m.block<3, 1>(1, 0) = v;
  m.block<3, 3>(1, 1) = -skew(v);
  return m;
}

/// Hol (2011), Thm 4.1: the unit q minimising sum |a_i - q b_i q*|^2 maximises q^T A q with
/// A = -sum L(a_i) R(b_i). A is bilinear in (a_i, b_i), so it depends on the data only through the
/// correlation C = sum a_i b_i^T: A = -sum_jk C_jk L(e_j) R(e_k).
Eigen::Quaterniond rotation_from_correlation(const Eigen::Matrix3d& correlation) {
  Eigen::Matrix4d a = Eigen::Matrix4d::Zero();
  for (int j = 0; j < 3; ++j)
    for (int k = 0; k < 3; ++k)
      if (correlation(j, k) != 0.0)
        a -= correlation(j, k) * left_matrix(Eigen::Vector3d::Unit(j)) * right_matrix(Eigen::Vector3d::Unit(k));
  // Eigenvalues ascend: the last is the largest.
  const Eigen::Vector4d q = symmetric_eigen<4>(0.5 * (a + a.transpose())).vectors.col(3);
  Eigen::Quaterniond out(q[0], q[1], q[2], q[3]);
  out.normalize();
  if (out.w() < 0.0) out.coeffs() = -out.coeffs();
  return out;
}

/// One segment reduced to what the alternation needs: the samples used and their sums.
struct PreparedSegment {
  Series3 a;                                              ///< filtered omega_in_ct of the samples used
  Series3 s;                                              ///< filtered omega_in_sensor of the samples used
  Eigen::Matrix3d correlation = Eigen::Matrix3d::Zero();  ///< sum a s^T
  Eigen::Vector3d mean_a = Eigen::Vector3d::Zero();
  Eigen::Vector3d mean_s = Eigen::Vector3d::Zero();
  int count = 0;
};

PreparedSegment prepare(const AlignmentSegmentRef& seg, std::size_t index, double sample_rate_hz,
                        const AlignmentOptions& options) {
  const Eigen::Index n = seg.omega_in_sensor.rows();
  const std::string name = "alignment segment " + std::to_string(index);
  require(seg.omega_in_ct.rows() == n, name + ": omega_in_ct has " + std::to_string(seg.omega_in_ct.rows()) +
                                           " samples, omega_in_sensor " + std::to_string(n));
  require(
      seg.valid.empty() || static_cast<Eigen::Index>(seg.valid.size()) == n,
      name + ": valid mask has " + std::to_string(seg.valid.size()) + " entries for " + std::to_string(n) + " samples");
  ValidMask use(static_cast<std::size_t>(n), 0);
  for (Eigen::Index t = 0; t < n; ++t)
    use[t] = (seg.valid.empty() || seg.valid[t]) && seg.omega_in_sensor.row(t).allFinite() &&
             seg.omega_in_ct.row(t).allFinite();
  PreparedSegment p;
  if (options.filter_inputs) {
    p.a = filtfilt_lowpass(seg.omega_in_ct, sample_rate_hz, options.low_pass, use);
    p.s = filtfilt_lowpass(seg.omega_in_sensor, sample_rate_hz, options.low_pass, use);
  } else {
    p.a = seg.omega_in_ct;
    p.s = seg.omega_in_sensor;
  }
  // The samples used, moved to the front in place (row k <= t), then the rest dropped.
  Eigen::Index k = 0;
  for (Eigen::Index t = 0; t < n; ++t) {
    if (!use[t]) continue;
    if (k != t) {
      p.a.row(k) = p.a.row(t);
      p.s.row(k) = p.s.row(t);
    }
    ++k;
  }
  p.count = static_cast<int>(k);
  if (k != n) {
    p.a.conservativeResize(k, 3);
    p.s.conservativeResize(k, 3);
  }
  if (p.count > 0) {
    p.correlation = p.a.transpose() * p.s;
    p.mean_a = p.a.colwise().mean().transpose();
    p.mean_s = p.s.colwise().mean().transpose();
  }
  return p;
}

/// The pooled fit of `prepared` (one rotation, one bias per segment).
AlignmentResult solve(std::span<const PreparedSegment> prepared, const AlignmentOptions& options) {
  AlignmentResult result;
  result.bias_in_sensor.assign(prepared.size(), Eigen::Vector3d::Zero());
  for (const auto& p : prepared) {
    result.samples_used += p.count;
    for (Eigen::Index t = 0; t < p.count; ++t) result.moving_samples += p.a.row(t).norm() > options.min_rate_rad_s;
  }
  if (result.samples_used == 0) {
    result.termination = "no valid samples";
    return result;
  }

  // Identifiability from the cross-covariance of the two signals (centred per segment when each segment has
  // its own bias, since a constant rate is then absorbed by the bias).
  Eigen::Matrix3d cross = Eigen::Matrix3d::Zero();
  double magnitude = 0.0;  // sum |a| |s|: the scale against which centring cancels
  for (const auto& p : prepared) {
    cross += p.correlation;
    if (options.estimate_bias) cross -= double(p.count) * p.mean_a * p.mean_s.transpose();
    magnitude += (p.a.rowwise().norm().array() * p.s.rowwise().norm().array()).sum();
  }
  const Eigen::Vector3d sv = singular_values3(cross);
  result.direction_ratio = sv[0] > kCancellationFloor * magnitude ? sv[1] / sv[0] : 0.0;
  result.identifiable =
      result.moving_samples >= options.min_moving_samples && result.direction_ratio >= options.min_direction_ratio;

  // Alternation: R from pairs (a, s - b_k); then b_k = mean_k(s - R^T a). Both steps only need per-segment sums:
  // sum a (s - b)^T = C_k - n_k mean_a b^T.
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  if (!options.estimate_bias) {
    result.ct_from_sensor = rotation_from_correlation(cross);
    result.iterations = 1;
    result.converged = true;
    result.termination = "closed form (bias not estimated)";
  } else {
    std::vector<Eigen::Vector3d>& bias = result.bias_in_sensor;
    double change = std::numeric_limits<double>::infinity();
    for (int it = 1; it <= options.max_iterations; ++it) {
      Eigen::Matrix3d correlation = Eigen::Matrix3d::Zero();
      for (std::size_t k = 0; k < prepared.size(); ++k)
        correlation += prepared[k].correlation - double(prepared[k].count) * prepared[k].mean_a * bias[k].transpose();
      const Eigen::Quaterniond next = rotation_from_correlation(correlation);
      if (it > 1) change = rad_from_deg(rotation_angle_between_deg(q, next));
      q = next;
      const Eigen::Matrix3d r = q.toRotationMatrix();
      for (std::size_t k = 0; k < prepared.size(); ++k)
        bias[k] = prepared[k].count > 0 ? Eigen::Vector3d(prepared[k].mean_s - r.transpose() * prepared[k].mean_a)
                                        : Eigen::Vector3d::Zero();
      result.iterations = it;
      if (change < options.tolerance_rad) {
        result.converged = true;
        break;
      }
    }
    result.ct_from_sensor = q;
    result.termination = result.converged ? "rotation change below tolerance" : "max_iterations reached";
  }

  const Eigen::Matrix3d r = result.ct_from_sensor.toRotationMatrix();
  double sum_sq = 0.0;
  for (std::size_t k = 0; k < prepared.size(); ++k) {
    const auto& p = prepared[k];
    const Eigen::RowVector3d b = result.bias_in_sensor[k].transpose();
    sum_sq += (p.a - (p.s.rowwise() - b) * r.transpose()).squaredNorm();
  }
  result.residual_rms_rad_s = std::sqrt(sum_sq / result.samples_used);
  return result;
}

}  // namespace

void AlignmentOptions::validate() const {
  require(max_iterations >= 1, "alignment: max_iterations must be >= 1, got " + std::to_string(max_iterations));
  require(std::isfinite(tolerance_rad) && tolerance_rad > 0.0, "alignment: tolerance_rad must be positive");
  require(std::isfinite(min_rate_rad_s) && min_rate_rad_s >= 0.0, "alignment: min_rate_rad_s must be >= 0");
  require(min_moving_samples >= 1, "alignment: min_moving_samples must be >= 1");
  require(std::isfinite(min_direction_ratio) && min_direction_ratio >= 0.0 && min_direction_ratio < 1.0,
          "alignment: min_direction_ratio must lie in [0, 1)");
}

Eigen::Quaterniond rotation_from_vector_pairs(const Series3& a, const Series3& b, const ValidMask& valid) {
  require(a.rows() == b.rows(),
          "rotation_from_vector_pairs: a has " + std::to_string(a.rows()) + " rows, b " + std::to_string(b.rows()));
  require(valid.empty() || static_cast<Eigen::Index>(valid.size()) == a.rows(),
          "rotation_from_vector_pairs: valid mask length differs from the data");
  Eigen::Matrix3d correlation = Eigen::Matrix3d::Zero();
  for (Eigen::Index t = 0; t < a.rows(); ++t)
    if ((valid.empty() || valid[t]) && a.row(t).allFinite() && b.row(t).allFinite())
      correlation += a.row(t).transpose() * b.row(t);
  return rotation_from_correlation(correlation);
}

AlignmentResult estimate_sensor_alignment(const std::vector<AlignmentSegment>& segments, double sample_rate_hz,
                                          const AlignmentOptions& options) {
  options.validate();
  if (options.filter_inputs) options.low_pass.validate(sample_rate_hz);
  std::vector<PreparedSegment> prepared;
  prepared.reserve(segments.size());
  for (std::size_t i = 0; i < segments.size(); ++i)
    prepared.push_back(prepare({segments[i].omega_in_sensor, segments[i].omega_in_ct, segments[i].valid}, i,
                               sample_rate_hz, options));
  return solve(prepared, options);
}

PooledAndEachAlignment estimate_sensor_alignment_pooled_and_each(const std::vector<AlignmentSegmentRef>& segments,
                                                                 double sample_rate_hz,
                                                                 const AlignmentOptions& options) {
  options.validate();
  if (options.filter_inputs) options.low_pass.validate(sample_rate_hz);
  std::vector<PreparedSegment> prepared;
  prepared.reserve(segments.size());
  for (std::size_t i = 0; i < segments.size(); ++i)
    prepared.push_back(prepare(segments[i], i, sample_rate_hz, options));
  PooledAndEachAlignment out;
  out.pooled = solve(prepared, options);
  out.each.reserve(prepared.size());
  for (std::size_t i = 0; i < prepared.size(); ++i)
    out.each.push_back(solve(std::span<const PreparedSegment>(&prepared[i], 1), options));
  return out;
}

}  // namespace imualign
