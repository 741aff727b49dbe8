// The gyroscope-accelerometer hinge angle (Seel et al. 2014) on the phantom's pure hinge with the paper's sensor
// noise and biases, with the true axes and joint positions: against the true knee flexion on vertical-plane trials,
// the same sign as orientation/hinge_angle.h, the gyroscope integral's drift with an injected bias that the
// accelerometer removes, and the horizontal-plane trials where only the joint centre's own acceleration is left.
#include "imualign/orientation/hinge_angle_fusion.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "imualign/geometry/rotation.h"
#include "imualign/orientation/hinge_angle.h"
#include "imualign/simulation/phantom.h"
#include "orientation/orientation_fixture.h"

namespace imualign {
namespace {

constexpr double kRateHz = 100.0;
constexpr std::uint64_t kSeed = 4;
/// The target for the flexion angle against truth over a 30 s trial, after removing a constant.
constexpr double kFlexionRmseDeg = 2.0;
/// The injected gyroscope bias along the femur's hinge axis (the drift demonstration): 0.5 deg/s, the paper
/// preset's largest per-axis bias; the flexion rate takes it whole, 30 deg/min of drift.
constexpr double kInjectedBiasRadS = 0.5 * M_PI / 180.0;
/// The injection changes the gyroscope integral's drift by exactly 30 deg/min in size (the integral is linear in the
/// rate; its sign against the truth depends on the angle's sign, taken from the data;
/// the trial's own biases, up to 0.5 deg/s per axis on each IMU, come on top and are there without it); the bound
/// is the slope fit's rounding.
constexpr double kInjectedDriftDegPerMin = 30.0;
constexpr double kDriftChangeTolDegPerMin = 0.01;
/// The fused angle's drift with the injection: its time constant of ~1 s turns a bias into a lag of bias x 1 s, not a
/// slope; measured below 0.7 deg/min on T01, T03, bound with margin.
constexpr double kFusedDriftMaxDegPerMin = 1.5;
/// The fused angle against hinge_flexion_angle of the true relative orientation, both zero at the first sample: same
/// sign and the same angle up to the filter's error; the bound only has to tell a flipped sign (range > 40 deg).
constexpr double kSameConventionDeg = 5.0;

/// One trial of the pure-hinge phantom with the paper preset's noise and biases, its true hinge axes and joint centre
/// in both sensor frames (tests/models/hinge_accelerometer_test.cpp), and its true flexion.
struct HingeFusionTrial {
  PhantomConfig config = [] {
    PhantomConfig c = phantom_preset("hinge");
    c.noise = PhantomNoise{};
    return c;
  }();
  PhantomStudy study;
  PhantomSpecimenModel specimen = phantom_specimen(config, kSeed);
  const Trial* trial = nullptr;
  Eigen::Vector3d axis_femur, axis_tibia, joint_femur, joint_tibia;
  std::vector<double> truth_deg;  ///< knee flexion per sample
  RotationSeries femur_from_tibia;  ///< true, per sample

  explicit HingeFusionTrial(int index)
      : study(simulate_phantom(config, kSeed,
                               [&](const TrialInfo& t) {
                                 return t.id == phantom_trial_design(config)[static_cast<std::size_t>(index)].id;
                               })),
        trial(&study.study.trials.front()) {
    const PhantomTrialMotion motion = phantom_trial_motion(config, specimen, kSeed, index);
    const PhantomTruth& truth = study.truth;
    const PhantomState s0 = motion.evaluate(0.0);
    axis_femur = truth.femur.axis_in_sensor;
    axis_tibia = s0.tibia_sensor.lab_from_body.transpose() * s0.femur_sensor.lab_from_body * axis_femur;
    const Eigen::Vector3d centre_in_ct = truth.femur.anat_from_ct_noise_free.inverse().translation();
    joint_femur = truth.femur.ct_from_sensor.conjugate() * (centre_in_ct - truth.femur.sensor_position_in_ct);
    joint_tibia = truth.tibia.ct_from_sensor.conjugate() * (centre_in_ct - truth.tibia.sensor_position_in_ct);
    const Eigen::Index n = trial->imu_femur.gyr_rad_s.rows();
    for (Eigen::Index k = 0; k < n; ++k) {
      const PhantomState s = motion.evaluate(static_cast<double>(k) / kRateHz);
      truth_deg.push_back(deg_from_rad(s.knee.flexion.v));
      femur_from_tibia.emplace_back(s.femur_sensor.lab_from_body.transpose() * s.tibia_sensor.lab_from_body);
    }
  }

  HingeAngleFusionResult fuse(const Series3& femur_gyr, const HingeAngleFusionOptions& options = {}) const {
    return hinge_flexion_angle_fusion(femur_gyr, trial->imu_tibia.gyr_rad_s, trial->imu_femur.acc_m_s2,
                                      trial->imu_tibia.acc_m_s2, kRateHz, axis_femur, axis_tibia, joint_femur,
                                      joint_tibia, options);
  }
  HingeAngleFusionResult fuse() const { return fuse(trial->imu_femur.gyr_rad_s); }
};

struct Agreement {
  double rmse_deg = 0.0;  ///< after removing a constant and taking the sign that matches
  double sign = 1.0;
  double drift_deg_per_min = 0.0;  ///< slope of the error
  double range_deg = 0.0;          ///< of the truth
};

Agreement against_truth(const std::vector<double>& est_rad, const std::vector<double>& truth_deg) {
  std::vector<double> est, truth, t;
  for (std::size_t k = 0; k < est_rad.size(); ++k) {
    if (!std::isfinite(est_rad[k])) continue;
    est.push_back(deg_from_rad(est_rad[k]));
    truth.push_back(truth_deg[k]);
    t.push_back(static_cast<double>(k) / kRateHz);
  }
  Agreement a;
  double dot = 0.0;
  for (std::size_t i = 0; i < est.size(); ++i) dot += (est[i] - est[0]) * (truth[i] - truth[0]);
  a.sign = dot >= 0.0 ? 1.0 : -1.0;
  double offset = 0.0;
  for (std::size_t i = 0; i < est.size(); ++i) offset += a.sign * est[i] - truth[i];
  offset /= static_cast<double>(est.size());
  double sum2 = 0.0, lo = 1e9, hi = -1e9;
  std::vector<double> err;
  for (std::size_t i = 0; i < est.size(); ++i) {
    const double e = a.sign * est[i] - offset - truth[i];
    err.push_back(e);
    sum2 += e * e;
    lo = std::min(lo, truth[i]);
    hi = std::max(hi, truth[i]);
  }
  a.rmse_deg = std::sqrt(sum2 / static_cast<double>(est.size()));
  a.drift_deg_per_min = testing::slope_per_minute(t, err);
  a.range_deg = hi - lo;
  return a;
}

TEST(HingeAngleFusion, VerticalPlaneTrialsFollowTheTrueFlexion) {
  for (int index : {0, 1, 2, 3, 4, 5}) {  // T01-T06: the vertical plane, every excitation and range
    const HingeFusionTrial f(index);
    const HingeAngleFusionResult r = f.fuse();
    const Agreement a = against_truth(r.flexion_rad, f.truth_deg);
    const Agreement g = against_truth(r.flexion_gyro_rad, f.truth_deg);
    EXPECT_LT(a.rmse_deg, kFlexionRmseDeg) << f.trial->info.id;
    EXPECT_GT(a.range_deg, 40.0) << f.trial->info.id;  // the trial really bends the knee
    EXPECT_GT(r.acc_samples_used, r.samples / 2) << f.trial->info.id;  // the axis is horizontal: gravity is there
    EXPECT_DOUBLE_EQ(r.flexion_rad[0], 0.0);
    RecordProperty("fused_rmse_deg_" + f.trial->info.id, std::to_string(a.rmse_deg));
    RecordProperty("gyro_rmse_deg_" + f.trial->info.id, std::to_string(g.rmse_deg));
    std::printf("%s vertical: fused RMSE %.3f deg (drift %.2f deg/min), gyro-only %.3f deg (drift %.2f deg/min), acc "
                "used %d/%d\n",
                f.trial->info.id.c_str(), a.rmse_deg, a.drift_deg_per_min, g.rmse_deg, g.drift_deg_per_min,
                r.acc_samples_used, r.samples);
  }
}

TEST(HingeAngleFusion, SignFollowsTheOrientationBasedAngle) {
  const HingeFusionTrial f(0);
  const HingeAngleFusionResult r = f.fuse();
  HingeAngleOptions options;
  options.reference_sample = 0;
  const HingeAngleResult ref = hinge_flexion_angle(f.femur_from_tibia, ValidMask(f.femur_from_tibia.size(), 1),
                                                   f.axis_femur, f.axis_tibia, options);
  double worst = 0.0;
  for (std::size_t k = 0; k < ref.flexion_rad.size(); ++k)
    worst = std::max(worst, std::abs(deg_from_rad(r.flexion_rad[k] - ref.flexion_rad[k])));
  EXPECT_LT(worst, kSameConventionDeg);
  HingeAngleFusionOptions flipped;
  flipped.bend_sign = -1;
  const HingeAngleFusionResult m = f.fuse(f.trial->imu_femur.gyr_rad_s, flipped);
  EXPECT_DOUBLE_EQ(m.flexion_rad[1000], -r.flexion_rad[1000]);
}

TEST(HingeAngleFusion, AccelerometerRemovesTheDriftOfAGyroscopeBias) {
  for (int index : {0, 2}) {
    const HingeFusionTrial f(index);
    const Series3 biased = f.trial->imu_femur.gyr_rad_s.rowwise() + kInjectedBiasRadS * f.axis_femur.transpose();
    const HingeAngleFusionResult r = f.fuse(biased);
    const Agreement a = against_truth(r.flexion_rad, f.truth_deg);
    const Agreement g = against_truth(r.flexion_gyro_rad, f.truth_deg);
    const Agreement g0 = against_truth(f.fuse().flexion_gyro_rad, f.truth_deg);
    EXPECT_NEAR(std::abs(g.drift_deg_per_min - g0.drift_deg_per_min), kInjectedDriftDegPerMin, kDriftChangeTolDegPerMin)
        << f.trial->info.id;
    EXPECT_LT(std::abs(a.drift_deg_per_min), kFusedDriftMaxDegPerMin) << f.trial->info.id;
    EXPECT_LT(a.rmse_deg, kFlexionRmseDeg) << f.trial->info.id;
    RecordProperty("biased_gyro_drift_deg_per_min_" + f.trial->info.id, std::to_string(g.drift_deg_per_min));
    RecordProperty("biased_fused_drift_deg_per_min_" + f.trial->info.id, std::to_string(a.drift_deg_per_min));
    std::printf("%s +0.5 deg/s on j_F: gyro-only drift %.2f deg/min (%.2f without) RMSE %.2f deg; fused drift %.3f "
                "deg/min RMSE %.3f deg\n",
                f.trial->info.id.c_str(), g.drift_deg_per_min, g0.drift_deg_per_min, g.rmse_deg, a.drift_deg_per_min,
                a.rmse_deg);
  }
}

// Measured, not bounded to the vertical target: with a vertical axis gravity has no projection on the plane of the
// hinge, and the accelerometer angle rests on the joint centre's own acceleration. The numbers go to docs.
TEST(HingeAngleFusion, HorizontalPlaneTrialsAreMeasured) {
  for (int index : {6, 7, 8, 9, 10, 11}) {  // T07-T12
    const HingeFusionTrial f(index);
    const HingeAngleFusionResult r = f.fuse();
    const Agreement a = against_truth(r.flexion_rad, f.truth_deg);
    const Agreement g = against_truth(r.flexion_gyro_rad, f.truth_deg);
    EXPECT_TRUE(std::isfinite(a.rmse_deg)) << f.trial->info.id;
    RecordProperty("horizontal_fused_rmse_deg_" + f.trial->info.id, std::to_string(a.rmse_deg));
    std::printf("%s horizontal: fused RMSE %.3f deg (drift %.2f deg/min), gyro-only %.3f deg (drift %.2f deg/min), "
                "acc used %d/%d\n",
                f.trial->info.id.c_str(), a.rmse_deg, a.drift_deg_per_min, g.rmse_deg, g.drift_deg_per_min,
                r.acc_samples_used, r.samples);
  }
}

TEST(HingeAngleFusion, BadInputsAreRefused) {
  const Series3 w = Series3::Zero(10, 3);
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX(), o = Eigen::Vector3d::Zero();
  EXPECT_THROW(hinge_flexion_angle_fusion(w, w.topRows(9), w, w, kRateHz, x, x, o, o), std::invalid_argument);
  EXPECT_THROW(hinge_flexion_angle_fusion(w.topRows(2), w.topRows(2), w.topRows(2), w.topRows(2), kRateHz, x, x, o, o),
               std::invalid_argument);
  EXPECT_THROW(hinge_flexion_angle_fusion(w, w, w, w, 0.0, x, x, o, o), std::invalid_argument);
  EXPECT_THROW(hinge_flexion_angle_fusion(w, w, w, w, kRateHz, Eigen::Vector3d::Zero(), x, o, o), std::invalid_argument);
  EXPECT_THROW(hinge_flexion_angle_fusion(w, w, w, w, kRateHz, x, x, Eigen::Vector3d::Constant(NAN), o),
               std::invalid_argument);
  HingeAngleFusionOptions options;
  options.acc_weight = 1.0;
  EXPECT_THROW(hinge_flexion_angle_fusion(w, w, w, w, kRateHz, x, x, o, o, options), std::invalid_argument);
  options = {};
  options.min_projected_acc_m_s2 = 0.0;
  EXPECT_THROW(hinge_flexion_angle_fusion(w, w, w, w, kRateHz, x, x, o, o, options), std::invalid_argument);
  options = {};
  options.bend_sign = 0;
  EXPECT_THROW(hinge_flexion_angle_fusion(w, w, w, w, kRateHz, x, x, o, o, options), std::invalid_argument);
}

// A reading no sensor records (+-Inf, which was skipped as a gap; 1e150, which was integrated into every later
// angle) is refused naming its series and sample, and an axis whose squared norm overflows (normalised to zero: a
// flexion of 0 throughout) by name. A NaN sample stays a gap.
TEST(HingeAngleFusion, ReadingsBeyondThePhysicalRangeAndUnnormalisableAxesAreRefused) {
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX(), o = Eigen::Vector3d::Zero();
  const char* names[] = {"omega_femur_in_sensor", "omega_tibia_in_sensor", "acc_femur_in_sensor",
                         "acc_tibia_in_sensor"};
  for (int which = 0; which < 4; ++which)
    for (const double bad : {std::numeric_limits<double>::infinity(), 1e150}) {
      SCOPED_TRACE(::testing::Message() << names[which] << " " << bad);
      Series3 s[4] = {Series3::Zero(10, 3), Series3::Zero(10, 3), Series3::Zero(10, 3), Series3::Zero(10, 3)};
      s[which](5, 2) = bad;
      try {
        (void)hinge_flexion_angle_fusion(s[0], s[1], s[2], s[3], kRateHz, x, x, o, o);
        ADD_FAILURE() << "no exception";
      } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find(std::string(names[which]) + " sample 5 (0-based)"), std::string::npos)
            << e.what();
      }
      s[which](5, 2) = std::nan("");
      EXPECT_NO_THROW(hinge_flexion_angle_fusion(s[0], s[1], s[2], s[3], kRateHz, x, x, o, o));
    }
  const Series3 w = Series3::Zero(10, 3);
  EXPECT_THROW(hinge_flexion_angle_fusion(w, w, w, w, kRateHz, Eigen::Vector3d::Constant(1e200), x, o, o),
               std::invalid_argument);
  EXPECT_THROW(hinge_flexion_angle_fusion(w, w, w, w, kRateHz, x, Eigen::Vector3d::Constant(1e-200), o, o),
               std::invalid_argument);
}

}  // namespace
}  // namespace imualign
