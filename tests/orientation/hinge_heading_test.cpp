// The heading offset of two 6D orientations from the hinge constraint: on the phantom's pure hinge, with a
// gyroscope bias on each IMU that makes the two basic-VQF headings drift apart, the relative orientation
// femur_from_tibia is recovered without drift, while the uncorrected one drifts by degrees per minute.
#include "imualign/orientation/hinge_heading.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "imualign/geometry/rotation.h"
#include "imualign/orientation/vqf_basic.h"
#include "imualign/simulation/phantom.h"
#include "orientation/orientation_fixture.h"

namespace imualign {
namespace {

constexpr double kRateHz = 100.0;
/// Bias of each gyroscope, rad/s: 0.3 deg/s on every axis, opposite on the two IMUs, so the vertical components
/// (which turn the headings) differ by up to ~1 deg/s between them.
constexpr double kBiasRadS = 0.3 * M_PI / 180.0;
/// What the corrected relative orientation may still drift by: the target for the relative heading.
constexpr double kCorrectedDriftDegPerMin = 1.0;
/// The corrected error also holds the two sensors' inclination lag (bias x tau_acc, ~1.5 deg each) and the delay
/// of a 10 s window on a drifting heading; measured 1.0-1.5 deg RMS on the trials below (drift within 0.1 deg/min).
constexpr double kCorrectedRmsDeg = 3.0;
/// Uncorrected, the headings part at the difference of the vertical biases, which depends on how the sensors are
/// held: measured 4.4-17 deg/min on these trials. The test needs the uncorrected error to drift clearly.
constexpr double kUncorrectedDriftDegPerMin = 3.0;

TEST(HingeHeading, RemovesTheDriftOfTwoBiasedHeadingsOnAPureHinge) {
  for (int index : {0, 1, 13}) {  // vertical slow and fast, mixed plane: the flexion axis mostly horizontal
    const testing::BiasedHingeTrial fixture(index, kBiasRadS);
    const Trial& trial = *fixture.trial;
    const Eigen::Index n = trial.imu_femur.gyr_rad_s.rows();
    std::vector<Eigen::Matrix3d> femur(static_cast<std::size_t>(n)), tibia(static_cast<std::size_t>(n));
    for (Eigen::Index k = 0; k < n; ++k) {
      const PhantomState s = fixture.motion.evaluate(static_cast<double>(k) / kRateHz);
      femur[static_cast<std::size_t>(k)] = s.femur_sensor.lab_from_body;
      tibia[static_cast<std::size_t>(k)] = s.tibia_sensor.lab_from_body;
    }
    // The hinge axis is constant in both sensors on a pure hinge: checked at the end of the trial.
    const Eigen::Vector3d& j_f = fixture.axis_in_femur_sensor;
    const Eigen::Vector3d& j_t = fixture.axis_in_tibia_sensor;
    ASSERT_LT((tibia.back().transpose() * femur.back() * j_f - j_t).norm(), 1e-9);
    const VqfBasicResult& qf = fixture.femur;
    const VqfBasicResult& qt = fixture.tibia;
    const HingeHeadingResult h =
        estimate_hinge_heading(qf.earth_from_sensor, qf.valid, qt.earth_from_sensor, qt.valid, j_f, j_t, kRateHz);

    std::vector<double> t, corrected, uncorrected;
    double sum2 = 0.0;
    const auto start = static_cast<Eigen::Index>(6.0 * kRateHz);  // after 2 tau_acc
    for (Eigen::Index k = start; k < n; ++k) {
      const auto i = static_cast<std::size_t>(k);
      ASSERT_TRUE(h.valid[i]) << trial.info.id << " sample " << k;
      const Eigen::Quaterniond truth(femur[i].transpose() * tibia[i]);
      const double e = deg_from_rad(h.femur_from_tibia[i].angularDistance(truth));
      const Eigen::Quaterniond raw = qf.earth_from_sensor[i].conjugate() * qt.earth_from_sensor[i];
      t.push_back(static_cast<double>(k) / kRateHz);
      corrected.push_back(e);
      uncorrected.push_back(deg_from_rad(raw.angularDistance(truth)));
      sum2 += e * e;
    }
    const double rms = std::sqrt(sum2 / static_cast<double>(corrected.size()));
    EXPECT_LT(std::abs(testing::slope_per_minute(t, corrected)), kCorrectedDriftDegPerMin) << trial.info.id;
    EXPECT_LT(rms, kCorrectedRmsDeg) << trial.info.id;
    EXPECT_GT(std::abs(testing::slope_per_minute(t, uncorrected)), kUncorrectedDriftDegPerMin) << trial.info.id;
    RecordProperty("corrected_rms_deg_" + trial.info.id, std::to_string(rms));
    RecordProperty("corrected_drift_deg_per_min_" + trial.info.id, std::to_string(testing::slope_per_minute(t, corrected)));
    RecordProperty("uncorrected_drift_deg_per_min_" + trial.info.id,
                   std::to_string(testing::slope_per_minute(t, uncorrected)));
  }
}

TEST(HingeHeading, AVerticalAxisCarriesNoHeadingAndBadInputsAreRefused) {
  // Both sensors turning about the vertical, which is the hinge axis: delta is unobservable everywhere.
  const std::size_t n = 500;
  RotationSeries q(n);
  for (std::size_t k = 0; k < n; ++k) q[k] = Eigen::Quaterniond(Eigen::AngleAxisd(0.01 * k, Eigen::Vector3d::UnitZ()));
  const ValidMask valid(n, 1);
  const HingeHeadingResult h =
      estimate_hinge_heading(q, valid, q, valid, Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitZ(), kRateHz);
  EXPECT_EQ(h.samples_used, 0);
  for (std::size_t k = 0; k < n; ++k) EXPECT_FALSE(h.valid[k]);
  // A horizontal axis on identical orientations: delta is zero and the relative orientation the identity.
  const HingeHeadingResult same =
      estimate_hinge_heading(q, valid, q, valid, Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitX(), kRateHz);
  for (std::size_t k = 0; k < n; k += 50) {
    ASSERT_TRUE(same.valid[k]);
    EXPECT_NEAR(same.delta_rad[k], 0.0, 1e-12);
    EXPECT_NEAR(same.femur_from_tibia[k].angularDistance(Eigen::Quaterniond::Identity()), 0.0, 1e-9);
  }
  EXPECT_THROW(estimate_hinge_heading(q, valid, RotationSeries(n - 1), ValidMask(n - 1, 1), Eigen::Vector3d::UnitX(),
                                      Eigen::Vector3d::UnitX(), kRateHz),
               std::invalid_argument);
  EXPECT_THROW(estimate_hinge_heading(q, valid, q, valid, Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitX(), kRateHz),
               std::invalid_argument);
  // An orientation marked valid that is no rotation: NaN made every later prefix sum NaN (no sample valid after it,
  // nothing said); twice a unit quaternion weighted the sample four times. Refused by series and sample; an invalid
  // sample's orientation is not read.
  for (const double scale : {std::nan(""), 2.0}) {
    RotationSeries broken = q;
    broken[7].coeffs() *= scale;
    for (const bool femur : {true, false}) {
      try {
        (void)estimate_hinge_heading(femur ? broken : q, valid, femur ? q : broken, valid, Eigen::Vector3d::UnitX(),
                                     Eigen::Vector3d::UnitX(), kRateHz);
        ADD_FAILURE() << "no exception for scale " << scale;
      } catch (const std::invalid_argument& e) {
        EXPECT_THAT(e.what(), ::testing::HasSubstr(std::string(femur ? "earth_from_femur_sensor" : "earth_from_tibia_sensor") +
                                                   " sample 7 (0-based)"));
      }
    }
    ValidMask gap = valid;
    gap[7] = 0;
    EXPECT_NO_THROW(
        estimate_hinge_heading(broken, gap, q, valid, Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitX(), kRateHz));
  }
  // An axis whose squared norm overflows normalised to the zero vector: no sample had weight, silently.
  EXPECT_THROW(estimate_hinge_heading(q, valid, q, valid, Eigen::Vector3d::Constant(1e200), Eigen::Vector3d::UnitX(),
                                      kRateHz),
               std::invalid_argument);
  HingeHeadingOptions bad;
  bad.window_s = 0.0;
  EXPECT_THROW(
      estimate_hinge_heading(q, valid, q, valid, Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitX(), kRateHz, bad),
      std::invalid_argument);
}

}  // namespace
}  // namespace imualign
