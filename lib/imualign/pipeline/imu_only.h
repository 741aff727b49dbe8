#pragma once
// The IMU-only path for one femur/tibia IMU pair, without markers or truth (`imualign estimate`):
//   1. optionally a zero-phase low-pass of both gyroscopes, for the models only (skin-mounted sensors wobble at
//      10-15 Hz about the limb's long axis, which Eq. (2) can lock onto);
//   2. the windows: consecutive, or placed only where both bones move (pipeline/window_selection.h);
//   3. Eq. (2) (hinge_norm) per window, with its trust verdict (models/trust.h, pipeline/window_trust.h); a
//      window without motion has no axis (NaN), never a placeholder;
//   4. basic VQF on each IMU and the relative heading from the hinge constraint with Eq. (2)'s axes (which also
//      decides the tibia axis's sign, see consensus_sign): the relative orientation R^{S_T S_F} per sample;
//   5. the consensus per bone of the windows whose verdict is ok (models/axis_consensus.h), with its spread; when
//      no window is ok, of the identifiable ones, and said so (trusted == false);
//   6. Eq. (3) (hinge_rotation) and the two-axes models per window on that relative orientation, with their
//      verdicts and consensus, and the angle between their femur axis and Eq. (2)'s;
//   7. the flexion angle per sample about Eq. (2)'s consensus axes (orientation/hinge_angle.h);
//   8. a cross-check of it from the gyroscopes and accelerometers alone, without the 6D orientations and heading
//      (orientation/hinge_angle_fusion.h, Seel et al. 2014), about the same axes, with the joint positions from
//      Eq. (2) plus the accelerometer term on the identifiable windows (models/hinge_accelerometer.h).
#include <limits>
#include <string>
#include <vector>

#include "imualign/core/study.h"
#include "imualign/models/axis_consensus.h"
#include "imualign/models/hinge.h"
#include "imualign/models/trust.h"
#include "imualign/models/two_axes.h"
#include "imualign/orientation/hinge_angle.h"
#include "imualign/orientation/hinge_angle_fusion.h"
#include "imualign/orientation/hinge_heading.h"
#include "imualign/orientation/vqf_basic.h"
#include "imualign/pipeline/window_selection.h"
#include "imualign/pipeline/window_trust.h"

namespace imualign {

/// Where the windows lie: back to back from the first sample, only where both bones move, or at given first samples
/// (a study's `windows:`, pipeline/window_selection.h).
enum class ImuOnlyWindows { consecutive, active, given };
std::string to_string(ImuOnlyWindows v);

struct ImuOnlyOptions {
  int window_length = 500;      ///< samples per window; default 500 (the paper's)
  /// active (default): windows only where both bones move (ActiveWindowOptions; a recording with standing or
  /// pauses has no usable axis there); consecutive: back to back from the first sample, as the paper's trials.
  ImuOnlyWindows windows = ImuOnlyWindows::active;
  /// Thresholds of the active selection; its `length` is replaced by window_length.
  ActiveWindowOptions active;
  std::vector<int> starts;  ///< given: the windows' first samples, increasing, each window inside the recording
  double lowpass_hz = 0.0;      ///< models' gyroscope low-pass cut-off, Hz; 0 (default) = off
  int lowpass_order = 2;        ///< Butterworth order of one pass (run forward and backward)
  HingeOptions hinge;           ///< Eq. (2) and Eq. (3) per window
  TwoAxesOptions two_axes;      ///< two_axes and two_axes_pca per window
  /// The models run on the IMU-only relative orientation after Eq. (2); default hinge_rotation, two_axes,
  /// two_axes_pca (knee_2dof is not among them: its tibia axis needs the 2-DoF motion gait hardly has).
  std::vector<ModelKind> relative_models = {ModelKind::hinge_rotation, ModelKind::two_axes, ModelKind::two_axes_pca};
  /// 1 (default): the relative orientation comes from Eq. (2)'s consensus axes; 2: it is computed again from
  /// Eq. (3)'s consensus axes, and the relative models run again on it (measured in docs/imu-only.md).
  int heading_passes = 1;
  TrustOptions trust = default_trust_options();  ///< the verdicts' thresholds (docs/models.md)
  AxisConsensusOptions consensus;
  VqfBasicOptions orientation;  ///< tau_acc
  HingeHeadingOptions heading;
  /// +1 or -1 multiplies the angle as computed about j_F; 0 (default) chooses by the longer-tail rule (see
  /// ImuOnlyResult::flexion_sign), which suits gait and other movements that rest near extension.
  int flexion_sign = 0;
  int tibia_sign = 0;        ///< +1 or -1 forces the tibia axis's sign against j_F; 0 (default): chosen by the data
  double sign_margin = 0.1;  ///< relative difference of the two sign residuals below which the sign is ambiguous
  /// Step 8, the gyroscope-accelerometer flexion: computed when true (default) and both accelerometers are finite.
  bool flexion_fusion = true;
  /// w of the joint-position fit of step 8 (HingeOptions::accelerometer_weight), s/m; default 0.3 (docs/models.md,
  /// measured good on the paper preset).
  double fusion_accelerometer_weight = 0.3;
  HingeAngleFusionOptions fusion;  ///< step 8's filter (lambda, threshold); its bend_sign is replaced by flexion_sign
  void validate(double sample_rate_hz) const;  ///< throws std::invalid_argument
};

/// One model's estimate in one window.
struct ImuOnlyWindow {
  int window = 0;  ///< 1-based
  long start = 0;  ///< first sample
  bool moving = false;  ///< enough motion to fit (Eq. 2: a bone's rate RMS; relative models: a relative orientation)
  bool identifiable = false;        ///< the femur axis (the model's own verdict)
  bool tibia_identifiable = false;  ///< the tibia axis
  Eigen::Vector3d axis_femur_in_sensor = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  Eigen::Vector3d axis_tibia_in_sensor = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  double angle_to_consensus_femur_deg = std::numeric_limits<double>::quiet_NaN();
  double angle_to_consensus_tibia_deg = std::numeric_limits<double>::quiet_NaN();
  /// RMS of omega_T - R omega_F over the window with the IMU-only relative orientation R; where that is not known
  /// over half the window, the larger bone rate RMS (what `moving` tests).
  double relative_rate_rad_s = std::numeric_limits<double>::quiet_NaN();
  /// The verdicts (models/trust.h). The hinge models estimate one joint axis: their tibia row takes the femur
  /// row's verdict. The two-axes models' tibia axis is the rotation axis k, judged on its own.
  AxisTrust femur_trust, tibia_trust;
  bool used_femur = false, used_tibia = false;  ///< entered the consensus
  std::string termination;
  /// The model's own diagnostics (models/hinge.h, two_axes.h); zero / false where it did not run.
  double cost = 0.0;
  int iterations = 0;
  bool converged = false;
  int samples_used = 0;
};

/// One model's windows and consensus.
struct ImuOnlyModel {
  ModelKind model = ModelKind::hinge_norm;
  std::vector<ImuOnlyWindow> windows;
  AxisConsensusResult femur;  ///< consensus j_F (two-axes: l)
  AxisConsensusResult tibia;  ///< consensus j_T, its sign agreeing with j_F (two-axes: the rotation axis k)
  /// The consensus is of the windows whose verdict is ok; false: no window was ok, and it is of the identifiable
  /// ones (a fallback, to be read with care).
  bool femur_trusted = false, tibia_trusted = false;
  int windows_ok_femur = 0, windows_ok_tibia = 0;
  /// The sign-free angle between this model's consensus femur axis and Eq. (2)'s, deg (NaN for Eq. (2) itself);
  /// the tibia one for hinge_rotation only (the two-axes' k is another axis).
  double agreement_femur_deg = std::numeric_limits<double>::quiet_NaN();
  double agreement_tibia_deg = std::numeric_limits<double>::quiet_NaN();
};

struct ImuOnlyResult {
  /// models[0] is Eq. (2) (hinge_norm); then ImuOnlyOptions::relative_models in their order, when a relative
  /// orientation was found.
  std::vector<ImuOnlyModel> models;
  const ImuOnlyModel& hinge_norm() const { return models.front(); }
  const ImuOnlyModel* find(ModelKind model) const;  ///< nullptr when not run
  /// +1 or -1: the sign given to the tibia consensus so that it and j_F are the one hinge axis. Of the two, the
  /// one whose relative orientation (orientation/hinge_heading.h) leaves the smaller mean
  /// |(omega_F - R omega_T) x j_F|, the part of the relative angular velocity off the hinge axis; when those are
  /// too close to tell, the one whose flexion stays on one side of the first sample (sign_rule).
  int consensus_sign = 1;
  /// That mean for +1 and for -1: their ratio says how clear it is; NaN for a sign not tried (tibia_sign given) or
  /// when there are no consensus axes.
  double sign_residual_rad_s[2] = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
  /// Neither rule decides the sign (sign_rule "ambiguous"): it, and with it the relative heading (which differs by
  /// pi) and the flexion angle, is not determined by the data; give tibia_sign then. The residuals alone cannot
  /// tell for a movement about a horizontal axis only, as in straight gait.
  bool sign_ambiguous = false;
  /// What decided the tibia sign: "given" (ImuOnlyOptions::tibia_sign); "residual and one-sided range" (both
  /// rules agree); "one-sided range" (the flexion of one sign stays on one side of the first sample while the
  /// other's goes both ways, a knee bending one way from extension, and the off-axis residuals do not differ by a
  /// factor of 2 against it); "residual" (the residuals differ by more than sign_margin, the range tells nothing);
  /// "conflict" (the residuals differ by a factor of 2 or more against the range: the residual's choice is kept,
  /// sign_ambiguous); "ambiguous" (neither tells).
  std::string sign_rule;
  /// Per sign (+1, -1): the flexion's smaller excursion from its first sample, deg (NaN where not computed).
  double sign_minor_excursion_deg[2] = {std::numeric_limits<double>::quiet_NaN(),
                                        std::numeric_limits<double>::quiet_NaN()};
  std::vector<double> flexion_deg;  ///< per input sample, relative to its first valid sample; NaN where unknown
  /// +1 or -1: the sign that makes flexion positive. Given, or chosen so that the larger excursion from the first
  /// sample is positive: the recording is assumed to start near extension (standing, or the in-vitro rest), a hard
  /// stop the knee bends away from. A recording that starts flexed needs the sign given.
  int flexion_sign = 1;
  /// Step 8: the flexion from gyroscopes and accelerometers alone, per input sample, deg, the sign of flexion_deg, 0
  /// at the first sample; empty when not computed (fusion_note says why).
  std::vector<double> flexion_fusion_deg;
  /// Its agreement with flexion_deg over the samples where both are known: RMSE after removing the mean difference,
  /// deg, and the Pearson correlation; NaN when not computed.
  double flexion_fusion_rmse_deg = std::numeric_limits<double>::quiet_NaN();
  double flexion_fusion_correlation = std::numeric_limits<double>::quiet_NaN();
  int fusion_windows = 0;          ///< identifiable Eq. (2) windows whose joint positions entered the median
  int fusion_acc_samples = 0;      ///< samples where the accelerometer angle entered the filter
  /// The joint positions used (component-wise median over those windows), m; NaN when not computed.
  Eigen::Vector3d fusion_joint_femur_in_sensor = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  Eigen::Vector3d fusion_joint_tibia_in_sensor = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  std::string fusion_note;  ///< "" when computed; else why not
  int windows_without_motion = 0;    ///< Eq. (2) windows
  int windows_not_identifiable = 0;  ///< moving, but not identifiable
  /// Per-axis gyroscope noise sd of what the models see (after the low-pass), RMS of the two IMUs': the residual
  /// ratio's unit. Estimated from each recording's still periods, else the stated density (window_trust.h).
  double gyro_noise_rad_s = 0.0;
  std::string gyro_noise_source;  ///< "still", "stated", or "still+stated"
  int heading_passes = 0;         ///< relative orientations computed for the relative models
  int samples = 0;
};

/// Runs the IMU-only path on two recordings of the same length and rate (samples i of both are simultaneous).
/// A NaN component makes its sample a gap (skipped by the windows and filters). Throws std::invalid_argument on
/// mismatched inputs, invalid options, or a component beyond the physical range of core/physical_limits.h
/// (+-4000 deg/s, +-32 g; +-Inf included), naming the series and the sample.
ImuOnlyResult estimate_imu_only(const ImuRecording& femur, const ImuRecording& tibia, double sample_rate_hz,
                                const ImuOnlyOptions& options = {});

}  // namespace imualign
