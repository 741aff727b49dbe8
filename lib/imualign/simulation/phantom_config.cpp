#include "imualign/simulation/phantom_config.h"

#include <fmt/format.h>

#include <cmath>

#include "imualign/core/error.h"

namespace imualign {
namespace {

void check(bool ok, const char* field, const std::string& expected) {
  if (!ok) throw InputError(fmt::format("phantom config: {} must be {}", field, expected));
}
void check_range(const UniformRange& r, const char* field, double lo, double hi) {
  check(std::isfinite(r.min) && std::isfinite(r.max) && r.min <= r.max && r.min >= lo && r.max <= hi, field,
        fmt::format("an interval min <= max within [{}, {}]", lo, hi));
}
void check_value(double v, const char* field, double lo, double hi) {
  check(std::isfinite(v) && v >= lo && v <= hi, field, fmt::format("within [{}, {}]", lo, hi));
}

}  // namespace

void PhantomGeometry::validate() const {
  check_range(femur_length_m, "geometry.femur_length_m", 0.2, 0.7);
  check_range(tibia_length_m, "geometry.tibia_length_m", 0.2, 0.7);
  check_range(femur_condyle_width_m, "geometry.femur_condyle_width_m", 0.01, 0.12);
  check_range(tibia_condyle_width_m, "geometry.tibia_condyle_width_m", 0.01, 0.12);
  check_value(condyle_line_tilt_max_deg, "geometry.condyle_line_tilt_max_deg", 0.0, 20.0);
  check_range(joint_gap_m, "geometry.joint_gap_m", 0.0, 0.08);
  check_range(ct_flexion_deg, "geometry.ct_flexion_deg", -10.0, 90.0);
  check_range(femur_pin_height_m, "geometry.femur_pin_height_m", 0.0, 0.4);
  check_range(tibia_pin_height_m, "geometry.tibia_pin_height_m", 0.0, 0.4);
  check_range(cluster_distance_m, "geometry.cluster_distance_m", 0.0, 0.4);
  check_range(imu_distance_m, "geometry.imu_distance_m", 0.0, 0.4);
  check_value(cluster_size_m, "geometry.cluster_size_m", 0.01, 0.2);
  check_value(marker_jitter_m, "geometry.marker_jitter_m", 0.0, 0.25 * cluster_size_m);
  check(markers_per_cluster == 3 || markers_per_cluster == 4, "geometry.markers_per_cluster", "3 or 4");
}

void KneeKinematics::validate() const {
  for (auto [v, name] : {std::pair{femur_transverse_offset_deg, "knee.femur_transverse_offset_deg"},
                         std::pair{femur_frontal_offset_deg, "knee.femur_frontal_offset_deg"},
                         std::pair{tibia_sagittal_offset_deg, "knee.tibia_sagittal_offset_deg"},
                         std::pair{tibia_frontal_offset_deg, "knee.tibia_frontal_offset_deg"}})
    check_value(v, name, -45.0, 45.0);
  check_value(internal_rotation_at_110_deg, "knee.internal_rotation_at_110_deg", -45.0, 45.0);
  check_value(internal_rotation_scale_deg, "knee.internal_rotation_scale_deg", 1.0, 1000.0);
  check_value(adduction_at_110_deg, "knee.adduction_at_110_deg", -20.0, 20.0);
  check_value(internal_rotation_rms_deg, "knee.internal_rotation_rms_deg", 0.0, 20.0);
  check_value(adduction_rms_deg, "knee.adduction_rms_deg", 0.0, 20.0);
  check_range(secondary_band_hz, "knee.secondary_band_hz", 0.01, 10.0);
  check_value(rollback_at_110_m, "knee.rollback_at_110_m", -0.05, 0.05);
  check_value(extension_deg, "knee.extension_deg", -10.0, 60.0);
  check_value(flexion_jitter_rms_deg, "knee.flexion_jitter_rms_deg", 0.0, 10.0);
}

void LimbMotion::validate() const {
  check_value(hip_flexion_coupling, "limb.hip_flexion_coupling", -1.0, 2.0);
  check_value(hip_flexion_rms_deg, "limb.hip_flexion_rms_deg", 0.0, 45.0);
  check_value(hip_abduction_rms_deg, "limb.hip_abduction_rms_deg", 0.0, 45.0);
  check_value(hip_rotation_rms_deg, "limb.hip_rotation_rms_deg", 0.0, 45.0);
  check_value(hip_translation_rms_m, "limb.hip_translation_rms_m", 0.0, 0.2);
  check_range(band_hz, "limb.band_hz", 0.01, 10.0);
  check_value(plane_tilt_max_deg, "limb.plane_tilt_max_deg", 0.0, 45.0);
  check_value(mixed_plane_amplitude_deg, "limb.mixed_plane_amplitude_deg", 0.0, 180.0);
  check_value(mixed_plane_period_s, "limb.mixed_plane_period_s", 1.0, 1000.0);
}

void ExcitationProfile::validate() const {
  check_value(slow_rate_rad_s, "excitation.slow_rate_rad_s", 0.05, 20.0);
  check_value(fast_rate_rad_s, "excitation.fast_rate_rad_s", 0.05, 20.0);
  check_value(rate_modulation, "excitation.rate_modulation", 0.0, 0.6);
  check_range(modulation_band_hz, "excitation.modulation_band_hz", 0.01, 10.0);
  check_value(mixed_transition_s, "excitation.mixed_transition_s", 0.01, 100.0);
  check_range(mixed_period_s, "excitation.mixed_period_s", mixed_transition_s, 1000.0);
  check_value(rest_s, "excitation.rest_s", 0.0, 100.0);
  check_value(ramp_s, "excitation.ramp_s", 0.0, 100.0);
  check(calibration_iterations >= 0 && calibration_iterations <= 50, "excitation.calibration_iterations",
        "within [0, 50]");
}

void PhantomNoise::validate() const {
  check_value(gyro_noise_density_rad_s_sqrt_hz, "noise.gyro_noise_density_rad_s_sqrt_hz", 0.0, 0.1);
  check_value(gyro_bias_max_rad_s, "noise.gyro_bias_max_rad_s", 0.0, 1.0);
  check_value(acc_noise_density_m_s2_sqrt_hz, "noise.acc_noise_density_m_s2_sqrt_hz", 0.0, 1.0);
  check_value(acc_bias_max_m_s2, "noise.acc_bias_max_m_s2", 0.0, 5.0);
  check_value(marker_noise_m, "noise.marker_noise_m", 0.0, 0.01);
  check_value(gap_rate_per_s, "noise.gap_rate_per_s", 0.0, 10.0);
  check(gap_min_samples >= 1 && gap_max_samples >= gap_min_samples && gap_max_samples <= 10000,
        "noise.gap_min_samples/gap_max_samples", "1 <= min <= max <= 10000");
  check_value(ct_landmark_noise_m, "noise.ct_landmark_noise_m", 0.0, 0.01);
  check_value(ct_marker_noise_m, "noise.ct_marker_noise_m", 0.0, 0.01);
}

void PhantomConfig::validate() const {
  check(!preset.empty(), "preset", "a non-empty name");
  check(!study_name.empty(), "study_name", "a non-empty name");
  check_value(sample_rate_hz, "sample_rate_hz", 1.0, 10000.0);
  check_value(trial_duration_s, "trial_duration_s", 1.0, 3600.0);
  check(!rom_deg.empty(), "rom_deg", "a non-empty list");
  for (double r : rom_deg) check_value(r, "rom_deg", 1.0, 160.0);
  check(windows.length > 0 && windows.count > 0 && windows.offset >= 0, "windows",
        "length > 0, count > 0, offset >= 0");
  geometry.validate();
  knee.validate();
  limb.validate();
  excitation.validate();
  noise.validate();
}

}  // namespace imualign
