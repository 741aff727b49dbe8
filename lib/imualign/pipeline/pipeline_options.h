#pragma once
// Options of the validation pipeline: everything under `pipeline:` in study.yaml
// (listed with defaults in config/pipeline-defaults.yaml).
#include "imualign/calibration/sensor_alignment.h"
#include "imualign/geometry/cluster_tracking.h"
#include "imualign/models/hinge.h"
#include "imualign/models/knee_2dof.h"
#include "imualign/models/trust.h"
#include "imualign/models/two_axes.h"

namespace imualign {

enum class AlignmentMode { pooled, per_trial };

/// What the models see of the IMU signals (`pipeline: models:`), separate from the alignment stage's filter.
struct ModelSignalOptions {
  /// Zero-phase Butterworth low-pass of the gyroscope (and, with the accelerometer term, the accelerometer) as
  /// the models see it; Hz; 0 (default) = off, as in the paper's in-vitro design with bone pins. Skin-mounted
  /// sensors wobble at 10-15 Hz about the limb's long axis and Eq. (2) can lock onto it: 4 Hz keeps gait's knee
  /// motion (most of its power below 3 Hz) and removes the wobble (docs/imu-only.md).
  double lowpass_hz = 0.0;
  int lowpass_order = 2;  ///< Butterworth order of one pass (run forward and backward)
  void validate() const;  ///< the range checks that need no sample rate; the cut-off below fs/2 is checked with it
};

/// The knee-angle stage (pipeline/knee_angles.h): optical Grood & Suntay and IMU-only angles per sample of every
/// trial, and their comparison. Sweeps switch it off (they need only the axes).
struct AnglesOptions {
  bool enabled = true;  ///< compute results/angles.csv and the comparison; default true
  /// The IMU-only path's sign decisions (pipeline/imu_only.h), for recordings its rules cannot decide (one that
  /// starts flexed): +1 or -1 forces the tibia axis's sign against the femur's / the flexion sign; 0 (default):
  /// from the data.
  int tibia_sign = 0;
  int flexion_sign = 0;
  void validate() const;
};

struct PipelineOptions {
  TrackingOptions tracking{};
  AlignmentMode alignment_mode = AlignmentMode::pooled;  ///< pooled: one ct_from_sensor per bone from all trials
  AlignmentOptions alignment{};
  bool remove_bias = true;  ///< subtract the alignment stage's gyroscope bias before the models
  ModelSignalOptions models{};
  HingeOptions hinge{};
  TwoAxesOptions two_axes{};
  Knee2DofOptions knee_2dof{};  ///< beyond the paper: used only when `models:` lists knee_2dof
  TrustOptions trust = default_trust_options();  ///< axis_sd_deg, residual_ratio and trust of every row
  AnglesOptions angles{};  ///< the knee-angle stage, after the models
  void validate() const;
};

}  // namespace imualign
