// The basic VQF 6D orientation filter against exact orientations: a tilted sensor at rest, a turn about the
// vertical, and the phantom's bone-pin IMUs, whose true lab_from_sensor is known at every sample (lab z up).
#include "imualign/orientation/vqf_basic.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "imualign/core/physical_limits.h"
#include "imualign/geometry/rotation.h"
#include "imualign/simulation/phantom.h"
#include "orientation/orientation_fixture.h"
#include "support/matchers.h"

namespace imualign {
namespace {

using testing::SeededRng;

constexpr double kRateHz = 100.0;
constexpr double kG = 9.81;
/// Exact inputs leave rounding only: a few thousand quaternion products.
constexpr double kExactDeg = 1e-9;
/// With the study's gyroscope bias (up to 0.5 deg/s per axis, uniform), basic VQF lags by about the horizontal bias
/// times tau_acc: up to sqrt(2) x 0.5 deg/s x 3 s = 2.1 deg. Measured after the 2 tau_acc start-up on the six
/// trials below: RMS 0.8-1.8 deg, largest sample 2.7 deg.
constexpr double kInclinationRmsDeg = 2.5;
constexpr double kInclinationMaxDeg = 3.5;
/// Bias-free gyroscope: what is left is the accelerometer's bias (up to 0.02 m/s^2 per axis, 0.16 deg of tilt) and
/// the limb's own acceleration seen through the 3 s low-pass; measured 0.14-0.51 deg RMS on the six trials.
constexpr double kBiasFreeInclinationRmsDeg = 1.0;
/// Heading of a bias-free gyroscope with the phantom's white noise (0.01 deg/s/sqrt(Hz)) over 30 s: a random walk
/// of ~0.05 deg, so the fitted drift is a small fraction of a degree per minute; accelerations must not add to it.
constexpr double kBiasFreeDriftDegPerMin = 0.5;

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return deg_from_rad(std::atan2(a.cross(b).norm(), a.dot(b)));
}

/// The vertical in sensor coordinates: what a 6D orientation determines.
Eigen::Vector3d up_in_sensor(const Eigen::Matrix3d& earth_from_sensor) {
  return earth_from_sensor.transpose() * Eigen::Vector3d::UnitZ();
}

TEST(VqfBasic, ATiltedSensorAtRestHasItsInclinationAtOnce) {
  SeededRng rng(1);
  const Eigen::Quaterniond truth = rng.rotation();
  const Eigen::Index n = 600;
  Series3 gyr = Series3::Zero(n, 3), acc(n, 3);
  for (Eigen::Index k = 0; k < n; ++k) acc.row(k) = (truth.conjugate() * Eigen::Vector3d(0, 0, kG)).transpose();
  const VqfBasicResult r = estimate_orientation_vqf_basic(gyr, acc, kRateHz);
  ASSERT_EQ(r.samples_used, n);
  for (Eigen::Index k : {0L, 1L, 299L, 300L, 599L})
    EXPECT_LT(angle_deg(up_in_sensor(r.earth_from_sensor[static_cast<std::size_t>(k)].toRotationMatrix()),
                        up_in_sensor(truth.toRotationMatrix())),
              kExactDeg)
        << k;
}

TEST(VqfBasic, ATurnAboutTheVerticalKeepsInclinationAndFollowsHeading) {
  // A sensor pitched by 30 deg turning at 1 rad/s about the lab's vertical; the gyroscope sees the turn in its
  // own axes, the accelerometer gravity only.
  const Eigen::Quaterniond tilt(Eigen::AngleAxisd(M_PI / 6, Eigen::Vector3d::UnitY()));
  const Eigen::Index n = 2000;
  Series3 gyr(n, 3), acc(n, 3);
  std::vector<Eigen::Quaterniond> truth(static_cast<std::size_t>(n));
  for (Eigen::Index k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) / kRateHz;
    const Eigen::Quaterniond q = Eigen::Quaterniond(Eigen::AngleAxisd(t, Eigen::Vector3d::UnitZ())) * tilt;
    truth[static_cast<std::size_t>(k)] = q;
    gyr.row(k) = (q.conjugate() * Eigen::Vector3d(0, 0, 1.0)).transpose();
    acc.row(k) = (q.conjugate() * Eigen::Vector3d(0, 0, kG)).transpose();
  }
  const VqfBasicResult r = estimate_orientation_vqf_basic(gyr, acc, kRateHz);
  // The estimate starts with heading 0 where the truth has 0 too, and integrates the same turn.
  for (Eigen::Index k = 1; k < n; k += 97) {
    const Eigen::Quaterniond est = r.earth_from_sensor[static_cast<std::size_t>(k)];
    // Sample k is integrated over the step that ends at it, sample 0 included, so the estimate runs one step
    // (0.01 rad of the 1 rad/s turn) ahead of a truth that is at heading 0 at sample 0.
    const double lead_deg = deg_from_rad(1.0 / kRateHz);
    EXPECT_LT(angle_deg(up_in_sensor(est.toRotationMatrix()),
                        up_in_sensor(truth[static_cast<std::size_t>(k)].toRotationMatrix())),
              1e-6)
        << k;
    EXPECT_NEAR(deg_from_rad(est.angularDistance(truth[static_cast<std::size_t>(k)])), lead_deg, 1e-6) << k;
  }
}

/// Heading of earth_from_sensor_est relative to the truth, about the vertical: the rotation D = R_est R_true^T is
/// (after convergence) a turn about z.
double heading_offset_rad(const Eigen::Matrix3d& est, const Eigen::Matrix3d& truth) {
  const Eigen::Matrix3d d = est * truth.transpose();
  return std::atan2(d(1, 0) - d(0, 1), d(0, 0) + d(1, 1));
}

/// Drift of unwrapped angles y (rad) over t (s), in deg per minute.
double drift_deg_per_min(const std::vector<double>& t, std::vector<double> y) {
  for (std::size_t i = 1; i < y.size(); ++i) y[i] = y[i - 1] + std::remainder(y[i] - y[i - 1], 2 * M_PI);
  return deg_from_rad(testing::slope_per_minute(t, y));
}

TEST(VqfBasic, PhantomBonePinImusInclinationAndHeadingDrift) {
  const PhantomConfig config = phantom_preset("paper");
  constexpr std::uint64_t kSeed = 11;
  const PhantomStudy study = simulate_phantom(config, kSeed);
  const PhantomSpecimenModel specimen = phantom_specimen(config, kSeed);
  SeededRng rng(99);
  const double gyro_sd = config.noise.gyro_noise_density_rad_s_sqrt_hz * std::sqrt(kRateHz);
  const VqfBasicOptions options;
  const auto start = static_cast<Eigen::Index>(2 * options.tau_acc_s * kRateHz);
  for (int index : {0, 2, 7, 9, 13, 16}) {  // every plane, slow, fast and mixed excitation
    const Trial& trial = study.study.trials[static_cast<std::size_t>(index)];
    const PhantomTrialMotion motion = phantom_trial_motion(config, specimen, kSeed, index);
    const Eigen::Index n = trial.imu_femur.gyr_rad_s.rows();
    std::vector<Eigen::Matrix3d> truth(static_cast<std::size_t>(n));
    Series3 bias_free(n, 3);
    for (Eigen::Index k = 0; k < n; ++k) {
      const PhantomState s = motion.evaluate(static_cast<double>(k) / kRateHz);
      truth[static_cast<std::size_t>(k)] = s.femur_sensor.lab_from_body;
      for (int c = 0; c < 3; ++c) bias_free(k, c) = s.femur_sensor.omega_in_body(c) + rng.normal(gyro_sd);
    }
    // The study's IMU: noise and a constant bias per trial (up to 0.5 deg/s per axis).
    const VqfBasicResult r =
        estimate_orientation_vqf_basic(trial.imu_femur.gyr_rad_s, trial.imu_femur.acc_m_s2, kRateHz, options);
    double sum2 = 0.0, largest = 0.0;
    for (Eigen::Index k = start; k < n; ++k) {
      const double e = angle_deg(up_in_sensor(r.earth_from_sensor[static_cast<std::size_t>(k)].toRotationMatrix()),
                                 up_in_sensor(truth[static_cast<std::size_t>(k)]));
      sum2 += e * e;
      largest = std::max(largest, e);
    }
    const double rms = std::sqrt(sum2 / static_cast<double>(n - start));
    EXPECT_LT(rms, kInclinationRmsDeg) << trial.info.id;
    EXPECT_LT(largest, kInclinationMaxDeg) << trial.info.id;

    // Without bias, the heading must not drift: the accelerometer correction turns about horizontal axes only.
    const VqfBasicResult clean = estimate_orientation_vqf_basic(bias_free, trial.imu_femur.acc_m_s2, kRateHz, options);
    std::vector<double> t, heading;
    for (Eigen::Index k = start; k < n; ++k) {
      t.push_back(static_cast<double>(k) / kRateHz);
      heading.push_back(
          heading_offset_rad(clean.earth_from_sensor[static_cast<std::size_t>(k)].toRotationMatrix(),
                             truth[static_cast<std::size_t>(k)]));
    }
    const double drift = drift_deg_per_min(t, heading);
    double clean2 = 0.0;
    for (Eigen::Index k = start; k < n; ++k) {
      const double e = angle_deg(up_in_sensor(clean.earth_from_sensor[static_cast<std::size_t>(k)].toRotationMatrix()),
                                 up_in_sensor(truth[static_cast<std::size_t>(k)]));
      clean2 += e * e;
    }
    const double clean_rms = std::sqrt(clean2 / static_cast<double>(n - start));
    EXPECT_LT(clean_rms, kBiasFreeInclinationRmsDeg) << trial.info.id;
    RecordProperty("bias_free_inclination_rms_deg_" + trial.info.id, std::to_string(clean_rms));
    EXPECT_LT(std::abs(drift), kBiasFreeDriftDegPerMin) << trial.info.id;
    RecordProperty("inclination_rms_deg_" + trial.info.id, std::to_string(rms));
    RecordProperty("inclination_max_deg_" + trial.info.id, std::to_string(largest));
    RecordProperty("bias_free_heading_drift_deg_per_min_" + trial.info.id, std::to_string(drift));
  }
}

TEST(VqfBasic, MissingSamplesAreSkippedAndBadOptionsRefused) {
  Series3 gyr = Series3::Zero(10, 3), acc = Series3::Zero(10, 3);
  acc.col(2).setConstant(kG);
  gyr(4, 1) = std::nan("");
  const VqfBasicResult r = estimate_orientation_vqf_basic(gyr, acc, kRateHz);
  EXPECT_EQ(r.samples_used, 9);
  EXPECT_EQ(r.valid[4], 0);
  EXPECT_EQ(r.valid[5], 1);
  EXPECT_THROW(estimate_orientation_vqf_basic(gyr, acc.topRows(9), kRateHz), std::invalid_argument);
  VqfBasicOptions bad;
  bad.tau_acc_s = 0.0;
  EXPECT_THROW(estimate_orientation_vqf_basic(gyr, acc, kRateHz, bad), std::invalid_argument);
  bad.tau_acc_s = 1e-4;  // cut-off above fs / 2
  EXPECT_THROW(estimate_orientation_vqf_basic(gyr, acc, kRateHz, bad), std::invalid_argument);
}

/// The message of the std::invalid_argument f throws; "" when it throws none.
template <class F>
std::string invalid_argument_of(F&& f) {
  return testing::thrown_message<std::invalid_argument>(std::forward<F>(f));
}

// A reading no sensor records is refused, naming the series and the sample: +-Inf, which was skipped as if it
// were a dropped (NaN) sample, and finite values beyond +-4000 deg/s or +-32 g whose squares do not overflow
// (1e150, 1000 rad/s, 400 m/s^2), which were integrated into every later orientation or tilted it.
TEST(VqfBasic, AReadingBeyondThePhysicalRangeIsRefusedNotIntegrated) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  for (const bool gyroscope : {true, false})
    for (const double bad : gyroscope ? std::vector<double>{kInf, -kInf, 1e150, 1000.0}
                                      : std::vector<double>{kInf, 1e150, -400.0}) {
      SCOPED_TRACE(::testing::Message() << (gyroscope ? "gyroscope " : "accelerometer ") << bad);
      Series3 gyr = Series3::Zero(10, 3), acc = Series3::Zero(10, 3);
      acc.col(2).setConstant(kG);
      (gyroscope ? gyr : acc)(6, 0) = bad;
      const std::string m = invalid_argument_of([&] { (void)estimate_orientation_vqf_basic(gyr, acc, kRateHz); });
      EXPECT_NE(m.find(std::string(gyroscope ? "gyr_rad_s" : "acc_m_s2") + " sample 6 (0-based)"), std::string::npos)
          << m;
      EXPECT_NE(m.find("physical range"), std::string::npos) << m;
    }
  // At the limits themselves the filter runs.
  Series3 gyr = Series3::Zero(10, 3), acc = Series3::Zero(10, 3);
  acc.col(2).setConstant(kG);
  gyr(6, 0) = kMaxGyroscope_rad_s;
  acc(7, 1) = -kMaxAccelerometer_m_s2;
  EXPECT_EQ(estimate_orientation_vqf_basic(gyr, acc, kRateHz).samples_used, 10);
}

}  // namespace
}  // namespace imualign
