#pragma once
// The flexion angle of a hinge joint from the two IMUs' gyroscopes and accelerometers alone, without 6D
// orientations or a relative heading: the cross-check of Seel, Schauer & Raisch 2014 (IMU-based joint angle
// measurement made practical, Sect. III), with the joint positions of Seel et al. 2012.
//   gyroscope:     theta_dot = omega_T . j_T - omega_F . j_F            (a hinge's relative rate is along its axis)
//   accelerometer: c = a + omega x (omega x o) + omega_dot x o           (the specific force at the joint centre o)
//                  theta_acc = atan2(c_F . y_F, c_F . x_F) - atan2(c_T . y_T, c_T . x_T)   (up to a constant)
//   fusion:        theta_k = lambda theta_acc,k + (1 - lambda)(theta_{k-1} + dt (rate_{k-1} + rate_k) / 2)
// with x ⟂ j, y = j x x in each sensor. The sign is that of orientation/hinge_angle.h with the same paired axes
// (positive = right-handed about j_F; j_T the same physical direction seen from the tibia), and theta = 0 at the
// first sample. The accelerometer angle needs c's projection on the plane of the axis: it is skipped where either
// projected norm is below a threshold (an axis near vertical with little limb acceleration, free fall).
#include <Eigen/Core>
#include <vector>

#include "imualign/core/series.h"

namespace imualign {

struct HingeAngleFusionOptions {
  /// lambda, the accelerometer angle's weight per sample; default 0.01. At 100 Hz the filter's time constant is
  /// dt (1 - lambda) / lambda ~ 1 s: long enough to average the accelerometer angle's noise under fast motion, short
  /// enough that a gyroscope bias difference b leaves only b x 1 s of error (0.5 deg for 0.5 deg/s).
  double acc_weight = 0.01;
  /// Either projection |c - (c . j) j| below this (m/s^2, default 1.0, a tenth of gravity) skips the accelerometer
  /// at that sample: the angle of a short vector is dominated by sensor noise and the errors of omega_dot.
  double min_projected_acc_m_s2 = 1.0;
  /// The accelerometer angle's constant offset against the gyroscope integral is the circular mean of their
  /// difference over the first usable accelerometer samples within this span from the first one; s, default 2.
  double offset_span_s = 2.0;
  int bend_sign = 1;  ///< +1 or -1: multiplies every angle, as HingeAngleOptions::bend_sign
  void validate() const;  ///< throws std::invalid_argument
};

struct HingeAngleFusionResult {
  std::vector<double> flexion_rad;       ///< fused; 0 at the first sample; NaN where a gyroscope sample is not finite
  std::vector<double> flexion_gyro_rad;  ///< the gyroscope integral alone (same convention); drifts with bias
  /// The accelerometer angle, shifted by the offset onto the others' zero and unwrapped against the running
  /// estimate; NaN where skipped.
  std::vector<double> flexion_acc_rad;
  double acc_offset_rad = 0.0;  ///< theta_acc minus the gyroscope integral near its first usable sample
  int acc_samples_used = 0;     ///< samples where the accelerometer entered the filter
  int samples = 0;
};

/// All series have one row per sample at sample_rate_hz; omega_dot is their central difference. Joint positions
/// o_F, o_T are in metres from each sensor origin to a point on the hinge axis (models/hinge_accelerometer.h).
/// NaN samples are gaps. Throws std::invalid_argument when lengths differ, a series has fewer than 3 samples, the
/// rate is not positive, an axis is zero or not finite (or its squared norm overflows or underflows), a gyroscope
/// or accelerometer component lies beyond core/physical_limits.h's range (+-Inf included), a joint position is
/// not finite, or the options are invalid.
HingeAngleFusionResult hinge_flexion_angle_fusion(const Series3& omega_femur_in_sensor,
                                                  const Series3& omega_tibia_in_sensor,
                                                  const Series3& acc_femur_in_sensor, const Series3& acc_tibia_in_sensor,
                                                  double sample_rate_hz, const Eigen::Vector3d& axis_femur_in_sensor,
                                                  const Eigen::Vector3d& axis_tibia_in_sensor,
                                                  const Eigen::Vector3d& joint_femur_in_sensor,
                                                  const Eigen::Vector3d& joint_tibia_in_sensor,
                                                  const HingeAngleFusionOptions& options = {});

}  // namespace imualign
