// The clock offset between a gyroscope and a tracked cluster, on a bone whose orientation is integrated from a
// known angular velocity: markers at 200 Hz with their clock 0.137 s ahead of the IMU at 100 Hz (not a whole
// number of samples of either), with gyroscope and tracking noise; and the cases the estimate must refuse.
#include "imualign/calibration/clock_offset.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "imualign/core/numeric_constants.h"
#include "support/matchers.h"

namespace imualign {
namespace {

using ::testing::HasSubstr;
using testing::SeededRng;

constexpr double kImuRateHz = 100.0;
constexpr double kMarkerRateHz = 200.0;
constexpr double kTrueOffsetS = 0.137;
// Parabolic refinement of a correlation peak sampled every 10 ms finds the peak of a smooth, near-symmetric
// correlation to a small fraction of a step (0.09 ms measured at 0.137 s); 1 ms is a tenth of an IMU sample.
constexpr double kOffsetToleranceS = 0.001;
constexpr double kIntegrationStepS = 1e-4;  // 0.1 ms: the 1 ms marker grid lies on it exactly
constexpr double kGyroNoiseRadS = 0.01;     // a MEMS gyroscope at 100 Hz
constexpr double kTrackingNoiseRad = 0.004; // 0.2 mm marker noise on a 50 mm cluster

/// Angular velocity of the bone in its own frame: incommensurate components with a slowly varying amplitude, so
/// the rate profile never repeats (as in a hand-driven in-vitro excitation).
Eigen::Vector3d omega_in_body(double t, bool periodic) {
  if (periodic) return Eigen::Vector3d(0.0, 0.0, 1.5 * std::sin(2 * M_PI * 0.5 * t));
  const double envelope = 1.0 + 0.4 * std::sin(2 * M_PI * 0.07 * t + 0.3);
  return envelope * Eigen::Vector3d(1.2 * std::sin(2 * M_PI * 0.45 * t), 0.8 * std::sin(2 * M_PI * 0.83 * t + 0.7),
                                    0.6 * std::cos(2 * M_PI * 1.37 * t) + 0.1);
}

/// A bone recorded by both systems over [0, duration) of IMU time.
struct Recording {
  RateNorm inertial, optical;
};

Recording record(double duration_s, bool periodic, double offset_s, SeededRng& rng) {
  // Orientation lab_from_body by the exponential map of omega at each step's midpoint.
  const double start = -5.0;  // before the earliest instant any marker frame shows (offsets up to 4.5 s)
  const auto steps = static_cast<long>(std::lround((duration_s + 6.0) / kIntegrationStepS));
  RotationSeries truth(static_cast<std::size_t>(steps) + 1);
  truth[0] = Eigen::Quaterniond::Identity();
  for (long s = 0; s < steps; ++s) {
    const Eigen::Vector3d w = omega_in_body(start + (static_cast<double>(s) + 0.5) * kIntegrationStepS, periodic);
    const double angle = w.norm() * kIntegrationStepS;
    const Eigen::Quaterniond dq(Eigen::AngleAxisd(angle, angle > 0 ? w.normalized() : Eigen::Vector3d::UnitX()));
    truth[static_cast<std::size_t>(s) + 1] = (truth[static_cast<std::size_t>(s)] * dq).normalized();
  }
  const auto at = [&](double imu_time) {
    return truth[static_cast<std::size_t>(std::lround((imu_time - start) / kIntegrationStepS))];
  };

  const auto n_imu = static_cast<Eigen::Index>(duration_s * kImuRateHz);
  Series3 gyro(n_imu, 3);
  Eigen::VectorXd imu_time(n_imu);
  for (Eigen::Index i = 0; i < n_imu; ++i) {
    imu_time[i] = static_cast<double>(i) / kImuRateHz;
    gyro.row(i) = omega_in_body(imu_time[i], periodic).transpose();
    for (int k = 0; k < 3; ++k) gyro(i, k) += rng.normal(kGyroNoiseRadS);
  }
  // Marker frame j is at marker time j / 200 = IMU time + offset; the cluster's recording starts 0.3 s early.
  const auto n_marker = static_cast<Eigen::Index>(duration_s * kMarkerRateHz);
  RotationSeries tracked(static_cast<std::size_t>(n_marker));
  Eigen::VectorXd marker_time(n_marker);
  for (Eigen::Index j = 0; j < n_marker; ++j) {
    marker_time[j] = static_cast<double>(j) / kMarkerRateHz;
    const Eigen::Vector3d noise(rng.normal(kTrackingNoiseRad), rng.normal(kTrackingNoiseRad),
                                rng.normal(kTrackingNoiseRad));
    tracked[static_cast<std::size_t>(j)] =
        at(marker_time[j] - offset_s - 0.3) * Eigen::Quaterniond(Eigen::AngleAxisd(noise.norm(), noise.normalized()));
    marker_time[j] -= 0.3;
  }
  // The tracker's time is relative to its own first frame.
  marker_time.array() -= marker_time[0];
  const ValidMask valid(static_cast<std::size_t>(n_marker), 1);
  const ClockOffsetOptions defaults;
  return {rate_norm_from_gyroscope(gyro, imu_time, defaults.baseline_s),
          rate_norm_from_orientations(tracked, valid, marker_time, defaults.baseline_s)};
}

TEST(ClockOffset, FindsASubSampleOffsetBetweenClocksAtDifferentRates) {
  SeededRng rng(137);
  const Recording femur = record(30.0, false, kTrueOffsetS, rng);
  const ClockOffsetResult r = estimate_clock_offset({femur.inertial}, {femur.optical});
  ASSERT_TRUE(r.found) << r.problem;
  RecordProperty("offset_error_ms", std::to_string(1e3 * (r.offset_s - kTrueOffsetS - 0.3)));
  // The optical recording starts 0.3 s before the IMU's: marker time 0 is IMU time -0.3 + offset.
  EXPECT_NEAR(r.offset_s, kTrueOffsetS + 0.3, kOffsetToleranceS);
  EXPECT_GT(r.peak_correlation, 0.95);
  EXPECT_LT(r.second_peak_correlation, r.peak_correlation - ClockOffsetOptions{}.ambiguity_margin);
  EXPECT_DOUBLE_EQ(r.step_s, 1.0 / kImuRateHz);
}

TEST(ClockOffset, RefinementFindsOffsetsBetweenGridLags) {
  // Offsets a quarter and three quarters of an IMU step off the grid are found equally well.
  for (double offset : {-0.4525, 0.0775, 1.2}) {
    SeededRng rng(7);
    const Recording femur = record(25.0, false, offset, rng);
    const Recording tibia = record(25.0, false, offset, rng);
    const ClockOffsetResult r = estimate_clock_offset({femur.inertial, tibia.inertial}, {femur.optical, tibia.optical});
    ASSERT_TRUE(r.found) << r.problem;
    EXPECT_NEAR(r.offset_s, offset + 0.3, kOffsetToleranceS) << "offset " << offset;
  }
}

TEST(ClockOffset, RefusesAPeriodicMotionAsAmbiguous) {
  SeededRng rng(3);
  const Recording femur = record(20.0, true, kTrueOffsetS, rng);
  const ClockOffsetResult r = estimate_clock_offset({femur.inertial}, {femur.optical});
  EXPECT_FALSE(r.found);
  EXPECT_THAT(r.problem, HasSubstr("ambiguous"));
  // |omega| of a 0.5 Hz sinusoid repeats every second.
  EXPECT_NEAR(std::abs(std::abs(r.second_peak_offset_s - r.offset_s) - 1.0), 0.0, 0.05);
}

TEST(ClockOffset, RefusesAnOffsetBeyondTheSearchedRange) {
  SeededRng rng(11);
  const Recording femur = record(30.0, false, 3.0, rng);
  ClockOffsetOptions options;
  options.max_offset_s = 2.0;
  const ClockOffsetResult r = estimate_clock_offset({femur.inertial}, {femur.optical}, options);
  // The true lag lies outside the range: whatever is best inside it (a shoulder at the edge, a weak or a repeated
  // peak) must not be taken.
  EXPECT_FALSE(r.found);
  EXPECT_FALSE(r.problem.empty());
}

TEST(ClockOffset, RefusesUnrelatedMotion) {
  SeededRng rng(5);
  const Recording femur = record(30.0, false, kTrueOffsetS, rng);
  RateNorm shuffled = femur.optical;
  // Another bone's motion: the optical rate of a different, independent trajectory.
  for (Eigen::Index i = 0; i < shuffled.rate_rad_s.size(); ++i)
    shuffled.rate_rad_s[i] = 1.0 + 0.5 * std::sin(2 * M_PI * 0.11 * shuffled.time_s[i]) + rng.normal(0.5);
  const ClockOffsetResult r = estimate_clock_offset({femur.inertial}, {shuffled});
  EXPECT_FALSE(r.found);
}

TEST(ClockOffset, GyroscopeAverageMatchesTheOrientationDifferenceOfASmoothRotation) {
  // Noise-free: the two rate norms of the same bone agree sample for sample once both are on one clock.
  const Eigen::Index n = 500;
  Series3 w(n, 3);
  Eigen::VectorXd t(n);
  RotationSeries q(static_cast<std::size_t>(n));
  q[0] = Eigen::Quaterniond::Identity();
  for (Eigen::Index i = 0; i < n; ++i) {
    t[i] = static_cast<double>(i) / kImuRateHz;
    w.row(i) = Eigen::RowVector3d(0.3, -0.2, 0.9);  // a constant rate: the difference is exact
    if (i > 0) {
      const Eigen::Vector3d v = w.row(i).transpose() / kImuRateHz;
      q[static_cast<std::size_t>(i)] =
          q[static_cast<std::size_t>(i) - 1] * Eigen::Quaterniond(Eigen::AngleAxisd(v.norm(), v.normalized()));
    }
  }
  const RateNorm g = rate_norm_from_gyroscope(w, t, 0.06);
  const RateNorm o = rate_norm_from_orientations(q, ValidMask(static_cast<std::size_t>(n), 1), t, 0.06);
  int compared = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    ASSERT_EQ(std::isfinite(g.rate_rad_s[i]), std::isfinite(o.rate_rad_s[i])) << i;
    if (!std::isfinite(g.rate_rad_s[i])) continue;
    EXPECT_NEAR(g.rate_rad_s[i], std::sqrt(0.09 + 0.04 + 0.81), 1e-12);
    EXPECT_NEAR(o.rate_rad_s[i], g.rate_rad_s[i], 1e-9);  // rounding of 500 quaternion products
    ++compared;
  }
  EXPECT_EQ(compared, n - 2 * 3);  // a 0.06 s baseline at 100 Hz: 3 frames each side
}

TEST(ClockOffset, RejectsMismatchedInputs) {
  RateNorm a{Eigen::VectorXd::LinSpaced(10, 0.0, 0.09), Eigen::VectorXd::Ones(10)};
  RateNorm bad = a;
  bad.time_s[5] = bad.time_s[4];
  EXPECT_THROW(estimate_clock_offset({a}, {}), std::invalid_argument);
  EXPECT_THROW(estimate_clock_offset({a}, {bad}), std::invalid_argument);
  ClockOffsetOptions options;
  options.max_offset_s = -1.0;
  EXPECT_THROW(estimate_clock_offset({a}, {a}, options), std::invalid_argument);
}

// On one common grid (both rate norms at the IMU's 100 Hz, as a tracked study's poses are), the grid estimator
// pairs the samples the general one pairs, but for a pair or two at the ends of the overlap and of gaps, which the
// general estimator's lag times (i * step + l * step, not (i + l) * step exactly) put a rounding outside the optical
// span or onto a NaN neighbour: measured 1.25 us apart in offset. 10 us is a hundredth of the estimate's accuracy
// (kOffsetToleranceS); the correlations agree to the same few pairs in 2,500.
constexpr double kGridAgreementS = 1e-5;
constexpr double kGridCorrelationAgreement = 1e-4;

TEST(ClockOffsetOnGrid, EqualsTheGeneralEstimatorOnACommonGrid) {
  SeededRng rng(19);
  const Eigen::Index n = 2500;
  const double offset = 0.043;  // not a whole number of samples
  Eigen::VectorXd t(n), g(n), o(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    t[i] = static_cast<double>(i) / kImuRateHz;
    g[i] = omega_in_body(t[i], false).norm() + rng.normal(kGyroNoiseRadS);
    // Marker time = IMU time + offset: the marker sample at t shows the motion of IMU time t - offset.
    o[i] = omega_in_body(t[i] - offset, false).norm() + rng.normal(kGyroNoiseRadS);
  }
  for (Eigen::Index i = 700; i < 760; ++i) o[i] = kNaN;  // a tracking gap
  ClockOffsetOptions options;
  options.max_offset_s = 0.5;
  const ClockOffsetResult general = estimate_clock_offset({RateNorm{t, g}}, {RateNorm{t, o}}, options);
  const ClockOffsetResult grid = estimate_clock_offset_on_grid({g}, {o}, 1.0 / kImuRateHz, options);
  ASSERT_TRUE(general.found) << general.problem;
  ASSERT_TRUE(grid.found) << grid.problem;
  EXPECT_NEAR(grid.offset_s, offset, kOffsetToleranceS);
  EXPECT_NEAR(grid.offset_s, general.offset_s, kGridAgreementS);
  EXPECT_NEAR(grid.peak_correlation, general.peak_correlation, kGridCorrelationAgreement);
  EXPECT_NEAR(grid.second_peak_correlation, general.second_peak_correlation, kGridCorrelationAgreement);
  EXPECT_EQ(grid.lags_evaluated, general.lags_evaluated);
  // Unrelated motion is refused by both.
  Eigen::VectorXd other(n);
  for (Eigen::Index i = 0; i < n; ++i) other[i] = 1.0 + rng.normal(0.5);
  EXPECT_FALSE(estimate_clock_offset_on_grid({g}, {other}, 1.0 / kImuRateHz, options).found);
}

TEST(ClockOffsetOnGrid, RejectsMismatchedInputs) {
  const Eigen::VectorXd a = Eigen::VectorXd::Ones(10), b = Eigen::VectorXd::Ones(9);
  EXPECT_THROW(estimate_clock_offset_on_grid({a}, {}, 0.01), std::invalid_argument);
  EXPECT_THROW(estimate_clock_offset_on_grid({a}, {b}, 0.01), std::invalid_argument);
  EXPECT_THROW(estimate_clock_offset_on_grid({a}, {a}, 0.0), std::invalid_argument);
  EXPECT_THROW(estimate_clock_offset_on_grid({a}, {a}, std::nan("")), std::invalid_argument);
}

}  // namespace
}  // namespace imualign
