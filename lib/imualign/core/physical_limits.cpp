#include "imualign/core/physical_limits.h"

#include <fmt/format.h>

#include <cmath>

#include "imualign/core/error.h"

namespace imualign {

Eigen::Index first_sample_beyond(const Series3& series, double limit) {
  for (Eigen::Index k = 0; k < series.rows(); ++k)
    for (Eigen::Index c = 0; c < 3; ++c)
      if (std::abs(series(k, c)) > limit) return k;  // false for NaN
  return -1;
}

std::string implausible_imu_sample(const Series3& series, ImuQuantity quantity, std::string_view argument) {
  const bool gyroscope = quantity == ImuQuantity::gyroscope;
  const double limit = gyroscope ? kMaxGyroscope_rad_s : kMaxAccelerometer_m_s2;
  const Eigen::Index k = first_sample_beyond(series, limit);
  if (k < 0) return "";
  double value = 0.0;
  for (Eigen::Index c = 0; c < 3; ++c)
    if (std::abs(series(k, c)) > limit) {
      value = series(k, c);
      break;
    }
  if (gyroscope)
    return fmt::format("{} sample {} (0-based) has {:g} rad/s, beyond the gyroscope's physical range of +-{:.3g} "
                       "rad/s ({:g} deg/s)",
                       argument, k, value, limit, kMaxGyroscope_deg_s);
  return fmt::format("{} sample {} (0-based) has {:g} m/s^2, beyond the accelerometer's physical range of +-{:.4g} "
                     "m/s^2 ({:g} g)",
                     argument, k, value, limit, kMaxAccelerometer_g);
}

void require_plausible_imu(const Series3& series, ImuQuantity quantity, std::string_view context,
                           std::string_view argument) {
  const std::string problem = implausible_imu_sample(series, quantity, argument);
  if (!problem.empty()) throw InputError(fmt::format("{}: {}", context, problem));
}

}  // namespace imualign
