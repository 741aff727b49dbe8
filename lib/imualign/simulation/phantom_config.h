#pragma once
// Parameters of the digital cadaver phantom (see phantom.h and docs/phantom.md). Lengths in metres, angles in
// degrees where the name says _deg, rates in rad/s; every default is the `paper` preset.
#include <string>
#include <vector>

#include "imualign/core/study.h"

namespace imualign {

/// A closed interval [min, max] from which a specimen or trial parameter is drawn uniformly.
struct UniformRange {
  double min = 0.0;
  double max = 0.0;
};

/// Specimen geometry (Grood & Suntay landmarks, bone pins). Drawn once per seed.
struct PhantomGeometry {
  UniformRange femur_length_m{0.40, 0.44};           ///< |FHC - femur origin|; m; 0.40-0.44
  UniformRange tibia_length_m{0.36, 0.40};           ///< |tibia origin - TAC|; m; 0.36-0.40
  UniformRange femur_condyle_width_m{0.040, 0.050};  ///< |FMCC - FLCC|; m; 40-50 mm
  UniformRange tibia_condyle_width_m{0.040, 0.050};  ///< |TMCC - TLCC|; m; 40-50 mm
  double condyle_line_tilt_max_deg = 3.0;            ///< frontal-plane tilt of the condyle line against I; deg; 3
  UniformRange joint_gap_m{0.018, 0.026};            ///< femur origin to tibia origin at full extension, h; m; 18-26 mm
  UniformRange ct_flexion_deg{3.0, 10.0};            ///< knee flexion at the CT scan; deg; 3-10
  UniformRange femur_pin_height_m{0.15, 0.25};       ///< femur pin along +K from the femur origin; m
  UniformRange tibia_pin_height_m{0.12, 0.20};       ///< tibia pin along -K from the tibia origin; m
  UniformRange cluster_distance_m{0.08, 0.12};       ///< bone axis to cluster centre along the pin; m
  UniformRange imu_distance_m{0.04, 0.06};           ///< bone axis to IMU centre along the pin; m
  double cluster_size_m = 0.04;    ///< scale of the marker pattern (marker to cluster centre); m; 40 mm
  double marker_jitter_m = 0.008;  ///< per-coordinate jitter of the pattern (no two clusters alike); m
  int markers_per_cluster = 3;     ///< 3 or 4 pin markers per bone; the paper used three per cluster
  void validate() const;
};

/// Knee kinematics as a Grood & Suntay joint coordinate system (flexion about the femur-fixed mechanical flexion
/// axis e1, ab/adduction about the floating axis e2 = e3 x e1, axial rotation about the tibia-fixed mechanical
/// rotation axis e3). Offsets use the pipeline's plane-error signs: femur flexion axis v in femur anatomical
/// coordinates has transverse = atan2(v_y, v_x), frontal = atan2(v_z, v_x); tibia rotation axis v in tibia
/// anatomical coordinates has sagittal = atan2(v_y, v_z), frontal = atan2(v_x, v_z).
struct KneeKinematics {
  double femur_transverse_offset_deg = 1.5;  ///< mechanical vs anatomical flexion axis, transverse; deg; 1.5
  double femur_frontal_offset_deg = -2.5;    ///< mechanical vs anatomical flexion axis, frontal; deg; -2.5
  double tibia_sagittal_offset_deg = 2.0;    ///< mechanical vs anatomical rotation axis, sagittal; deg; 2
  double tibia_frontal_offset_deg = 1.5;     ///< mechanical vs anatomical rotation axis, frontal; deg; 1.5
  /// Tibial internal rotation coupled to flexion, r(a) = A (1 - exp(-a / a_s)) (screw-home; Wilson et al. 2000,
  /// Iwaki et al. 2000): internal rotation reached at 110 deg flexion, A (1 - exp(-110 / a_s)); deg; 6
  double internal_rotation_at_110_deg = 6.0;
  double internal_rotation_scale_deg = 40.0;  ///< a_s, flexion over which the coupling saturates; deg; 40
  double adduction_at_110_deg = 2.0;          ///< linear varus coupling at 110 deg flexion; deg; 2
  double internal_rotation_rms_deg = 1.5;     ///< independent band-limited axial rotation, RMS; deg; 1.5
  double adduction_rms_deg = 0.7;             ///< independent band-limited ab/adduction, RMS; deg; 0.7
  UniformRange secondary_band_hz{0.2, 1.5};   ///< frequency band of the independent components; Hz
  double rollback_at_110_m = 0.008;           ///< posterior femoral roll-back on the tibia, linear in flexion; m; 8 mm
  double extension_deg = 5.0;                 ///< flexion at the extended end of every cycle; deg; 5
  double flexion_jitter_rms_deg = 0.5;        ///< band-limited deviation from the commanded profile, RMS; deg; 0.5
  void validate() const;
};

/// Whole-limb motion imposed by the physiotherapist; the hip is free (limb disarticulated at the hip).
struct LimbMotion {
  /// Hip flexion coupled to knee flexion, theta_hip = c * flexion (heel-slide-like: both bones move); -; 0.5
  double hip_flexion_coupling = 0.5;
  double hip_flexion_rms_deg = 5.0;         ///< independent band-limited hip flexion, RMS; deg; 5
  double hip_abduction_rms_deg = 2.5;       ///< out-of-plane hip ab/adduction, RMS; deg; 2.5
  double hip_rotation_rms_deg = 2.5;        ///< out-of-plane hip axial rotation, RMS; deg; 2.5
  double hip_translation_rms_m = 0.01;      ///< band-limited hip-centre translation per axis, RMS; m; 10 mm
  UniformRange band_hz{0.1, 1.0};           ///< frequency band of the limb components; Hz
  double plane_tilt_max_deg = 3.0;          ///< fixed planes: tilt of the flexion axis from horizontal/vertical; deg
  double mixed_plane_amplitude_deg = 90.0;  ///< mixed: the plane turns between vertical and horizontal; deg; 90
  double mixed_plane_period_s = 12.0;       ///< mixed: period of the re-orientation; s; 12
  void validate() const;
};

/// Flexion excitation: phase phi(t) with flexion = extension + RoM (1 - cos phi) / 2, phi' scaled per trial so the
/// mean angular-velocity norm of the two sensors meets the target.
struct ExcitationProfile {
  double slow_rate_rad_s = 0.7;                ///< target mean |omega| per sensor, slow (paper: 0.73/0.62); rad/s; 0.7
  double fast_rate_rad_s = 1.5;                ///< target mean |omega| per sensor, fast (paper: 1.55/1.51); rad/s; 1.5
  double rate_modulation = 0.3;                ///< band-limited relative modulation of phi' (RMS); -; 0.3
  UniformRange modulation_band_hz{0.05, 0.4};  ///< band of the phase-rate modulation; Hz
  UniformRange mixed_period_s{3.0, 7.0};       ///< mixed: duration of each slow or fast period; s; 3-7
  double mixed_transition_s = 1.0;             ///< mixed: smooth transition between periods; s; 1
  double rest_s = 0.5;                         ///< still limb at the start of every trial; s; 0.5
  double ramp_s = 1.0;                         ///< smooth start after the rest; s; 1
  int calibration_iterations = 6;              ///< fixed-point iterations of the rate scale; -; 6
  void validate() const;
};

/// Measurement noise. Defaults: Xsens MTw Awinda data sheet (gyro 0.01 deg/s/sqrt(Hz), acc 200 ug/sqrt(Hz)),
/// Vicon-class marker noise, CT landmark localisation on 3D bone models.
struct PhantomNoise {
  double gyro_noise_density_rad_s_sqrt_hz = 1.745329e-4;  ///< white noise, sd = density sqrt(fs); 0.01 deg/s/rtHz
  double gyro_bias_max_rad_s = 8.726646e-3;         ///< constant bias per axis, uniform in +-max per trial; 0.5 deg/s
  double acc_noise_density_m_s2_sqrt_hz = 1.96e-3;  ///< white noise density; m/s^2/rtHz; 200 ug/rtHz
  double acc_bias_max_m_s2 = 0.02;                  ///< constant bias per axis, uniform in +-max per trial; m/s^2; 0.02
  double marker_noise_m = 0.0003;                   ///< white noise per coordinate; m; 0.3 mm
  double gap_rate_per_s = 0.05;                     ///< gaps per marker per second (Poisson); 1/s; 0.05
  int gap_min_samples = 2;                          ///< shortest gap; samples; 2
  int gap_max_samples = 8;                          ///< longest gap; samples; 8 (below the tracker's 10-sample bridge)
  double ct_landmark_noise_m = 0.00075;             ///< landmark localisation noise per coordinate; m; 0.75 mm
  double ct_marker_noise_m = 0.00025;               ///< pin-marker centroid noise in CT per coordinate; m; 0.25 mm
  void validate() const;
};

struct PhantomConfig {
  std::string preset = "paper";  ///< name recorded in the study and truth
  std::string study_name = "weygers2021-phantom";
  Side side = Side::left;
  double sample_rate_hz = 100.0;             ///< IMU and optical rate; Hz; 100
  double trial_duration_s = 30.0;            ///< s; 30
  std::vector<double> rom_deg{60.0, 110.0};  ///< flexion ranges of the design (gait, squat); deg
  WindowSpec windows;                        ///< written to study.yaml; 4 x 500 samples
  PhantomGeometry geometry;
  KneeKinematics knee;
  LimbMotion limb;
  ExcitationProfile excitation;
  PhantomNoise noise;
  /// Throws InputError naming the first field out of range.
  void validate() const;
};

}  // namespace imualign
