#pragma once
// The IMU-only path for one femur/tibia IMU pair, without markers or truth (`imualign estimate`):
//   1. optionally a zero-phase low-pass of both gyroscopes, for the models only (skin-mounted sensors wobble at
//      10-15 Hz about the limb's long axis, which Eq. (2) can lock onto);
//   2. Eq. (2) (hinge_norm) in consecutive windows; a window without motion has no axis (NaN), never a placeholder;
//   3. the consensus of the identifiable windows' axes per bone (models/axis_consensus.h), with its spread;
//   4. basic VQF on each IMU, the relative heading from the hinge constraint (which also decides the tibia axis's
//      sign, see consensus_sign) and the flexion angle per sample (orientation/*).
#include <string>
#include <vector>

#include "imualign/core/study.h"
#include "imualign/models/axis_consensus.h"
#include "imualign/models/hinge.h"
#include "imualign/orientation/hinge_angle.h"
#include "imualign/orientation/hinge_heading.h"
#include "imualign/orientation/vqf_basic.h"

namespace imualign {

struct ImuOnlyOptions {
  int window_length = 500;      ///< samples per window; default 500 (the paper's)
  double lowpass_hz = 0.0;      ///< models' gyroscope low-pass cut-off, Hz; 0 (default) = off
  int lowpass_order = 2;        ///< Butterworth order of one pass (run forward and backward)
  HingeOptions hinge;           ///< Eq. (2) per window
  AxisConsensusOptions consensus;
  VqfBasicOptions orientation;  ///< tau_acc
  HingeHeadingOptions heading;
  /// +1 or -1 multiplies the angle as computed about j_F; 0 (default) chooses by the longer-tail rule (see
  /// ImuOnlyResult::flexion_sign), which suits gait and other movements that rest near extension.
  int flexion_sign = 0;
  int tibia_sign = 0;        ///< +1 or -1 forces the tibia axis's sign against j_F; 0 (default): chosen by the data
  double sign_margin = 0.1;  ///< relative difference of the two sign residuals below which the sign is ambiguous
  void validate(double sample_rate_hz) const;  ///< throws std::invalid_argument
};

struct ImuOnlyWindow {
  int window = 0;  ///< 1-based
  long start = 0;  ///< first sample
  bool moving = false;  ///< the hinge model saw enough relative rotation to fit
  bool identifiable = false;
  Eigen::Vector3d axis_femur_in_sensor = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  Eigen::Vector3d axis_tibia_in_sensor = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  double angle_to_consensus_femur_deg = std::numeric_limits<double>::quiet_NaN();
  double angle_to_consensus_tibia_deg = std::numeric_limits<double>::quiet_NaN();
  std::string termination;
};

struct ImuOnlyResult {
  std::vector<ImuOnlyWindow> windows;
  AxisConsensusResult femur;  ///< consensus j_F over the identifiable windows
  AxisConsensusResult tibia;  ///< consensus j_T, its sign agreeing with j_F
  /// +1 or -1: the sign given to the tibia consensus so that it and j_F are the one hinge axis. Of the two, the
  /// one whose relative orientation (orientation/hinge_heading.h) leaves the smaller mean
  /// |(omega_F - R omega_T) x j_F|, the part of the relative angular velocity off the hinge axis.
  int consensus_sign = 1;
  double sign_residual_rad_s[2] = {0.0, 0.0};  ///< that mean for +1 and for -1: their ratio says how clear it is
  /// The two residuals differ by less than ImuOnlyOptions::sign_margin of the larger: the sign (and with it the
  /// relative heading, which differs by pi, and the flexion angle) is not determined by the data. A movement about
  /// a horizontal axis only, as in straight gait, leaves it so; give tibia_sign then.
  bool sign_ambiguous = false;
  std::vector<double> flexion_deg;  ///< per input sample, relative to its first valid sample; NaN where unknown
  /// +1 or -1: the sign that makes flexion positive. Given, or chosen so that the angle's longer tail is positive
  /// (a knee that rests near extension, a hard stop, bends away from it). A heuristic: a movement that swings evenly
  /// between extension and flexion (the in-vitro excitations) has no longer tail; give the sign there.
  int flexion_sign = 1;
  int windows_without_motion = 0;
  int windows_not_identifiable = 0;  ///< moving, but not identifiable
  int samples = 0;
};

/// Runs the IMU-only path on two recordings of the same length and rate (samples i of both are simultaneous).
/// Throws std::invalid_argument on mismatched inputs or invalid options.
ImuOnlyResult estimate_imu_only(const ImuRecording& femur, const ImuRecording& tibia, double sample_rate_hz,
                                const ImuOnlyOptions& options = {});

}  // namespace imualign
