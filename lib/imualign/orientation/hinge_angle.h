#pragma once
// The flexion angle of a hinge joint from the relative orientation of its two sensors (femur_from_tibia, e.g.
// from orientation/hinge_heading.h) and the hinge axis in each sensor: the rotation of a tibia-fixed direction
// perpendicular to the axis, about the axis, seen in the femur sensor,
//   theta_t = atan2( j_F . (r_F x R_t r_T),  r_F . (R_t r_T) ),
// with r_T any unit vector perpendicular to j_T and r_F = R_0 r_T at the reference sample (theta = 0 there).
// For a pure hinge R_t = Rot(j_F, theta_t) R_0 and the formula is exact; on a real knee it is the flexion part of
// the relative motion about the estimated axis. The sign follows j_F (positive = right-handed about j_F); give
// `bend_sign` -1 when that turn extends the knee. The angle is relative to the reference sample: anatomical
// zero needs a reference posture, which a recording without markers does not have.
#include <Eigen/Geometry>
#include <vector>

#include "imualign/core/series.h"

namespace imualign {

struct HingeAngleOptions {
  long reference_sample = -1;  ///< theta = 0 here; default -1: the first valid sample
  int bend_sign = 1;           ///< +1 or -1: multiplies theta so that it grows as the knee bends
  void validate() const;       ///< throws std::invalid_argument
};

struct HingeAngleResult {
  std::vector<double> flexion_rad;  ///< per sample, unwrapped (continuous through +-pi); NaN where invalid
  long reference_sample = -1;       ///< the sample used as zero
};

/// Throws std::invalid_argument when the series and mask differ in length, an axis is zero or not finite (or its
/// squared norm overflows or underflows), an orientation marked valid is not a unit quaternion, the reference
/// sample is invalid, or no sample is valid.
HingeAngleResult hinge_flexion_angle(const RotationSeries& femur_from_tibia, const ValidMask& valid,
                                     const Eigen::Vector3d& axis_in_femur_sensor,
                                     const Eigen::Vector3d& axis_in_tibia_sensor,
                                     const HingeAngleOptions& options = {});

}  // namespace imualign
