// Basic VQF on real Xsens recordings (../shared/real-data; skipped when absent): the inclination it finds from
// gyroscope and accelerometer alone against the orientation the sensor's own filter exported (Quat_q0..q3, z up,
// a 9D filter with magnetometer). Two different filters on the same samples must agree on the vertical.
#include <gtest/gtest.h>

#include <cmath>

#include "imualign/formats/registry.h"
#include "imualign/geometry/rotation.h"
#include "imualign/orientation/vqf_basic.h"
#include "support/real_data.h"

namespace imualign {
namespace {

/// Xsens's own filter estimates the gyroscope bias, basic VQF does not: a bias b lags its inclination by about
/// b x tau_acc (1.5 deg at 0.5 deg/s); the two also weigh walking's heel-strike accelerations differently.
/// Measured after 2 tau_acc on the two walking recordings below: median 2.24 / 2.26 deg, 95th percentile
/// 3.27 / 2.72 deg. The bounds leave ~1.5x; a filter that got the vertical wrong would be off by tens of degrees.
constexpr double kMedianInclinationDeg = 3.5;
constexpr double kP95InclinationDeg = 5.0;

void compare_with_xsens(const std::filesystem::path& file) {
  const ImuTable imu = read_imu_recording(RecordingRequest{file, file.filename().string(), "xsens", "", 0.0});
  ASSERT_GT(imu.gyr_rad_s.rows(), 2000);
  ASSERT_EQ(imu.global_from_sensor.size(), static_cast<std::size_t>(imu.gyr_rad_s.rows()));
  const VqfBasicOptions options;
  const VqfBasicResult r = estimate_orientation_vqf_basic(imu.gyr_rad_s, imu.acc_m_s2, imu.rate_hz, options);
  std::vector<double> errors;
  for (auto k = static_cast<std::size_t>(2 * options.tau_acc_s * imu.rate_hz); k < r.earth_from_sensor.size(); ++k) {
    if (!r.valid[k]) continue;
    const Eigen::Vector3d ours = r.earth_from_sensor[k].conjugate() * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d theirs = imu.global_from_sensor[k].conjugate() * Eigen::Vector3d::UnitZ();
    errors.push_back(deg_from_rad(std::atan2(ours.cross(theirs).norm(), ours.dot(theirs))));
  }
  std::sort(errors.begin(), errors.end());
  const double median = errors[errors.size() / 2];
  const double p95 = errors[errors.size() * 95 / 100];
  EXPECT_LT(median, kMedianInclinationDeg) << file;
  EXPECT_LT(p95, kP95InclinationDeg) << file;
  ::testing::Test::RecordProperty("median_deg_" + file.stem().string(), std::to_string(median));
  ::testing::Test::RecordProperty("p95_deg_" + file.stem().string(), std::to_string(p95));
}

TEST(VqfBasicRealData, WalkingThighAgreesWithTheSensorsOwnInclination) {
  IMUALIGN_REAL_DATA_OR_SKIP(file, "xsens/gaittoolbox-neura-sparse/S02-Trial-Walk-1-000_00B40C3C.txt");
  compare_with_xsens(file);
}

TEST(VqfBasicRealData, WalkingShankAgreesWithTheSensorsOwnInclination) {
  IMUALIGN_REAL_DATA_OR_SKIP(file, "xsens/gaittoolbox-neura-sparse/S02-Trial-Walk-1-000_00B40C35.txt");
  compare_with_xsens(file);
}

}  // namespace
}  // namespace imualign
