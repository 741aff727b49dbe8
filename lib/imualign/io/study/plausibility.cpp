#include "imualign/io/study/plausibility.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <tuple>
#include <vector>

#include "imualign/core/error.h"
#include "imualign/core/numeric_constants.h"
#include "imualign/core/summed_rows.h"

namespace imualign {

void PlausibilityLimits::validate() const {
  for (double v : {gyroscope_rad_s, accelerometer_m_s2, marker_m, specimen_m, cluster_fit_m, alignment_spread_deg})
    require(std::isfinite(v) && v > 0.0, "limits: every limit must be a positive number");
  // The models and the orientation stage refuse readings beyond core/physical_limits.h's ranges whatever a study
  // says, so a higher limit here would only move the error from the reader (file, line) to a model (a sample index).
  require(gyroscope_rad_s <= kMaxGyroscope_rad_s,
          fmt::format("limits: the gyroscope limit must be at most {:g} deg/s, got {:g}", kMaxGyroscope_deg_s,
                      gyroscope_rad_s / kDegToRad));
  require(accelerometer_m_s2 <= kMaxAccelerometer_m_s2,
          fmt::format("limits: the accelerometer limit must be at most {:g} g, got {:g}",
                      kMaxAccelerometer_g, accelerometer_m_s2 / kStandardGravity_m_s2));
  require(std::isfinite(rate_tolerance) && rate_tolerance > 0.0 && rate_tolerance < 0.5,
          "limits: rate_tolerance must be in (0, 0.5)");
}

std::string to_string(OnImplausible v) { return v == OnImplausible::error ? "error" : "gap"; }

namespace {

// A lag of gyro_to_tilt_ratio and gyro_gravity_fit: samples [begin, begin + lag) of the gyroscope, between two
// quasi-static accelerometer samples whose gravity directions (unit vectors) are `from` and `to`, `tilt` apart.
struct GravityLag {
  Eigen::Index begin = 0;
  Eigen::Vector3d from, to;
  double tilt = 0.0;
  Eigen::Vector3d turn;  ///< sum of omega dt over the lag, rad
};

constexpr long kMinGravityLags = 10;

// The lags of 0.5 s (half overlapping) that both checks judge: |a| within 20 % of g at both ends, gravity turned by
// at least 0.1 rad, every gyroscope sample in between finite.
std::vector<GravityLag> gravity_lags(const Series3& gyr_rad_s, const Series3& acc_m_s2, double sample_rate_hz,
                                     Eigen::Index& lag) {
  constexpr double kQuasiStatic = 0.2, kMinTilt_rad = 0.1;
  std::vector<GravityLag> lags;
  lag = 0;
  if (!(sample_rate_hz > 0.0)) return lags;
  lag = static_cast<Eigen::Index>(std::max(1.0, std::round(kGyroTiltLag_s * sample_rate_hz)));
  const Eigen::Index n = std::min(gyr_rad_s.rows(), acc_m_s2.rows());
  const auto quasi_static = [&](Eigen::Index k) {
    return acc_m_s2.row(k).allFinite() &&
           std::abs(acc_m_s2.row(k).norm() - kStandardGravity_m_s2) <= kQuasiStatic * kStandardGravity_m_s2;
  };
  for (Eigen::Index t = 0; t + lag < n; t += std::max<Eigen::Index>(1, lag / 2)) {
    if (!quasi_static(t) || !quasi_static(t + lag)) continue;
    const Eigen::Vector3d a0 = acc_m_s2.row(t).transpose().normalized();
    const Eigen::Vector3d a1 = acc_m_s2.row(t + lag).transpose().normalized();
    const double tilt = std::atan2(a0.cross(a1).norm(), a0.dot(a1));
    if (tilt < kMinTilt_rad) continue;
    const std::optional<Eigen::Vector3d> sum = summed_rows(gyr_rad_s, t, t + lag);
    if (!sum) continue;
    lags.push_back({t, a0, a1, tilt, *sum / sample_rate_hz});
  }
  return lags;
}

// The squared angle between gravity's direction at the lag's end and its direction at the start turned by the
// gyroscope times `scale`: each sample turns the sensor frame by phi = scale * omega dt, so a fixed direction turns
// by -phi in it, sample after sample in time order (Rodrigues' formula, exact for any angle). Integrating sample by
// sample matters: one rotation by the summed vector ignores that the axis moves, and a gyroscope 57 times too
// large then wraps around to near the right direction often enough to look half plausible.
double squared_prediction_error(const Series3& gyr_rad_s, const GravityLag& g, Eigen::Index lag, double scale_dt) {
  Eigen::Vector3d v = g.from;
  for (Eigen::Index k = g.begin; k < g.begin + lag; ++k) {
    const Eigen::Vector3d phi = scale_dt * gyr_rad_s.row(k).transpose();
    const double angle = phi.norm();
    if (!(angle > 0.0)) continue;
    const Eigen::Vector3d axis = phi / angle;
    const double c = std::cos(angle), s = std::sin(angle);
    v = c * v - s * axis.cross(v) + (1.0 - c) * axis.dot(v) * axis;
  }
  const double e = std::atan2(v.cross(g.to).norm(), v.dot(g.to));
  return e * e;
}

}  // namespace

GyroTiltRatio gyro_to_tilt_ratio(const Series3& gyr_rad_s, const Series3& acc_m_s2, double sample_rate_hz) {
  GyroTiltRatio out;
  Eigen::Index lag = 0;
  const std::vector<GravityLag> lags = gravity_lags(gyr_rad_s, acc_m_s2, sample_rate_hz, lag);
  double turned = 0.0, tilted = 0.0;
  for (const GravityLag& g : lags) {
    turned += g.turn.squaredNorm();
    tilted += g.tilt * g.tilt;
  }
  out.lags = static_cast<long>(lags.size());
  if (out.lags >= kMinGravityLags) out.ratio = std::sqrt(turned / tilted);
  return out;
}

GyroGravityFit gyro_gravity_fit(const Series3& gyr_rad_s, const Series3& acc_m_s2, double sample_rate_hz) {
  GyroGravityFit out;
  Eigen::Index lag = 0;
  const std::vector<GravityLag> lags = gravity_lags(gyr_rad_s, acc_m_s2, sample_rate_hz, lag);
  out.lags = static_cast<long>(lags.size());
  if (out.lags < kMinGravityLags) return out;
  const auto misfit = [&](const std::vector<GravityLag>& over, double scale) {
    double err = 0.0, tilted = 0.0;
    for (const GravityLag& g : over) {
      err += squared_prediction_error(gyr_rad_s, g, lag, scale / sample_rate_hz);
      tilted += g.tilt * g.tilt;
    }
    return std::sqrt(err / tilted);
  };
  out.misfit = misfit(lags, 1.0);
  out.misfit_reversed = misfit(lags, -1.0);
  if (!(out.misfit > kMaxGyroGravityMisfit)) return out;
  // The scan uses at most this many lags, spread evenly over the recording (an hour has ~14,000), so that it costs
  // at most 161 x 400 lags' rotations.
  constexpr std::size_t kMaxScanLags = 400;
  std::vector<GravityLag> scan;
  for (std::size_t i = 0; i < std::min(kMaxScanLags, lags.size()); ++i)
    scan.push_back(lags[i * lags.size() / std::min(kMaxScanLags, lags.size())]);
  // Scales 10^(k/40), k = -80..80: 0.01 to 100 in steps of 6 %, so that a unit factor within the range (57.3,
  // 1/57.3, 9.81, ...) falls within 3 % of a grid point.
  out.best_misfit = std::numeric_limits<double>::infinity();
  for (int k = -80; k <= 80; ++k) {
    const double scale = std::pow(10.0, k / 40.0);
    const double m = misfit(scan, scale);
    if (m < out.best_misfit) {
      out.best_misfit = m;
      out.best_scale = scale;
    }
  }
  return out;
}

std::string gyro_gravity_problem(const Series3& gyr_rad_s, const Series3& acc_m_s2, double sample_rate_hz) {
  return gyro_gravity_problem(gyro_to_tilt_ratio(gyr_rad_s, acc_m_s2, sample_rate_hz),
                              gyro_gravity_fit(gyr_rad_s, acc_m_s2, sample_rate_hz));
}

std::string gyro_gravity_problem(const GyroTiltRatio& r, const GyroGravityFit& f) {
  if (std::isfinite(r.ratio) && r.ratio < kMinGyroToTiltRatio)
    return fmt::format("the gyroscope turns {:.3g} times as far as gravity turns in the accelerometer (RMS over {} "
                       "lags of {:g} s), but a rotation tilts the sensor by at most its own angle (expected 1 or "
                       "more, at least {:.3g}): check the gyroscope's unit (rad/s read as deg/s gives 0.0175)",
                       r.ratio, r.lags, kGyroTiltLag_s, kMinGyroToTiltRatio);
  // The sign first: a negated gyroscope can also pass kMaxGyroGravityMisfit, and then the unit is not the cause.
  if (f.misfit > kMinReversedSignGain * f.misfit_reversed)
    return fmt::format("turned by the gyroscope, gravity's direction misses where the accelerometer finds it {:.3g} "
                       "times as far as it tilts (RMS over {} lags of {:g} s), but only {:.3g} times with the "
                       "gyroscope's sign reversed, where a gyroscope of the right sign always fits better than "
                       "reversed: the gyroscope turns the wrong way against the accelerometer; check the sign of "
                       "the gyroscope's axes (x, y and z all negated, or an export of the opposite rotation "
                       "convention) and that the accelerometer's axes are the gyroscope's (one negated axis "
                       "gives this too)",
                       f.misfit, f.lags, kGyroTiltLag_s, f.misfit_reversed);
  if (!(f.misfit > kMaxGyroGravityMisfit)) return "";
  return fmt::format("turned by the gyroscope, gravity's direction misses where the accelerometer finds it {:.3g} "
                     "times as far as it tilts (RMS over {} lags of {:g} s), where a gyroscope in the right unit "
                     "misses by less than the tilt (at most {:g} times it) and not turning at all misses by exactly "
                     "the tilt; the gyroscope fits best at {:.3g} times its values (misfit {:.3g}): check the "
                     "gyroscope's unit (deg/s read as rad/s is 57.3 times too large), and that its axes are the "
                     "accelerometer's",
                     f.misfit, f.lags, kGyroTiltLag_s, kMaxGyroGravityMisfit, f.best_scale, f.best_misfit);
}

double median_acceleration_norm(const Series3& acc_m_s2) {
  std::vector<double> norms;
  norms.reserve(static_cast<std::size_t>(acc_m_s2.rows()));
  for (Eigen::Index i = 0; i < acc_m_s2.rows(); ++i)
    if (acc_m_s2.row(i).allFinite()) norms.push_back(acc_m_s2.row(i).norm());
  if (norms.empty() || std::all_of(norms.begin(), norms.end(), [](double v) { return v == 0.0; }))
    return std::numeric_limits<double>::quiet_NaN();
  const auto mid = norms.begin() + static_cast<long>(norms.size() / 2);
  std::nth_element(norms.begin(), mid, norms.end());
  return *mid;
}

std::string gravity_problem(const Series3& acc_m_s2) {
  const double median = median_acceleration_norm(acc_m_s2);
  if (!std::isfinite(median)) return "";
  if (median <= kMaxGravityRatio * kStandardGravity_m_s2 && median >= kStandardGravity_m_s2 / kMaxGravityRatio)
    return "";
  return fmt::format("the median |acceleration| over the recording is {:.3g} m/s^2, expected about gravity's 9.81 "
                     "(at most {:g} times either way) of an IMU on a limb: check the accelerometer's unit (g read as "
                     "m/s^2 gives about 1, m/s^2 read as g about 96), and that the columns are the accelerometer's own "
                     "reading with gravity, not a free acceleration with gravity removed",
                     median, kMaxGravityRatio);
}

long apply_imu_limits(ImuTable& imu, const PlausibilityLimits& limits,
                      const std::function<long(Eigen::Index)>& line_of_sample) {
  long gaps = 0;
  const Eigen::Index n = std::max(imu.gyr_rad_s.rows(), imu.acc_m_s2.rows());
  for (Eigen::Index i = 0; i < n; ++i) {
    bool bad = false;
    for (const auto& [series, limit, what, unit, shown, shown_unit, key] :
         {std::tuple{&imu.gyr_rad_s, limits.gyroscope_rad_s, "angular rate", "rad/s", limits.gyroscope_rad_s / kDegToRad,
                     "deg/s", "gyroscope"},
          std::tuple{&imu.acc_m_s2, limits.accelerometer_m_s2, "acceleration", "m/s^2",
                     limits.accelerometer_m_s2 / kStandardGravity_m_s2, "g", "accelerometer"}}) {
      if (i >= series->rows()) continue;
      for (int k = 0; k < 3; ++k) {
        const double v = (*series)(i, k);
        if (std::isnan(v) || std::abs(v) <= limit) continue;
        if (limits.on_implausible == OnImplausible::error)
          throw InputError(imu.source, line_of_sample ? line_of_sample(i) : 0,
                           fmt::format("sample {} of {}: {} {:.6g} {} is outside the plausible range of +-{:g} {} "
                                       "of a motion IMU's {} (a corrupt value, or a wrong unit); --implausible gap "
                                       "reads such samples as gaps",
                                       i + 1, n, what, v, unit, shown, shown_unit, key));
        bad = true;
      }
    }
    if (bad) {
      if (i < imu.gyr_rad_s.rows()) imu.gyr_rad_s.row(i).setConstant(kNaN);
      if (i < imu.acc_m_s2.rows()) imu.acc_m_s2.row(i).setConstant(kNaN);
      ++gaps;
    }
  }
  return gaps;
}

}  // namespace imualign
