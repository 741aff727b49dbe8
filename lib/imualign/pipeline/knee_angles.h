#pragma once
// Knee angles of one trial of a marker study, two ways, and how they compare (issue 12):
//   - optical: Grood & Suntay (1983) angles (geometry/joint_angles.h) of
//       femur_anat_from_tibia_anat = femur_anat_from_ct * ct_from_lab_F * lab_from_ct_T * tibia_ct_from_anat
//     from the tracked clusters and the CT anatomical frames; NaN where either cluster pose is invalid;
//   - IMU-only: the flexion of pipeline/imu_only.h from the trial's two IMUs alone (no markers, no alignment);
//   - the comparison of the IMU-only flexion against the optical flexion: constant offset, RMSE after removing it,
//     Pearson correlation, over the samples where both are finite.
// The IMU-only sign rule (the longer tail is flexion) has nothing to go by on excitations that swing evenly, so the
// comparison is reported twice: of the angle as the IMU-only path produced it (with `sign_agrees`, the sign of its
// correlation with the optical flexion), and of the sign-corrected angle, named so.
#include <limits>
#include <string>
#include <vector>

#include "imualign/core/study.h"
#include "imualign/geometry/anatomical_frame.h"

namespace imualign {

struct KneeAngleOptions {
  int window_length = 500;  ///< samples per IMU-only axis window; the study's window length (default 500)
  double lowpass_hz = 0.0;  ///< models' gyroscope low-pass cut-off of the IMU-only path, Hz; 0 (default) = off
  int lowpass_order = 2;
  int tibia_sign = 0;    ///< ImuOnlyOptions::tibia_sign
  int flexion_sign = 0;  ///< ImuOnlyOptions::flexion_sign
  /// The IMU-only path's windows: these first samples (the study's windows of the trial) when given, else its
  /// default placement (ImuOnlyOptions::windows).
  std::vector<int> window_starts;
  void validate(double sample_rate_hz) const;  ///< throws std::invalid_argument
};

/// Grood & Suntay angles per sample, clinical signs (flexion, adduction = varus, internal tibial rotation positive);
/// NaN where the pose of either bone is invalid.
struct OpticalKneeAngles {
  std::vector<double> flexion_deg;
  std::vector<double> internal_rotation_deg;
  std::vector<double> adduction_deg;
};

/// One angle series against a reference, over the samples where both are finite. NaN fields when fewer than two
/// such samples (or, for the correlation, when either series is constant over them).
struct AngleComparison {
  int samples = 0;                                              ///< samples where both are finite
  double offset_deg = std::numeric_limits<double>::quiet_NaN();  ///< mean(estimate - reference)
  double rmse_deg = std::numeric_limits<double>::quiet_NaN();    ///< RMS(estimate - reference - offset)
  double correlation = std::numeric_limits<double>::quiet_NaN(); ///< Pearson r
};

struct TrialKneeAngles {
  std::string trial;
  std::vector<double> time_s;  ///< the IMU clock of the trial
  /// IMU-only flexion per sample, as pipeline/imu_only.h produced it (its zero is the first valid sample, its sign
  /// the longer-tail rule); NaN where unknown.
  std::vector<double> imu_flexion_deg;
  OpticalKneeAngles optical;
  int imu_flexion_sign = 1;         ///< the sign the IMU-only path chose (ImuOnlyResult::flexion_sign)
  bool imu_tibia_sign_ambiguous = false;  ///< ImuOnlyResult::sign_ambiguous
  int imu_windows_used = 0;         ///< windows in the IMU-only femur consensus
  std::string imu_note;             ///< why the IMU-only flexion is missing, if it is; empty otherwise
  AngleComparison as_produced;      ///< imu_flexion_deg against optical.flexion_deg
  /// as_produced.correlation > 0: the IMU-only sign rule chose flexion's sign. False when it chose the opposite
  /// or when there is nothing to compare.
  bool sign_agrees = false;
  /// sign_corrected_sign * imu_flexion_deg against optical.flexion_deg, where sign_corrected_sign = -1 when the
  /// correlation as produced is negative, else +1 (the sign taken from the optical angle: a validation figure, not
  /// available without markers).
  AngleComparison sign_corrected;
  int sign_corrected_sign = 1;
};

/// The knee's rotation of one sample, femur_anat_from_tibia_anat = femur_anat_from_ct * ct_from_lab_F * lab_from_ct_T
/// * tibia_ct_from_anat, from the two tracked cluster rotations (the input of geometry/joint_angles.h).
Eigen::Matrix3d femur_anat_from_tibia_anat(const AnatomicalFrames& frames, const Eigen::Quaterniond& lab_from_femur_ct,
                                           const Eigen::Quaterniond& lab_from_tibia_ct);

/// Optical Grood & Suntay angles of one trial. lab_from_*_ct: the tracked cluster rotations per sample
/// (geometry/cluster_tracking.h), valid where *_valid is 1. Throws std::invalid_argument on differing lengths.
OpticalKneeAngles optical_knee_angles(const RotationSeries& lab_from_femur_ct, const ValidMask& femur_valid,
                                      const RotationSeries& lab_from_tibia_ct, const ValidMask& tibia_valid,
                                      const AnatomicalFrames& frames, Side side);

/// estimate against reference; throws std::invalid_argument on differing lengths.
AngleComparison compare_angles(const std::vector<double>& estimate_deg, const std::vector<double>& reference_deg);

/// Both angle sets of one trial and their comparison. A trial without accelerometer samples for every gyroscope
/// sample, or windows shorter than the IMU-only path's 10 samples, has no IMU-only flexion (imu_note says so; the
/// comparison fields stay NaN). Throws std::invalid_argument
/// on differing lengths or invalid options.
TrialKneeAngles trial_knee_angles(const Trial& trial, const RotationSeries& lab_from_femur_ct,
                                  const ValidMask& femur_valid, const RotationSeries& lab_from_tibia_ct,
                                  const ValidMask& tibia_valid, const AnatomicalFrames& frames, Side side,
                                  double sample_rate_hz, const KneeAngleOptions& options = {});

}  // namespace imualign
