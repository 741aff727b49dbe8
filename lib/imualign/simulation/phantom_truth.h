#pragma once
// Ground truth of a phantom study (see phantom.h). "written" quantities are computed against the Grood & Suntay
// frames of the landmarks as written to specimen.yaml (with CT noise), i.e. what the pipeline evaluates against;
// "noise_free" ones against the frames of the true landmarks. Units SI; angles in degrees where named _deg.
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "imualign/core/study.h"
#include "imualign/simulation/phantom_config.h"

namespace imualign {

/// Signed plane errors of a truth axis, in the pipeline's convention (issue 3, evaluation):
/// femur flexion axis: first = transverse atan2(y, x), second = frontal atan2(z, x);
/// tibia rotation axis: first = sagittal atan2(y, z), second = frontal atan2(x, z).
struct PlaneAngles {
  double first_deg = 0.0;
  double second_deg = 0.0;
};

struct PhantomBoneTruth {
  Bone bone = Bone::femur;
  /// Mechanical axis of this bone (femur: flexion axis e1; tibia: rotation axis e3), unit, with a positive
  /// component along its anatomical axis (femur I, tibia K).
  Eigen::Vector3d axis_in_anat_written = Eigen::Vector3d::UnitX();
  Eigen::Vector3d axis_in_anat_noise_free = Eigen::Vector3d::UnitX();
  PlaneAngles plane_errors_written;     ///< the errors a perfect estimator of the mechanical axis would get
  PlaneAngles plane_errors_noise_free;  ///< equal to the configured offsets
  Eigen::Vector3d axis_in_sensor = Eigen::Vector3d::UnitX();  ///< the same axis in this bone's IMU frame

  Eigen::Quaterniond ct_from_sensor = Eigen::Quaterniond::Identity();  ///< the paper's R^{OS}
  Eigen::Vector3d sensor_position_in_ct = Eigen::Vector3d::Zero();     ///< m
  Eigen::Quaterniond anat_from_sensor_written = Eigen::Quaterniond::Identity();
  Eigen::Quaterniond anat_from_sensor_noise_free = Eigen::Quaterniond::Identity();
  Eigen::Isometry3d anat_from_ct_written = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d anat_from_ct_noise_free = Eigen::Isometry3d::Identity();
  std::vector<NamedPoint> landmarks_noise_free;  ///< CT frame, m
  std::vector<NamedPoint> cluster_noise_free;    ///< CT frame, m
  double length_m = 0.0;                         ///< femur: |FHC - O|; tibia: |O - TAC|
};

struct PhantomTrialTruth {
  TrialInfo info;
  std::uint64_t seed = 0;                                           ///< the trial's own stream seed
  Eigen::Vector3d gyro_bias_femur_rad_s = Eigen::Vector3d::Zero();  ///< femur IMU frame
  Eigen::Vector3d gyro_bias_tibia_rad_s = Eigen::Vector3d::Zero();  ///< tibia IMU frame
  Eigen::Vector3d acc_bias_femur_m_s2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d acc_bias_tibia_m_s2 = Eigen::Vector3d::Zero();
  double mean_rate_femur_rad_s = 0.0;  ///< realised mean |omega| of the femur sensor (noise-free)
  double mean_rate_tibia_rad_s = 0.0;
  double sd_rate_femur_rad_s = 0.0;  ///< standard deviation over samples, as the paper reports
  double sd_rate_tibia_rad_s = 0.0;
  double flexion_min_deg = 0.0;  ///< realised Grood & Suntay flexion over the trial
  double flexion_max_deg = 0.0;
  double flexion_range_deg = 0.0;
  double adduction_range_deg = 0.0;          ///< max - min
  double internal_rotation_range_deg = 0.0;  ///< max - min
  double rate_scale = 0.0;                   ///< calibrated scale of the flexion phase rate
  int gap_count = 0;                         ///< marker gaps written over all markers
  int gap_samples = 0;                       ///< marker samples lost to gaps
};

struct PhantomTruth {
  PhantomConfig config;
  std::uint64_t seed = 0;
  Side side = Side::left;
  double ct_flexion_deg = 0.0;  ///< knee flexion at the CT scan
  double joint_gap_m = 0.0;
  PhantomBoneTruth femur;
  PhantomBoneTruth tibia;
  std::vector<PhantomTrialTruth> trials;  ///< same order as Study::trials
};

}  // namespace imualign
