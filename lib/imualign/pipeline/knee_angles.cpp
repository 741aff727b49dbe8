#include "imualign/pipeline/knee_angles.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "imualign/geometry/joint_angles.h"
#include "imualign/pipeline/imu_only.h"

namespace imualign {

namespace {
constexpr int kMinImuOnlyWindow = 10;  // ImuOnlyOptions::validate's smallest window
}  // namespace

void KneeAngleOptions::validate(double sample_rate_hz) const {
  if (window_length < 1)
    throw std::invalid_argument(fmt::format("KneeAngleOptions: window_length must be positive, got {}", window_length));
  ImuOnlyOptions o;
  o.window_length = std::max(window_length, kMinImuOnlyWindow);
  o.lowpass_hz = lowpass_hz;
  o.validate(sample_rate_hz);
}

Eigen::Matrix3d femur_anat_from_tibia_anat(const AnatomicalFrames& frames, const Eigen::Quaterniond& lab_from_femur_ct,
                                           const Eigen::Quaterniond& lab_from_tibia_ct) {
  const Eigen::Matrix3d femur_anat_from_ct = frames.femur_anat_from_ct.linear();
  const Eigen::Matrix3d tibia_ct_from_anat = frames.tibia_anat_from_ct.linear().transpose();
  return femur_anat_from_ct * lab_from_femur_ct.toRotationMatrix().transpose() * lab_from_tibia_ct.toRotationMatrix() *
         tibia_ct_from_anat;
}

OpticalKneeAngles optical_knee_angles(const RotationSeries& lab_from_femur_ct, const ValidMask& femur_valid,
                                      const RotationSeries& lab_from_tibia_ct, const ValidMask& tibia_valid,
                                      const AnatomicalFrames& frames, Side side) {
  const std::size_t n = lab_from_femur_ct.size();
  if (femur_valid.size() != n || lab_from_tibia_ct.size() != n || tibia_valid.size() != n)
    throw std::invalid_argument(fmt::format("optical_knee_angles: series of {}, {}, {} and {} samples", n,
                                            femur_valid.size(), lab_from_tibia_ct.size(), tibia_valid.size()));
  OpticalKneeAngles out;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  out.flexion_deg.assign(n, nan);
  out.internal_rotation_deg.assign(n, nan);
  out.adduction_deg.assign(n, nan);
  for (std::size_t k = 0; k < n; ++k) {
    if (!femur_valid[k] || !tibia_valid[k]) continue;
    const KneeAnglesDeg a =
        grood_suntay_angles(femur_anat_from_tibia_anat(frames, lab_from_femur_ct[k], lab_from_tibia_ct[k]), side);
    out.flexion_deg[k] = a.flexion_deg;
    out.internal_rotation_deg[k] = a.internal_rotation_deg;
    out.adduction_deg[k] = a.adduction_deg;
  }
  return out;
}

AngleComparison compare_angles(const std::vector<double>& estimate_deg, const std::vector<double>& reference_deg) {
  if (estimate_deg.size() != reference_deg.size())
    throw std::invalid_argument(fmt::format("compare_angles: {} estimated and {} reference samples",
                                            estimate_deg.size(), reference_deg.size()));
  // Two passes (means, then centred sums): the angles are tens of degrees with offsets of as many, and the
  // one-pass formulas lose digits there.
  AngleComparison c;
  double sum_e = 0.0, sum_r = 0.0;
  for (std::size_t k = 0; k < estimate_deg.size(); ++k) {
    if (!std::isfinite(estimate_deg[k]) || !std::isfinite(reference_deg[k])) continue;
    sum_e += estimate_deg[k];
    sum_r += reference_deg[k];
    ++c.samples;
  }
  if (c.samples < 2) return c;
  const double n = static_cast<double>(c.samples);
  const double mean_e = sum_e / n, mean_r = sum_r / n;
  c.offset_deg = mean_e - mean_r;
  double see = 0.0, srr = 0.0, ser = 0.0, sdd = 0.0;
  for (std::size_t k = 0; k < estimate_deg.size(); ++k) {
    if (!std::isfinite(estimate_deg[k]) || !std::isfinite(reference_deg[k])) continue;
    const double e = estimate_deg[k] - mean_e, r = reference_deg[k] - mean_r;
    see += e * e;
    srr += r * r;
    ser += e * r;
    sdd += (e - r) * (e - r);  // estimate - reference - offset
  }
  c.rmse_deg = std::sqrt(sdd / n);
  if (see > 0.0 && srr > 0.0) c.correlation = ser / std::sqrt(see * srr);
  return c;
}

TrialKneeAngles trial_knee_angles(const Trial& trial, const RotationSeries& lab_from_femur_ct,
                                  const ValidMask& femur_valid, const RotationSeries& lab_from_tibia_ct,
                                  const ValidMask& tibia_valid, const AnatomicalFrames& frames, Side side,
                                  double sample_rate_hz, const KneeAngleOptions& options) {
  options.validate(sample_rate_hz);
  const Eigen::Index n = trial.imu_femur.gyr_rad_s.rows();
  if (trial.imu_tibia.gyr_rad_s.rows() != n || static_cast<Eigen::Index>(lab_from_femur_ct.size()) != n)
    throw std::invalid_argument(fmt::format("trial_knee_angles: trial {}: {} femur IMU, {} tibia IMU and {} optical "
                                            "samples",
                                            trial.info.id, n, trial.imu_tibia.gyr_rad_s.rows(),
                                            lab_from_femur_ct.size()));
  TrialKneeAngles out;
  out.trial = trial.info.id;
  out.time_s.resize(static_cast<std::size_t>(n));
  for (Eigen::Index k = 0; k < n; ++k)
    out.time_s[static_cast<std::size_t>(k)] =
        trial.imu_femur.time_s.size() == n ? trial.imu_femur.time_s[k] : static_cast<double>(k) / sample_rate_hz;
  out.optical = optical_knee_angles(lab_from_femur_ct, femur_valid, lab_from_tibia_ct, tibia_valid, frames, side);
  out.imu_flexion_deg.assign(static_cast<std::size_t>(n), std::numeric_limits<double>::quiet_NaN());

  if (trial.imu_femur.acc_m_s2.rows() != n || trial.imu_tibia.acc_m_s2.rows() != n) {
    out.imu_note = "no IMU-only flexion: the orientation filter needs an accelerometer sample for every gyroscope "
                   "sample";
    return out;
  }
  if (options.window_length < kMinImuOnlyWindow) {
    out.imu_note = fmt::format("no IMU-only flexion: windows of {} samples are shorter than the IMU-only path's {}",
                               options.window_length, kMinImuOnlyWindow);
    return out;
  }
  ImuOnlyOptions imu;
  imu.window_length = options.window_length;
  imu.lowpass_hz = options.lowpass_hz;
  imu.lowpass_order = options.lowpass_order;
  imu.tibia_sign = options.tibia_sign;
  imu.flexion_sign = options.flexion_sign;
  imu.relative_models.clear();  // the flexion needs Eq. (2)'s axes and the heading only
  imu.flexion_fusion = false;   // and not the gyroscope-accelerometer cross-check
  if (!options.window_starts.empty()) {
    imu.windows = ImuOnlyWindows::given;
    imu.starts = options.window_starts;
  }
  const ImuOnlyResult r = estimate_imu_only(trial.imu_femur, trial.imu_tibia, sample_rate_hz, imu);
  out.imu_flexion_sign = r.flexion_sign;
  out.imu_tibia_sign_ambiguous = r.sign_ambiguous;
  out.imu_windows_used = r.hinge_norm().femur.windows_used;
  if (!r.hinge_norm().femur.found || !r.hinge_norm().tibia.found) {
    out.imu_note = "no IMU-only flexion: no consensus axis (no identifiable window)";
    return out;
  }
  if (r.flexion_deg.size() == out.imu_flexion_deg.size()) out.imu_flexion_deg = r.flexion_deg;

  out.as_produced = compare_angles(out.imu_flexion_deg, out.optical.flexion_deg);
  out.sign_agrees = out.as_produced.correlation > 0.0;
  out.sign_corrected_sign = out.as_produced.correlation < 0.0 ? -1 : 1;
  if (out.sign_corrected_sign > 0) {
    out.sign_corrected = out.as_produced;
  } else {
    std::vector<double> flipped(out.imu_flexion_deg.size());
    for (std::size_t k = 0; k < flipped.size(); ++k) flipped[k] = -out.imu_flexion_deg[k];
    out.sign_corrected = compare_angles(flipped, out.optical.flexion_deg);
  }
  return out;
}

}  // namespace imualign
