#pragma once
// What the validation pipeline produces for a study: alignments, per-window axis errors, flags and timings.
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "imualign/core/study.h"
#include "imualign/evaluation/axis_error.h"
#include "imualign/models/trust.h"
#include "imualign/pipeline/knee_angles.h"

namespace imualign {

/// One sensor-to-cluster alignment: pooled over trials (label "pooled") or of one trial (label = trial id).
struct AlignmentRecord {
  std::string label;
  Bone bone = Bone::femur;
  Eigen::Quaterniond ct_from_sensor = Eigen::Quaterniond::Identity();
  Eigen::Vector3d bias_in_sensor = Eigen::Vector3d::Zero();  ///< rad/s; pooled rows carry NaN (biases are per trial)
  double residual_rms_rad_s = 0.0;
  double angle_to_pooled_deg = 0.0;  ///< 0 for the pooled row
  int samples_used = 0;
  bool converged = false;
  bool identifiable = false;
};

/// One estimated axis of one model in one window, with its errors against the anatomical truth.
struct WindowRecord {
  std::size_t trial_index = 0;
  TrialInfo trial;
  int window = 0;  ///< 1-based window number within the trial
  int start = 0;   ///< first sample (0-based)
  ModelKind model = ModelKind::hinge_norm;
  AnatomicalAxis axis = AnatomicalAxis::femur_flexion;
  AxisError error;                     ///< includes the sign-corrected axis in anatomical coordinates
  Eigen::Vector3d axis_in_sensor;      ///< the same axis in its bone's sensor frame, same sign as error.axis_in_anat
  double cost = 0.0;
  int iterations = 0;
  bool converged = false;
  bool identifiable = false;
  std::string termination;
  int samples_used = 0;
  int invalid_frames = 0;  ///< frames of this window without a valid optical pose of either bone
  double axis_sd_deg = 0.0;     ///< 1-sigma (RMS) angular uncertainty of the axis (models/axis_uncertainty.h)
  double residual_ratio = 0.0;  ///< residual RMS / the residual RMS of gyroscope noise alone
  /// Cost of the second distinct minimum / best cost - 1 (least-squares models; NaN when there is none)
  double second_minimum_ratio = std::numeric_limits<double>::quiet_NaN();
  /// Angle between this row's axis and the same axis of that second minimum (sign-free; NaN when there is none)
  double second_minimum_angle_deg = std::numeric_limits<double>::quiet_NaN();
  Trust trust = Trust::ok;  ///< the verdict (models/trust.h)
  /// Angle between this row's axis and the study's consensus axis of its model and bone (window_trust.h,
  /// apply_consensus_check), deg; NaN without an axis or a consensus.
  double consensus_angle_deg = std::numeric_limits<double>::quiet_NaN();
  /// Hinge models with the accelerometer term: the joint position r_F, r_T (point of the axis closest to both
  /// sensor origins) in the femur / tibia sensor frame, m; empty otherwise.
  std::optional<Eigen::Vector3d> joint_femur_in_sensor;
  std::optional<Eigen::Vector3d> joint_tibia_in_sensor;
};

/// A window reported rather than silently used.
struct FlaggedWindow {
  std::string trial;
  int window = 0;
  std::string model;  ///< empty when the flag concerns the window as a whole
  std::string axis;
  std::string reason;
};

struct TrialTracking {
  std::string trial;
  int samples = 0;
  int invalid_femur = 0;
  int invalid_tibia = 0;
  double fit_rms_femur_mm = 0.0;  ///< median per-frame marker fit RMS
  double fit_rms_tibia_mm = 0.0;
  int interpolated_samples = 0;   ///< marker samples filled by gap interpolation, both bones
  /// Frames whose cluster fit exceeded tracking.max_fit_rms_mm: fitted without their worst marker (marker samples
  /// left out, both bones' markers), or made invalid when no fit was within the limit (per bone).
  int outlier_marker_samples = 0;
  int rejected_frames_femur = 0;
  int rejected_frames_tibia = 0;
  /// How far each IMU turns against its cluster: RMS over 0.5-s lags of |sum omega dt| over the cluster's rotation
  /// angle (~1 for an IMU on that bone; a unit mistake gives 57.3 or 0.0175); NaN without enough motion.
  double turn_ratio_femur = std::numeric_limits<double>::quiet_NaN();
  double turn_ratio_tibia = std::numeric_limits<double>::quiet_NaN();
  /// Gyroscope white-noise sd used for the residual ratios (femur and tibia IMU) and where it came from:
  /// "still" (the trial's still periods, calibration/gyro_noise.h) or "stated" (pipeline.trust's noise density).
  double gyro_noise_femur_rad_s = 0.0;
  double gyro_noise_tibia_rad_s = 0.0;
  std::string gyro_noise_source_femur;
  std::string gyro_noise_source_tibia;
  /// The angle between the femur and tibia IMUs' mean specific forces in the lab frame (both gravity; pipeline.cpp,
  /// kMaxGravityAngle_deg), degrees; NaN without enough valid poses or without accelerometers.
  double gravity_angle_femur_to_tibia_deg = std::numeric_limits<double>::quiet_NaN();
  /// The clock offset the data still show after the declared sync (marker time = IMU time + offset, s; ~0 when the
  /// clocks agree; pipeline.cpp, kMaxResidualClockOffset_s), NaN where the estimate found no clear peak within
  /// +-0.2 s; and the largest correlation of the rate norms within that range (below 0.5: the recordings do not show
  /// the same motion, flagged). Both NaN where the estimate was not run (sweeps).
  double clock_offset_in_data_s = std::numeric_limits<double>::quiet_NaN();
  double clock_offset_peak_correlation = std::numeric_limits<double>::quiet_NaN();
};

/// A marker-free study: one model's consensus axis of one bone in one trial (pipeline/imu_only.h), the robust
/// combination of its trusted windows' axes.
struct ConsensusRecord {
  std::string trial;
  ModelKind model = ModelKind::hinge_norm;
  AnatomicalAxis axis = AnatomicalAxis::femur_flexion;  ///< femur_flexion: j_F (two-axes: l); tibia_rotation: j_T / k
  Eigen::Vector3d axis_in_sensor = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  int windows_used = 0;
  int windows_ok = 0;
  bool trusted = false;  ///< of the ok windows; false: no window was ok and it is of the identifiable ones
  double spread_median_deg = std::numeric_limits<double>::quiet_NaN();  ///< median angle of the windows to it
  double spread_p90_deg = std::numeric_limits<double>::quiet_NaN();
  double agreement_deg = std::numeric_limits<double>::quiet_NaN();  ///< angle to Eq. (2)'s consensus (NaN for it)
};

/// A marker-free study: the IMU-only decisions of one trial.
struct TrialImuOnly {
  std::string trial;
  int tibia_sign = 1;  ///< sign given to the tibia axis against j_F (pipeline/imu_only.h)
  bool sign_ambiguous = false;
  std::string sign_rule;  ///< what decided the tibia sign (ImuOnlyResult::sign_rule)
  double sign_residual_plus_rad_s = 0.0, sign_residual_minus_rad_s = 0.0;
  int flexion_sign = 1;
  double flexion_min_deg = std::numeric_limits<double>::quiet_NaN(), flexion_max_deg = std::numeric_limits<double>::quiet_NaN();
  int windows_without_motion = 0;
  double gyro_noise_rad_s = 0.0;
  std::string gyro_noise_source;
  std::vector<double> flexion_deg;  ///< per sample, IMU-only (relative to the first valid sample); NaN where unknown
};

struct StageTiming {
  std::string stage;
  double seconds = 0.0;
};

struct PipelineResult {
  /// false for a marker-free study: no anatomical truth, so the rows carry no errors and there are no alignments;
  /// `consensus` and `imu_only` hold what the IMUs alone give.
  bool truth = true;
  std::vector<AlignmentRecord> alignments;  ///< pooled rows first, then per trial, femur before tibia
  std::vector<WindowRecord> windows;        ///< trial, window, model, axis order
  std::vector<FlaggedWindow> flagged;
  std::vector<TrialTracking> tracking;
  std::vector<StageTiming> timings;
  std::vector<ConsensusRecord> consensus;  ///< marker-free studies: trial, model, axis order
  std::vector<TrialImuOnly> imu_only;      ///< marker-free studies: one per trial
  /// Per trial, in study order, when pipeline.angles.enabled: optical and IMU-only knee angles and their comparison.
  std::vector<TrialKneeAngles> knee_angles;
};

std::string to_string(AnatomicalAxis axis);

}  // namespace imualign
