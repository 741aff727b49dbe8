#pragma once
// The phantom's analytic kinematics: the specimen built for a seed, and per trial the pose, angular velocity and
// acceleration of every rigid body at any time t, exact to rounding (no numerical differentiation). The sampled
// study of simulate_phantom is these states plus measurement noise.
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "imualign/core/study.h"
#include "imualign/simulation/motion_signals.h"
#include "imualign/simulation/phantom_config.h"

namespace imualign {

/// Gravity in the lab frame (z up); m/s^2.
inline const Eigen::Vector3d kGravityInLab{0.0, 0.0, -9.81};

/// One bone of the true specimen, in its Grood & Suntay anatomical frame (origin at the condyle midpoint).
struct PhantomBoneModel {
  std::vector<NamedPoint> landmarks_in_anat;                           ///< m, noise-free
  std::vector<NamedPoint> cluster_in_anat;                             ///< m, noise-free
  Eigen::Isometry3d anat_from_sensor = Eigen::Isometry3d::Identity();  ///< IMU pose on the bone pin
  Eigen::Isometry3d ct_from_anat = Eigen::Isometry3d::Identity();      ///< the bone in the CT scan
  /// Columns: mechanical frame axes in anatomical coordinates (femur: x = flexion axis e1; tibia: z = rotation
  /// axis e3).
  Eigen::Matrix3d anat_from_mech = Eigen::Matrix3d::Identity();
  double length_m = 0.0;
};

struct PhantomSpecimenModel {
  Side side = Side::left;
  double joint_gap_m = 0.0;     ///< h: tibia origin below the femur origin along the tibia mechanical axis
  double ct_flexion_deg = 0.0;  ///< knee flexion at the CT scan
  PhantomBoneModel femur;
  PhantomBoneModel tibia;
};

/// The specimen of a seed (its own random stream; independent of the trials).
PhantomSpecimenModel make_phantom_specimen(const PhantomConfig& config, std::uint64_t specimen_seed);

/// Knee angles of the Grood & Suntay JCS, clinical signs (flexion positive, adduction = varus positive,
/// internal tibial rotation positive) for either side; rad, and roll-back in m.
struct KneeAngles {
  Jet flexion;
  Jet adduction;
  Jet internal_rotation;
  Jet rollback;
};

/// femur_anat_from_tibia_anat for knee angles (values only).
Eigen::Isometry3d femur_anat_from_tibia_anat(const PhantomSpecimenModel& specimen, double flexion_rad,
                                             double adduction_rad, double internal_rotation_rad, double rollback_m);

/// State of one rigid body: pose lab_from_body, body-frame angular velocity and the specific force
/// lab_from_body^T (a - g) at its origin.
struct BodyState {
  Eigen::Matrix3d lab_from_body = Eigen::Matrix3d::Identity();
  Eigen::Vector3d position_in_lab = Eigen::Vector3d::Zero();         ///< m
  Eigen::Vector3d velocity_in_lab = Eigen::Vector3d::Zero();         ///< m/s
  Eigen::Vector3d acceleration_in_lab = Eigen::Vector3d::Zero();     ///< m/s^2
  Eigen::Vector3d omega_in_body = Eigen::Vector3d::Zero();           ///< rad/s
  Eigen::Vector3d specific_force_in_body = Eigen::Vector3d::Zero();  ///< m/s^2
};

struct PhantomState {
  BodyState femur_sensor;
  BodyState tibia_sensor;
  Eigen::Isometry3d lab_from_femur_ct = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d lab_from_tibia_ct = Eigen::Isometry3d::Identity();
  KneeAngles knee;
};

/// The analytic motion of one trial: knee kinematics, limb motion by movement plane and the flexion excitation,
/// with the phase rate calibrated at construction so the mean |omega| of the two sensors meets the target.
class PhantomTrialMotion {
 public:
  PhantomTrialMotion(const PhantomConfig& config, const PhantomSpecimenModel& specimen, const TrialInfo& info,
                     std::uint64_t motion_seed);
  /// State at time t (s from the first sample). Allocation-free.
  PhantomState evaluate(double t_s) const;
  /// Calibrated scale of the flexion phase rate.
  double rate_scale() const { return rate_scale_; }

 private:
  KneeAngles knee_angles(const Jet& tau) const;
  double mean_sensor_rate(int stride) const;

  const PhantomSpecimenModel* specimen_;
  double rom_rad_ = 0.0;
  double extension_rad_ = 0.0;
  double rate_scale_ = 1.0;
  double modulation_level_ = 0.0;  // rad/s per unit of modulation
  double duration_s_ = 0.0;
  double sample_rate_hz_ = 100.0;
  double target_rate_ = 0.0;
  MotionClock clock_;
  SmoothLevels levels_;
  BandLimited modulation_;
  BandLimited flexion_jitter_;
  BandLimited adduction_;
  BandLimited internal_rotation_;
  BandLimited hip_flexion_;
  BandLimited hip_abduction_;
  BandLimited hip_rotation_;
  std::array<BandLimited, 3> hip_translation_;
  double internal_rotation_amplitude_rad_ = 0.0;
  double internal_rotation_scale_rad_ = 1.0;
  double adduction_per_flexion_ = 0.0;
  double rollback_per_flexion_m_ = 0.0;
  double hip_coupling_ = 0.0;
  double hip_flexion_offset_rad_ = 0.0;
  bool mixed_plane_ = false;
  double plane_amplitude_rad_ = 0.0;
  double plane_omega_ = 0.0;
  double plane_phase_ = 0.0;
  Eigen::Matrix3d lab_from_hip_ = Eigen::Matrix3d::Identity();
  Eigen::Vector3d hip_in_lab_ = Eigen::Vector3d::Zero();
};

}  // namespace imualign
