#include "imualign/models/axis_uncertainty.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "imualign/core/error.h"
#include "imualign/models/gauss_newton.h"

namespace imualign {

double residual_variance(double cost, double rows, int parameters) {
  // A cost is 1/2 sum e^2: a negative one would give a negative variance, which axis_sd_deg would read as certainty.
  require(!(cost < 0.0), fmt::format("residual_variance: cost must be >= 0 (1/2 sum e^2), got {}", cost));
  if (!(rows > parameters)) return std::numeric_limits<double>::quiet_NaN();
  return 2.0 * cost / (rows - parameters);
}

double axis_sd_deg(const Eigen::Matrix4d& normal_matrix, bool femur, double variance) {
  if (std::isnan(variance)) return std::numeric_limits<double>::quiet_NaN();
  // max(variance, 0) below made a negative variance an axis known exactly (0 deg).
  require(variance >= 0.0, fmt::format("axis_sd_deg: residual_variance must be >= 0 or NaN, got {}", variance));
  const AxisInformation info = axis_information(normal_matrix, femur, 1);
  const double lambda_min = info.eigenvalues(0);
  if (!(lambda_min > 0.0)) return kMaxAxisSdDeg;
  const double trace = 1.0 / info.eigenvalues(0) + 1.0 / info.eigenvalues(1);
  const double sd_deg = std::sqrt(std::max(variance, 0.0) * trace) * 180.0 / M_PI;
  return std::min(sd_deg, kMaxAxisSdDeg);
}

}  // namespace imualign
