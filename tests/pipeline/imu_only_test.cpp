// The IMU-only path on the phantom: axes against the truth's mechanical axes in the sensor frames, flexion against
// the true knee flexion, and windows without motion carrying no axis.
#include "imualign/pipeline/imu_only.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "imualign/geometry/rotation.h"
#include "imualign/simulation/phantom.h"

namespace imualign {
namespace {

constexpr double kRateHz = 100.0;
/// Eq. (2) on the noise-free pure hinge finds the axis to rounding per window; the consensus of 6 windows too.
constexpr double kHingeAxisDeg = 0.01;
/// The target for the IMU-only flexion angle (RMSE after removing a constant, 30 s trial).
constexpr double kFlexionRmseDeg = 2.0;

double line_angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const double d = deg_from_rad(std::atan2(a.cross(b).norm(), a.dot(b)));
  return std::min(d, 180.0 - d);
}

TEST(ImuOnly, PhantomHingeAxesAndFlexionFromTheImusAlone) {
  const PhantomConfig config = phantom_preset("hinge");
  constexpr std::uint64_t kSeed = 4;
  const PhantomStudy study = simulate_phantom(config, kSeed);
  const PhantomSpecimenModel specimen = phantom_specimen(config, kSeed);
  for (int index : {0, 13}) {
    const Trial& trial = study.study.trials[static_cast<std::size_t>(index)];
    const ImuOnlyResult r = estimate_imu_only(trial.imu_femur, trial.imu_tibia, kRateHz);
    ASSERT_TRUE(r.femur.found && r.tibia.found) << trial.info.id;
    EXPECT_EQ(r.windows.size(), 6u);  // 3000 samples in windows of 500
    const PhantomTrialMotion motion = phantom_trial_motion(config, specimen, kSeed, index);
    const PhantomState s0 = motion.evaluate(0.0);
    const Eigen::Vector3d j_f = study.truth.femur.axis_in_sensor;
    const Eigen::Vector3d j_t = s0.tibia_sensor.lab_from_body.transpose() * s0.femur_sensor.lab_from_body * j_f;
    EXPECT_LT(line_angle_deg(r.femur.axis, j_f), kHingeAxisDeg) << trial.info.id;
    EXPECT_LT(line_angle_deg(r.tibia.axis, j_t), kHingeAxisDeg) << trial.info.id;
    // The signs agree: j_T is the femur's axis seen from the tibia, not its negative; and clearly so.
    EXPECT_GT(r.femur.axis.dot(j_f) * r.tibia.axis.dot(j_t), 0.0) << trial.info.id;
    EXPECT_FALSE(r.sign_ambiguous) << r.sign_residual_rad_s[0] << " " << r.sign_residual_rad_s[1];
    RecordProperty("sign_residuals_" + trial.info.id,
                   std::to_string(r.sign_residual_rad_s[0]) + " " + std::to_string(r.sign_residual_rad_s[1]));

    // The in-vitro excitation swings evenly between extension and flexion, so the longer-tail sign rule has
    // nothing to go by: the sign is compared separately (real gait, tests/cli/estimate_test.cpp) and taken from
    // the truth here.
    double dot = 0.0;
    for (std::size_t k = 600; k < r.flexion_deg.size(); k += 10)
      if (std::isfinite(r.flexion_deg[k]))
        dot += (r.flexion_deg[k] - r.flexion_deg[600]) *
               (motion.evaluate(static_cast<double>(k) / kRateHz).knee.flexion.v -
                motion.evaluate(6.0).knee.flexion.v);
    const double sign = dot >= 0.0 ? 1.0 : -1.0;
    double offset = 0.0;
    int n = 0;
    std::vector<double> truth(r.flexion_deg.size());
    for (std::size_t k = 0; k < r.flexion_deg.size(); ++k) {
      truth[k] = deg_from_rad(motion.evaluate(static_cast<double>(k) / kRateHz).knee.flexion.v);
      if (k >= 600 && std::isfinite(r.flexion_deg[k])) offset += sign * r.flexion_deg[k] - truth[k], ++n;
    }
    ASSERT_GT(n, 2000) << trial.info.id;
    offset /= n;
    double sum2 = 0.0;
    for (std::size_t k = 600; k < r.flexion_deg.size(); ++k)
      if (std::isfinite(r.flexion_deg[k])) sum2 += std::pow(sign * r.flexion_deg[k] - offset - truth[k], 2);
    EXPECT_LT(std::sqrt(sum2 / n), kFlexionRmseDeg) << trial.info.id;
    RecordProperty("flexion_rmse_deg_" + trial.info.id, std::to_string(std::sqrt(sum2 / n)));
  }
}

TEST(ImuOnly, AWindowWithoutMotionHasNoAxis) {
  const PhantomStudy study = simulate_phantom(phantom_preset("hinge"), 4);
  ImuRecording femur = study.study.trials[0].imu_femur, tibia = study.study.trials[0].imu_tibia;
  // Hold both sensors still in the second window: gravity on the accelerometers, no rotation.
  for (Eigen::Index k = 500; k < 1000; ++k) {
    femur.gyr_rad_s.row(k).setZero();
    tibia.gyr_rad_s.row(k).setZero();
    femur.acc_m_s2.row(k) = femur.acc_m_s2.row(499);
    tibia.acc_m_s2.row(k) = tibia.acc_m_s2.row(499);
  }
  const ImuOnlyResult r = estimate_imu_only(femur, tibia, kRateHz);
  ASSERT_EQ(r.windows.size(), 6u);
  EXPECT_FALSE(r.windows[1].moving);
  EXPECT_FALSE(r.windows[1].axis_femur_in_sensor.allFinite());  // no placeholder axis
  EXPECT_EQ(r.windows_without_motion, 1);
  EXPECT_EQ(r.femur.windows_used, 5);
}

TEST(ImuOnly, BadInputsAreRefused) {
  const PhantomStudy study = simulate_phantom(phantom_preset("hinge"), 4);
  ImuRecording femur = study.study.trials[0].imu_femur;
  ImuRecording shorter = study.study.trials[0].imu_tibia;
  shorter.gyr_rad_s.conservativeResize(100, 3);
  EXPECT_THROW(estimate_imu_only(femur, shorter, kRateHz), std::invalid_argument);
  ImuOnlyOptions bad;
  bad.lowpass_hz = 60.0;  // above fs / 2
  EXPECT_THROW(estimate_imu_only(femur, femur, kRateHz, bad), std::invalid_argument);
}

}  // namespace
}  // namespace imualign
