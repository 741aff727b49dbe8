#include "imualign/orientation/hinge_angle.h"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "imualign/orientation/orientation_inputs.h"

namespace imualign {

void HingeAngleOptions::validate() const {
  if (bend_sign != 1 && bend_sign != -1)
    throw std::invalid_argument(fmt::format("HingeAngleOptions: bend_sign must be +1 or -1, got {}", bend_sign));
  if (reference_sample < -1)
    throw std::invalid_argument(fmt::format("HingeAngleOptions: reference_sample must be >= -1, got {}", reference_sample));
}

HingeAngleResult hinge_flexion_angle(const RotationSeries& femur_from_tibia, const ValidMask& valid,
                                     const Eigen::Vector3d& axis_in_femur_sensor,
                                     const Eigen::Vector3d& axis_in_tibia_sensor, const HingeAngleOptions& options) {
  options.validate();
  const std::size_t n = femur_from_tibia.size();
  if (valid.size() != n) throw std::invalid_argument("hinge_flexion_angle: orientations and mask differ in length");
  require_usable_axis(axis_in_femur_sensor, "hinge_flexion_angle", "axis_in_femur_sensor");
  require_usable_axis(axis_in_tibia_sensor, "hinge_flexion_angle", "axis_in_tibia_sensor");
  require_unit_orientations(femur_from_tibia, valid, "hinge_flexion_angle", "femur_from_tibia");
  const Eigen::Vector3d j_f = axis_in_femur_sensor.normalized();
  const Eigen::Vector3d j_t = axis_in_tibia_sensor.normalized();

  HingeAngleResult out;
  out.reference_sample = options.reference_sample;
  if (out.reference_sample < 0)
    for (std::size_t k = 0; k < n && out.reference_sample < 0; ++k)
      if (valid[k]) out.reference_sample = static_cast<long>(k);
  if (out.reference_sample < 0) throw std::invalid_argument("hinge_flexion_angle: no valid sample");
  if (static_cast<std::size_t>(out.reference_sample) >= n || !valid[static_cast<std::size_t>(out.reference_sample)])
    throw std::invalid_argument(
        fmt::format("hinge_flexion_angle: reference sample {} is not a valid sample", out.reference_sample));

  // r_T: the unit vector perpendicular to j_T nearest the sensor axis least aligned with j_T.
  Eigen::Index least = 0;
  j_t.cwiseAbs().minCoeff(&least);
  const Eigen::Vector3d e = Eigen::Vector3d::Unit(least);
  const Eigen::Vector3d r_t = (e - e.dot(j_t) * j_t).normalized();
  // r_F: r_T seen from the femur sensor at the reference, made perpendicular to j_F (exact on a pure hinge).
  const Eigen::Vector3d seen = femur_from_tibia[static_cast<std::size_t>(out.reference_sample)] * r_t;
  const Eigen::Vector3d r_f = (seen - seen.dot(j_f) * j_f).normalized();

  out.flexion_rad.assign(n, std::numeric_limits<double>::quiet_NaN());
  double previous = 0.0;
  bool started = false;
  for (std::size_t k = 0; k < n; ++k) {
    if (!valid[k]) continue;
    const Eigen::Vector3d v = femur_from_tibia[k] * r_t;
    double theta = std::atan2(j_f.dot(r_f.cross(v)), r_f.dot(v));
    // Unwrap against the previous valid sample, so a bend past +-180 deg (or a sign convention that puts the
    // range there) stays continuous.
    if (started) theta = previous + std::remainder(theta - previous, 2.0 * M_PI);
    previous = theta;
    started = true;
    out.flexion_rad[k] = options.bend_sign * theta;
  }
  // Unwrapping is relative to the first valid sample; shift so that the reference is exactly zero.
  const double at_reference = out.flexion_rad[static_cast<std::size_t>(out.reference_sample)];
  for (double& v : out.flexion_rad) v -= at_reference;
  return out;
}

}  // namespace imualign
