// The input checks of io/study/plausibility.h that judge a whole recording: the accelerometer's median against
// gravity, and the gyroscope's turning against the accelerometer's tilt, on the sample study and on its recordings
// put in another unit.
#include "imualign/io/study/plausibility.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "imualign/io/study/study_reader.h"
#include "imualign/formats/registry.h"
#include "support/matchers.h"
#include "support/real_data.h"

namespace imualign {
namespace {

using ::testing::HasSubstr;

constexpr double kRadPerDeg = 0.017453292519943295;
// A rotation tilts the sensor by at most its own angle, so without noise the ratio is >= 1; the limb's own
// accelerations (|a| within 20 % of g still turns its direction by up to ~11 deg) lower it: measured 0.66-2.59
// over the sample study's 36 recordings, 1.60 and 1.75 over the two real walking exports below with enough
// quasi-static lags (the others have none: no ratio, nothing judged). The bound lies between them and the error
// threshold (1/3).
constexpr double kMinPlausibleGyroTiltRatio = 0.5;
// Gravity turned by the gyroscope, against the accelerometer (gyro_gravity_fit). The right unit: 0.19-1.03 over
// the sample study's recordings and 0.84 / 1.25 over the two real walking exports with enough lags (measured),
// below 1.3; a gyroscope 57.3 times too large: 2.4-8.2 on the sample study, above the error threshold (2).
constexpr double kMaxRightUnitMisfit = 1.3;
constexpr double kDegPerRad = 57.29577951308232;

TEST(Plausibility, SampleStudyGyroscopesTurnAsFarAsGravityTiltsAndPredictItsTurn) {
  const LoadedStudy loaded = read_study(testing::source_path("sample_trials/study.yaml"));
  double lo = 1e9, hi = 0.0, misfit_lo = 1e9, misfit_hi = 0.0;
  for (const Trial& trial : loaded.study.trials)
    for (const ImuRecording* imu : {&trial.imu_femur, &trial.imu_tibia}) {
      const GyroTiltRatio r = gyro_to_tilt_ratio(imu->gyr_rad_s, imu->acc_m_s2, loaded.study.sample_rate_hz);
      ASSERT_TRUE(std::isfinite(r.ratio)) << trial.info.id << ": " << r.lags << " lags";
      EXPECT_GE(r.ratio, kMinPlausibleGyroTiltRatio) << trial.info.id;
      lo = std::min(lo, r.ratio);
      hi = std::max(hi, r.ratio);
      EXPECT_EQ(gravity_problem(imu->acc_m_s2), "") << trial.info.id;
      const GyroGravityFit f = gyro_gravity_fit(imu->gyr_rad_s, imu->acc_m_s2, loaded.study.sample_rate_hz);
      ASSERT_TRUE(std::isfinite(f.misfit)) << trial.info.id << ": " << f.lags << " lags";
      EXPECT_LE(f.misfit, kMaxRightUnitMisfit) << trial.info.id;
      EXPECT_FALSE(std::isfinite(f.best_scale)) << trial.info.id << ": scanned although the unit fits";
      EXPECT_EQ(gyro_gravity_problem(r, f), "") << trial.info.id;
      // The declared sign turns gravity the right way: on this study reversing it never fits better (measured
      // 1.00-9.8 times worse), and the sign check leaves these recordings alone.
      EXPECT_GE(f.misfit_reversed, f.misfit) << trial.info.id;
      misfit_lo = std::min(misfit_lo, f.misfit);
      misfit_hi = std::max(misfit_hi, f.misfit);
    }
  std::printf("sample study: gyroscope / tilt ratio %.3f-%.3f, gyroscope-gravity misfit %.3f-%.3f\n", lo, hi,
              misfit_lo, misfit_hi);
}

TEST(Plausibility, AGyroscopeOfTheOppositeSignIsTold) {
  // Every recording of the sample study with x, y and z negated. The misfit alone stays at or below the unit
  // check's bound in most of them (about twice the tilt); the reversed sign then fits as the right one did.
  // Those whose right-sign recording tilts too little to tell the sign (horizontal-plane trials, where reversing
  // fits at most 1.5 times worse) pass; the others, with the declared sign fitting by more than that margin, are
  // told, and none is told as a unit mistake.
  const LoadedStudy loaded = read_study(testing::source_path("sample_trials/study.yaml"));
  int told = 0, expected = 0;
  for (const Trial& trial : loaded.study.trials)
    for (const ImuRecording* imu : {&trial.imu_femur, &trial.imu_tibia}) {
      const GyroGravityFit right = gyro_gravity_fit(imu->gyr_rad_s, imu->acc_m_s2, loaded.study.sample_rate_hz);
      const Series3 negated = -imu->gyr_rad_s;
      const GyroGravityFit f = gyro_gravity_fit(negated, imu->acc_m_s2, loaded.study.sample_rate_hz);
      // Reversing a reversed gyroscope is the recording itself: the same rotations, summed in the same order.
      EXPECT_DOUBLE_EQ(f.misfit_reversed, right.misfit) << trial.info.id;
      const std::string problem = gyro_gravity_problem(negated, imu->acc_m_s2, loaded.study.sample_rate_hz);
      const bool should = right.misfit_reversed > kMinReversedSignGain * right.misfit;
      expected += should;
      if (should) {
        EXPECT_THAT(problem, HasSubstr("the gyroscope turns the wrong way")) << trial.info.id;
        EXPECT_THAT(problem, ::testing::Not(HasSubstr("57.3 times too large"))) << trial.info.id;
        ++told;
      }
    }
  // 24 of the 36 recordings (measured); at least half must be told for the check to be worth its cost.
  EXPECT_EQ(told, expected);
  EXPECT_GE(told, 18);
  std::printf("sample study, gyroscope negated: %d of 36 recordings told\n", told);
}

TEST(Plausibility, RealWalkingExportsPassBothChecks) {
  for (const char* file : {"xsens/opensim-opensense-walk/MT_012005D6_009-001_00B4227C.txt",
                           "xsens/opensim-opensense-walk/MT_012005D6_009-001_00B4227D.txt",
                           "xsens/gaittoolbox-neura-sparse/S02-Trial-Walk-1-000_00B40C35.txt",
                           "xsens/gaittoolbox-neura-sparse/S02-Trial-Walk-1-000_00B40C3C.txt",
                           "apdm/opensim-tests/apdm_format7.csv"}) {
    const auto path = testing::real_data_file(file);
    if (!path) GTEST_SKIP() << "real-data file not present: " << file;
    RecordingRequest request{*path, file, "", "", 0.0};
    if (std::string(file).find("apdm") != std::string::npos) request.sensor = "Right Ankle";
    const ImuTable t = read_imu_recording(request);
    EXPECT_EQ(gravity_problem(t.acc_m_s2), "") << file;
    EXPECT_EQ(gyro_gravity_problem(t.gyr_rad_s, t.acc_m_s2, t.rate_hz), "") << file;
    const GyroTiltRatio r = gyro_to_tilt_ratio(t.gyr_rad_s, t.acc_m_s2, t.rate_hz);
    if (std::isfinite(r.ratio)) {
      EXPECT_GE(r.ratio, kMinPlausibleGyroTiltRatio) << file;
    }
    std::printf("%s: gyroscope / tilt ratio %.3f over %ld lags\n", file, r.ratio, r.lags);
    const GyroGravityFit f = gyro_gravity_fit(t.gyr_rad_s, t.acc_m_s2, t.rate_hz);
    if (std::isfinite(f.misfit)) {
      EXPECT_LE(f.misfit, kMaxRightUnitMisfit) << file;
      EXPECT_GE(f.misfit_reversed, f.misfit) << file;  // measured 1.07 and 2.08 times as large
      // The same recording 57.3 times too large (deg/s declared rad/s) is refused.
      EXPECT_THAT(gyro_gravity_problem(t.gyr_rad_s * kDegPerRad, t.acc_m_s2, t.rate_hz),
                  HasSubstr("57.3 times too large"))
          << file;
    }
    std::printf("%s: gyroscope-gravity misfit %.3f over %ld lags\n", file, f.misfit, f.lags);
  }
}

TEST(Plausibility, AGyroscopeInASmallerUnitIsTold) {
  const LoadedStudy loaded = read_study(testing::source_path("sample_trials/study.yaml"));
  const Trial& trial = loaded.study.trials.front();
  const Series3 deg_read_as_rad = trial.imu_femur.gyr_rad_s * kRadPerDeg;  // rad/s data declared deg/s
  const std::string problem = gyro_gravity_problem(deg_read_as_rad, trial.imu_femur.acc_m_s2, 100.0);
  EXPECT_THAT(problem, HasSubstr("the gyroscope turns 0.0"));
  EXPECT_THAT(problem, HasSubstr("check the gyroscope's unit"));
}

TEST(Plausibility, ARotationAboutGravityAloneIsNotJudged) {
  // 10 s turning at 1 rad/s about the vertical with gravity constant in the sensor: nothing tilts, no ratio.
  Series3 gyr = Series3::Zero(1000, 3), acc = Series3::Zero(1000, 3);
  gyr.col(2).setConstant(1.0);
  acc.col(2).setConstant(9.80665);
  EXPECT_FALSE(std::isfinite(gyro_to_tilt_ratio(gyr, acc, 100.0).ratio));
  EXPECT_EQ(gyro_gravity_problem(gyr, acc, 100.0), "");
}

TEST(Plausibility, AGyroscopeInALargerUnitIsTold) {
  // deg/s data declared rad/s, every recording of the sample study (slow and fast trials alike).
  const LoadedStudy loaded = read_study(testing::source_path("sample_trials/study.yaml"));
  double lo = 1e9;
  for (const Trial& trial : loaded.study.trials)
    for (const ImuRecording* imu : {&trial.imu_femur, &trial.imu_tibia}) {
      const Series3 rad_read_as_deg = imu->gyr_rad_s * kDegPerRad;
      const GyroGravityFit f = gyro_gravity_fit(rad_read_as_deg, imu->acc_m_s2, loaded.study.sample_rate_hz);
      EXPECT_GT(f.misfit, kMaxGyroGravityMisfit) << trial.info.id;
      // The best scale is 1/57.3 where the accelerometer's tilt is mostly rotation, else near 0 (not turning at
      // all fits as well): below 1 either way.
      EXPECT_LT(f.best_scale, 1.0 / 3.0) << trial.info.id;
      EXPECT_LT(f.best_misfit, f.misfit) << trial.info.id;
      lo = std::min(lo, f.misfit);
      const std::string problem = gyro_gravity_problem(rad_read_as_deg, imu->acc_m_s2, 100.0);
      EXPECT_THAT(problem, HasSubstr("deg/s read as rad/s is 57.3 times too large")) << trial.info.id;
    }
  std::printf("sample study, gyroscope x 57.3: misfit from %.3f\n", lo);
}

// A sensor turning at a constant rate about a horizontal axis, its accelerometer exactly gravity: the gyroscope
// predicts the accelerometer to rounding, and ten times the gyroscope fits best at a tenth.
TEST(Plausibility, GyroscopeGravityMisfitIsExactOnAnExactRecording) {
  constexpr double kRate = 100.0;
  constexpr int kSamples = 2000;
  const Eigen::Vector3d omega(0.6, 0.0, 0.2);  // rad/s, sensor frame
  Series3 gyr(kSamples, 3), acc(kSamples, 3);
  Eigen::Quaterniond world_from_sensor = Eigen::Quaterniond::Identity();
  const Eigen::Quaterniond step(Eigen::AngleAxisd(omega.norm() / kRate, omega.normalized()));
  for (int i = 0; i < kSamples; ++i) {
    gyr.row(i) = omega.transpose();
    // The accelerometer at rest reads +g along the world's up, in sensor axes.
    acc.row(i) = (world_from_sensor.conjugate() * Eigen::Vector3d(0.0, 0.0, 9.80665)).transpose();
    world_from_sensor = world_from_sensor * step;
  }
  // Rounding of 50 rotations per lag, and the unit normalisation of the accelerometer rows.
  constexpr double kExactMisfit = 1e-9;
  // The grid's scale 10^(-40/40) is std::pow's rounding of 0.1.
  constexpr double kGridPointTol = 1e-12;
  // A reversed gyroscope turns gravity by -theta where it turned by theta: a miss of twice the tilt for an axis
  // normal to gravity; measured 1.997 here, where the axis is 18 deg off that normal.
  constexpr double kReversedMisfitTol = 0.05;
  const GyroGravityFit f = gyro_gravity_fit(gyr, acc, kRate);
  ASSERT_GE(f.lags, 10);
  EXPECT_LT(f.misfit, kExactMisfit);
  EXPECT_EQ(gyro_gravity_problem(gyr, acc, kRate), "");
  const GyroGravityFit ten = gyro_gravity_fit(gyr * 10.0, acc, kRate);
  EXPECT_GT(ten.misfit, kMaxGyroGravityMisfit);
  EXPECT_NEAR(ten.best_scale, 0.1, kGridPointTol);
  EXPECT_LT(ten.best_misfit, kExactMisfit);
  const GyroGravityFit reversed = gyro_gravity_fit(-gyr, acc, kRate);
  EXPECT_NEAR(reversed.misfit, 2.0, kReversedMisfitTol);
  EXPECT_LT(reversed.misfit_reversed, kExactMisfit);
  EXPECT_THAT(gyro_gravity_problem(-gyr, acc, kRate), HasSubstr("the gyroscope turns the wrong way"));
  std::printf("reversed gyroscope: misfit %.4f\n", reversed.misfit);
}

TEST(Plausibility, AccelerometerMedianAgainstGravity) {
  Series3 acc = Series3::Zero(100, 3);
  EXPECT_EQ(gravity_problem(acc), "");  // not recorded
  acc.col(0).setConstant(1.0);          // g read as m/s^2
  EXPECT_THAT(gravity_problem(acc), HasSubstr("the median |acceleration| over the recording is 1 m/s^2"));
  acc.col(0).setConstant(96.2);  // m/s^2 read as g
  EXPECT_THAT(gravity_problem(acc), HasSubstr("is 96.2 m/s^2"));
  acc.col(0).setConstant(0.4);  // a free acceleration (gravity removed) in the accelerometer's columns
  EXPECT_THAT(gravity_problem(acc), HasSubstr("not a free acceleration with gravity removed"));
  acc.col(0).setConstant(9.7);
  EXPECT_EQ(gravity_problem(acc), "");
}

}  // namespace
}  // namespace imualign

