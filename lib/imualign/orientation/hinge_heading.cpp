#include "imualign/orientation/hinge_heading.h"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "imualign/orientation/orientation_inputs.h"

namespace imualign {

void HingeHeadingOptions::validate(double sample_rate_hz) const {
  if (!(sample_rate_hz > 0.0) || !std::isfinite(sample_rate_hz))
    throw std::invalid_argument(fmt::format("HingeHeadingOptions: sample rate must be positive, got {}", sample_rate_hz));
  if (!(window_s > 0.0) || !std::isfinite(window_s))
    throw std::invalid_argument(fmt::format("HingeHeadingOptions: window_s must be positive, got {}", window_s));
  if (!(min_weight_per_s >= 0.0) || !std::isfinite(min_weight_per_s))
    throw std::invalid_argument(
        fmt::format("HingeHeadingOptions: min_weight_per_s must be non-negative, got {}", min_weight_per_s));
}

HingeHeadingResult estimate_hinge_heading(const RotationSeries& earth_from_femur_sensor, const ValidMask& femur_valid,
                                          const RotationSeries& earth_from_tibia_sensor, const ValidMask& tibia_valid,
                                          const Eigen::Vector3d& axis_in_femur_sensor,
                                          const Eigen::Vector3d& axis_in_tibia_sensor, double sample_rate_hz,
                                          const HingeHeadingOptions& options) {
  options.validate(sample_rate_hz);
  const std::size_t n = earth_from_femur_sensor.size();
  if (earth_from_tibia_sensor.size() != n || femur_valid.size() != n || tibia_valid.size() != n)
    throw std::invalid_argument("estimate_hinge_heading: orientations and masks differ in length");
  require_usable_axis(axis_in_femur_sensor, "estimate_hinge_heading", "axis_in_femur_sensor");
  require_usable_axis(axis_in_tibia_sensor, "estimate_hinge_heading", "axis_in_tibia_sensor");
  require_unit_orientations(earth_from_femur_sensor, femur_valid, "estimate_hinge_heading", "earth_from_femur_sensor");
  require_unit_orientations(earth_from_tibia_sensor, tibia_valid, "estimate_hinge_heading", "earth_from_tibia_sensor");
  const Eigen::Vector3d j_f = axis_in_femur_sensor.normalized();
  const Eigen::Vector3d j_t = axis_in_tibia_sensor.normalized();

  // Per sample: w sin(delta_k) and w cos(delta_k), i.e. the z of h_T x h_F and h_T . h_F; prefix sums.
  std::vector<double> s(n + 1, 0.0), c(n + 1, 0.0), w(n + 1, 0.0);
  HingeHeadingResult out;
  for (std::size_t k = 0; k < n; ++k) {
    double sk = 0.0, ck = 0.0, wk = 0.0;
    if (femur_valid[k] && tibia_valid[k]) {
      const Eigen::Vector3d a = earth_from_femur_sensor[k] * j_f;
      const Eigen::Vector3d b = earth_from_tibia_sensor[k] * j_t;
      sk = b.x() * a.y() - b.y() * a.x();
      ck = b.x() * a.x() + b.y() * a.y();
      wk = std::hypot(a.x(), a.y()) * std::hypot(b.x(), b.y());
      if (wk > 0.0) ++out.samples_used;
    }
    s[k + 1] = s[k] + sk;
    c[k + 1] = c[k] + ck;
    w[k + 1] = w[k] + wk;
  }
  // A half-window beyond the recording covers all of it: clamped before rounding (lround overflows at huge rates).
  const double half_samples = 0.5 * options.window_s * sample_rate_hz;
  const auto half = half_samples >= static_cast<double>(n) ? n : static_cast<std::size_t>(std::lround(half_samples));
  const double min_weight = options.min_weight_per_s * options.window_s;
  out.delta_rad.assign(n, std::numeric_limits<double>::quiet_NaN());
  out.femur_from_tibia.assign(n, Eigen::Quaterniond::Identity());
  out.valid.assign(n, 0);
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t lo = k > half ? k - half : 0;
    const std::size_t hi = std::min(n, k + half + 1);
    // The window's weight per second of window: a window cut by the recording's ends needs proportionally less.
    const double span_s = static_cast<double>(hi - lo) / sample_rate_hz;
    if (!(w[hi] - w[lo] > min_weight * span_s / options.window_s)) continue;
    // Sum of w (sin, cos) is the weighted circular mean's direction: atan2 of it is delta.
    const double delta = std::atan2(s[hi] - s[lo], c[hi] - c[lo]);
    out.delta_rad[k] = delta;
    if (!femur_valid[k] || !tibia_valid[k]) continue;
    const Eigen::Quaterniond turn(Eigen::AngleAxisd(delta, Eigen::Vector3d::UnitZ()));
    out.femur_from_tibia[k] = (earth_from_femur_sensor[k].conjugate() * turn * earth_from_tibia_sensor[k]).normalized();
    out.valid[k] = 1;
  }
  return out;
}

}  // namespace imualign
