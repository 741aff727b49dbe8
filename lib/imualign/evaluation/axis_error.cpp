#include "imualign/evaluation/axis_error.h"

#include <cmath>

#include "imualign/core/error.h"
#include "imualign/geometry/rotation.h"

namespace imualign {

Eigen::Vector3d truth_axis_in_anat(AnatomicalAxis axis) {
  return axis == AnatomicalAxis::femur_flexion ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitZ();
}

AxisError axis_error(AnatomicalAxis axis, const Eigen::Vector3d& estimate_in_anat) {
  require(estimate_in_anat.allFinite() && estimate_in_anat.norm() > 0.0,
          "axis_error: the estimated axis must be finite and non-zero");
  const Eigen::Vector3d truth = truth_axis_in_anat(axis);
  Eigen::Vector3d v = estimate_in_anat.normalized();
  if (v.dot(truth) < 0.0) v = -v;
  AxisError e;
  e.axis_in_anat = v;
  e.err_deg = direction_angle_deg(v, truth);
  const double x = v.x(), y = v.y(), z = v.z();
  if (axis == AnatomicalAxis::femur_flexion) {
    e.transverse_deg = deg_from_rad(std::atan2(y, x));
    e.frontal_deg = deg_from_rad(std::atan2(z, x));
  } else {
    e.sagittal_deg = deg_from_rad(std::atan2(y, z));
    e.frontal_deg = deg_from_rad(std::atan2(x, z));
  }
  return e;
}

}  // namespace imualign
