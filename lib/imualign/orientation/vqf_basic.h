#pragma once
// 6D orientation of one IMU from its gyroscope and accelerometer: the basic VQF filter of Laidig & Seel 2023
// ("VQF: Highly accurate IMU orientation estimation with bias estimation and magnetic disturbance rejection",
// Information Fusion 91:187-204, Sect. 3.1-3.2, without the gyroscope bias estimation, rest detection and
// magnetometer of the full filter).
//
// Quaternions (w, x, y, z), Hamilton, active (geometry/rotation.h). Frames, as in the paper:
//   S  the sensor;  I  an almost-inertial frame, in which the gyroscope alone is integrated (q_gyr = I_from_S);
//   E  an earth frame with z up; the inclination correction q_acc = E_from_I is a rotation about a horizontal axis.
// Per sample k (T_s = 1 / rate):
//   q_gyr,k = q_gyr,k-1 * exp(omega_k T_s / 2)                                 (strapdown integration, Eq. 3)
//   a_I,k = q_gyr,k a_k q_gyr,k^*;  a_LP = second-order Butterworth low-pass of a_I, cut-off f_c = sqrt(2) / (2 pi
//           tau_acc); during the first tau_acc seconds the mean of the samples so far, then the filter starts from
//           its steady state at that mean                                       (Eqs. 4-6)
//   a_E = q_acc a_LP q_acc^*, normalised;  q_acc <- [sqrt((a_z + 1) / 2), a_y / (2 w), -a_x / (2 w), 0] * q_acc,
//           the smallest rotation taking a_E to +z                             (Eq. 7)
//   q_6D,k = q_acc q_gyr,k = E_from_S                                           (Eq. 8)
// Only the inclination of q_6D is observable; its heading is that of the sensor at the start, and drifts with the
// vertical component of any gyroscope bias (the full filter's bias estimation is not implemented).
#include <Eigen/Geometry>

#include "imualign/core/series.h"

namespace imualign {

struct VqfBasicOptions {
  /// tau_acc: time constant of the accelerometer low-pass, s; default 3.0 (the paper's value). Larger trusts the
  /// gyroscope longer (less disturbance by accelerations, slower correction of inclination errors).
  double tau_acc_s = 3.0;
  void validate(double sample_rate_hz) const;  ///< throws std::invalid_argument unless 0 < f_c < fs / 2
};

struct VqfBasicResult {
  RotationSeries earth_from_sensor;  ///< q_6D per sample; identity where not valid
  ValidMask valid;                   ///< 0 where the gyroscope or accelerometer sample is missing (NaN)
  int samples_used = 0;
};

/// Runs the filter over a recording: gyroscope in rad/s and specific force in m/s^2 (gravity included, so a
/// sensor at rest reads +9.81 along its up axis), both in the sensor frame. A sample with a NaN is marked invalid:
/// without the gyroscope the filter holds its state; without the accelerometer only, it integrates the gyroscope
/// (the rotation over an accelerometer gap is not lost) and skips the inclination correction. Throws std::invalid_argument when the series differ in
/// length, the options are invalid, or a component lies beyond the physical range of core/physical_limits.h
/// (+-4000 deg/s, +-32 g; +-Inf included): no rate or force a sensor reads.
VqfBasicResult estimate_orientation_vqf_basic(const Series3& gyr_rad_s, const Series3& acc_m_s2,
                                              double sample_rate_hz, const VqfBasicOptions& options = {});

}  // namespace imualign
