// The hinge flexion angle from a relative orientation: exact on a synthetic hinge (through +-180 deg), and the
// IMU-only chain on the phantom's pure hinge (basic VQF on each IMU, the relative heading from the hinge
// constraint, then the angle) against the phantom's true knee flexion.
#include "imualign/orientation/hinge_angle.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "imualign/geometry/rotation.h"
#include "imualign/orientation/hinge_heading.h"
#include "imualign/orientation/vqf_basic.h"
#include "imualign/simulation/phantom.h"
#include "orientation/orientation_fixture.h"
#include "support/matchers.h"

namespace imualign {
namespace {

constexpr double kRateHz = 100.0;
constexpr double kExactRad = 1e-9;  // rounding of a few thousand rotations
/// The target for the IMU-only flexion angle against truth over a 30 s trial, after removing a constant.
constexpr double kFlexionRmseDeg = 2.0;
constexpr double kBiasRadS = 0.3 * M_PI / 180.0;  // as in hinge_heading_test: 0.3 deg/s per axis, opposite signs

TEST(HingeAngle, RecoversTheAngleOfASyntheticHingeExactlyThroughHalfATurn) {
  testing::SeededRng rng(5);
  const Eigen::Vector3d j_f = rng.unit_vector();
  const Eigen::Quaterniond r0 = rng.rotation();  // femur_from_tibia at zero flexion
  const Eigen::Vector3d j_t = r0.conjugate() * j_f;
  const std::size_t n = 400;
  RotationSeries q(n);
  std::vector<double> theta(n);
  for (std::size_t k = 0; k < n; ++k) {
    theta[k] = 2.5 * std::sin(0.02 * static_cast<double>(k));  // up to 143 deg each way: crosses +-180 deg from 0
    q[k] = Eigen::Quaterniond(Eigen::AngleAxisd(theta[k], j_f)) * r0;
  }
  HingeAngleOptions options;
  options.reference_sample = 0;
  const HingeAngleResult r = hinge_flexion_angle(q, ValidMask(n, 1), j_f, j_t, options);
  for (std::size_t k = 0; k < n; ++k) EXPECT_NEAR(r.flexion_rad[k], theta[k] - theta[0], kExactRad) << k;
  options.bend_sign = -1;
  const HingeAngleResult flipped = hinge_flexion_angle(q, ValidMask(n, 1), j_f, j_t, options);
  EXPECT_NEAR(flipped.flexion_rad[100], -(theta[100] - theta[0]), kExactRad);
}

TEST(HingeAngle, ImuOnlyFlexionOfThePhantomHingeAgainstTruth) {
  for (int index : {0, 1, 13}) {
    const testing::BiasedHingeTrial fixture(index, kBiasRadS);
    const Trial& trial = *fixture.trial;
    const PhantomTrialMotion& motion = fixture.motion;
    const Eigen::Index n = trial.imu_femur.gyr_rad_s.rows();
    const Eigen::Vector3d& j_f = fixture.axis_in_femur_sensor;
    const Eigen::Vector3d& j_t = fixture.axis_in_tibia_sensor;
    const VqfBasicResult& qf = fixture.femur;
    const VqfBasicResult& qt = fixture.tibia;
    const HingeHeadingResult h =
        estimate_hinge_heading(qf.earth_from_sensor, qf.valid, qt.earth_from_sensor, qt.valid, j_f, j_t, kRateHz);
    const HingeAngleResult angle = hinge_flexion_angle(h.femur_from_tibia, h.valid, j_f, j_t);

    // The angle's sign follows j_F; take the one that matches, then remove the constant offset.
    std::vector<double> est, truth;
    for (Eigen::Index k = static_cast<Eigen::Index>(6.0 * kRateHz); k < n; ++k) {
      if (!std::isfinite(angle.flexion_rad[static_cast<std::size_t>(k)])) continue;
      est.push_back(deg_from_rad(angle.flexion_rad[static_cast<std::size_t>(k)]));
      truth.push_back(deg_from_rad(motion.evaluate(static_cast<double>(k) / kRateHz).knee.flexion.v));
    }
    ASSERT_GT(est.size(), 2000u) << trial.info.id;
    double dot = 0.0;
    for (std::size_t i = 0; i < est.size(); ++i) dot += (est[i] - est[0]) * (truth[i] - truth[0]);
    const double sign = dot >= 0.0 ? 1.0 : -1.0;
    double offset = 0.0;
    for (std::size_t i = 0; i < est.size(); ++i) offset += sign * est[i] - truth[i];
    offset /= static_cast<double>(est.size());
    double sum2 = 0.0, range_lo = 1e9, range_hi = -1e9;
    for (std::size_t i = 0; i < est.size(); ++i) {
      const double e = sign * est[i] - offset - truth[i];
      sum2 += e * e;
      range_lo = std::min(range_lo, truth[i]);
      range_hi = std::max(range_hi, truth[i]);
    }
    const double rmse = std::sqrt(sum2 / static_cast<double>(est.size()));
    EXPECT_LT(rmse, kFlexionRmseDeg) << trial.info.id;
    EXPECT_GT(range_hi - range_lo, 40.0) << trial.info.id;  // the trial really bends the knee
    RecordProperty("flexion_rmse_deg_" + trial.info.id, std::to_string(rmse));
  }
}

TEST(HingeAngle, BadInputsAreRefused) {
  RotationSeries q(10, Eigen::Quaterniond::Identity());
  EXPECT_THROW(hinge_flexion_angle(q, ValidMask(9, 1), Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitX()),
               std::invalid_argument);
  EXPECT_THROW(hinge_flexion_angle(q, ValidMask(10, 0), Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitX()),
               std::invalid_argument);
  HingeAngleOptions options;
  options.reference_sample = 20;
  EXPECT_THROW(hinge_flexion_angle(q, ValidMask(10, 1), Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitX(), options),
               std::invalid_argument);
  options = {};
  options.bend_sign = 0;
  EXPECT_THROW(hinge_flexion_angle(q, ValidMask(10, 1), Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitX(), options),
               std::invalid_argument);
}

/// The message of the std::invalid_argument f throws; "" when it throws none.
template <class F>
std::string invalid_argument_of(F&& f) {
  return testing::thrown_message<std::invalid_argument>(std::forward<F>(f));
}

// An orientation marked valid that is no rotation (NaN, which made every later angle NaN through the unwrapping;
// twice a unit quaternion, which scaled r_T by four and could flip the unwrapping) is refused by sample. An
// axis whose squared norm overflows (1e200, normalised to zero: a flexion of 0 throughout) or underflows (1e-200,
// left unnormalised) is refused by name. An invalid sample's orientation is not read.
TEST(HingeAngle, NonUnitOrientationsAndUnnormalisableAxesAreRefused) {
  const std::size_t n = 10;
  for (const double scale : {std::nan(""), 2.0, 0.0}) {
    SCOPED_TRACE(scale);
    RotationSeries q(n, Eigen::Quaterniond::Identity());
    q[4].coeffs() *= scale;
    const std::string m = invalid_argument_of(
        [&] { (void)hinge_flexion_angle(q, ValidMask(n, 1), Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitX()); });
    EXPECT_NE(m.find("femur_from_tibia sample 4 (0-based)"), std::string::npos) << m;
    ValidMask gap(n, 1);
    gap[4] = 0;
    EXPECT_NO_THROW(hinge_flexion_angle(q, gap, Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitX()));
  }
  const RotationSeries q(n, Eigen::Quaterniond::Identity());
  for (const double size : {1e200, 1e-200}) {
    SCOPED_TRACE(size);
    const Eigen::Vector3d axis = size * Eigen::Vector3d::UnitX();
    EXPECT_NE(invalid_argument_of([&] { (void)hinge_flexion_angle(q, ValidMask(n, 1), axis, Eigen::Vector3d::UnitX()); })
                  .find("axis_in_femur_sensor"),
              std::string::npos);
    EXPECT_NE(invalid_argument_of([&] { (void)hinge_flexion_angle(q, ValidMask(n, 1), Eigen::Vector3d::UnitX(), axis); })
                  .find("axis_in_tibia_sensor"),
              std::string::npos);
  }
}

}  // namespace
}  // namespace imualign
