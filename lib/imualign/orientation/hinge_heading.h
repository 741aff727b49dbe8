#pragma once
// The heading offset between two 6D orientations of the bones of a hinge joint, from the joint's constraint alone
// (no magnetometer), after Laidig, Lehmann, Begin & Seel 2017 (Exploiting kinematic constraints to compensate
// magnetometer disturbances when calculating joint angles of approximate hinge joints, IEEE EMBC 2017:971-976).
//
// Each 6D orientation (orientation/vqf_basic.h) has its own earth frame: E_F for the femur IMU, E_T for the tibia
// IMU, both z up, differing by an unknown and slowly drifting rotation delta about z. The hinge axis is j_F in the
// femur sensor and j_T in the tibia sensor, so at every sample
//   q_F j_F = R_z(delta) q_T j_T     (the one axis, seen from both earth frames).
// The vertical components agree whatever delta is; the horizontal ones h_F = P(q_F j_F), h_T = P(q_T j_T) give
//   delta_k = atan2((h_T x h_F)_z, h_T . h_F),   weight w_k = |h_F| |h_T|,
// which carries no information when the axis is vertical (w = 0). delta is taken as the weighted circular mean of
// delta_k over a centred window, and the relative orientation is femur_from_tibia = q_F^* R_z(delta) q_T.
//
// The axes' signs must agree (j_T is the femur's j_F seen from the tibia, not its negative): the constraint with
// one sign flipped is met by delta + pi. Estimators of Eq. (2) give each axis up to sign; make them agree first.
#include <Eigen/Geometry>
#include <vector>

#include "imualign/core/series.h"

namespace imualign {

struct HingeHeadingOptions {
  double window_s = 10.0;  ///< width of the centred window over which delta is averaged, s; default 10
  /// Smallest summed weight sum(w_k) in a window, per second of window, for delta to be known there; default 0.1
  /// (an axis within ~18 deg of the vertical on average carries less). Elsewhere the sample is invalid.
  double min_weight_per_s = 0.1;
  void validate(double sample_rate_hz) const;  ///< throws std::invalid_argument
};

struct HingeHeadingResult {
  std::vector<double> delta_rad;     ///< per sample: rotation about z taking E_T to E_F; NaN where unknown
  RotationSeries femur_from_tibia;   ///< per sample: S_F from S_T; identity where invalid
  ValidMask valid;                   ///< 1 where both orientations are valid and delta is known
  int samples_used = 0;              ///< samples with a weight that entered some window
};

/// Throws std::invalid_argument when the series differ in length, an axis is not finite or zero (or its squared
/// norm overflows or underflows), an orientation marked valid is not a unit quaternion, or the options are invalid.
HingeHeadingResult estimate_hinge_heading(const RotationSeries& earth_from_femur_sensor, const ValidMask& femur_valid,
                                          const RotationSeries& earth_from_tibia_sensor, const ValidMask& tibia_valid,
                                          const Eigen::Vector3d& axis_in_femur_sensor,
                                          const Eigen::Vector3d& axis_in_tibia_sensor, double sample_rate_hz,
                                          const HingeHeadingOptions& options = {});

}  // namespace imualign
