#include "imualign/models/axis_consensus.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <stdexcept>

#include "support/matchers.h"

namespace imualign {
namespace {

using testing::SeededRng;

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * 180.0 / M_PI;
}

/// Angle between the lines of two axes (sign-free), deg.
double line_angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::min(angle_deg(a, b), angle_deg(-a, b));
}

/// An axis tilted from `axis` by `deg` towards a random perpendicular direction.
Eigen::Vector3d tilted(const Eigen::Vector3d& axis, double deg, SeededRng& rng) {
  const Eigen::Vector3d p = axis.cross(rng.unit_vector()).normalized();
  return std::cos(deg * M_PI / 180.0) * axis + std::sin(deg * M_PI / 180.0) * p;
}

TEST(AxisConsensus, IdenticalAxesWithEitherSignGiveThatAxis) {
  const Eigen::Vector3d j = Eigen::Vector3d(0.2, -0.9, 0.3).normalized();
  const AxisConsensusResult r = axis_consensus({j, -j, j, -j, -j});
  ASSERT_TRUE(r.found);
  EXPECT_LT(angle_deg(r.axis, j), 1e-9);  // the sign of the first window is kept
  EXPECT_NEAR(r.median_angle_deg, 0.0, 1e-9);
  EXPECT_EQ(r.windows_used, 5);
}

TEST(AxisConsensus, OutlyingWindowsHardlyMoveItAndTheSpreadIsTheirMedianAngle) {
  SeededRng rng(8);
  const Eigen::Vector3d j = rng.unit_vector();
  std::vector<Eigen::Vector3d> axes;
  // 40 windows scattered by 2 deg around j with random signs, and 10 windows of a wrong axis 80 deg away: the
  // failure the IMU-only issue describes (Eq. (2) locking onto the sensor's long axis in a fifth of the windows).
  for (int i = 0; i < 40; ++i) axes.push_back((i % 3 == 0 ? -1.0 : 1.0) * tilted(j, 2.0, rng));
  const Eigen::Vector3d wrong = tilted(j, 80.0, rng);
  for (int i = 0; i < 10; ++i) axes.push_back(tilted(wrong, 1.0, rng));
  const AxisConsensusResult r = axis_consensus(axes);
  ASSERT_TRUE(r.found);
  // Geometric median: 10 outliers of 50 pull it by less than the inliers' own 2 deg scatter (0.8 deg here); the
  // scatter matrix's principal axis moves by 3.2 deg, and a plain mean of the aligned axes by
  // atan(10 sin 80 / (40 + 10 cos 80)) = 13 deg.
  EXPECT_LT(line_angle_deg(r.axis, j), 1.0);
  EXPECT_GT(r.axis.dot(axes.front()), 0.0);  // the first window's sign
  EXPECT_NEAR(r.median_angle_deg, 2.0, 0.5);  // the inliers' tilt, the median window being an inlier
  EXPECT_GT(r.p90_angle_deg, 70.0);           // the outliers show in the 90th percentile
  // The mean direction (principal eigenvector) is pulled much further: what the robust step buys.
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto& a : axes) scatter += a * a.transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter);
  const Eigen::Vector3d mean = eig.eigenvectors().col(2);
  EXPECT_GT(line_angle_deg(mean, j), 3.0 * line_angle_deg(r.axis, j));
}

TEST(AxisConsensus, NoUsableAxisIsNotFoundAndBadOptionsAreRefused) {
  const double nan = std::nan("");
  const AxisConsensusResult r = axis_consensus({Eigen::Vector3d(nan, 0, 0), Eigen::Vector3d::Zero()});
  EXPECT_FALSE(r.found);
  EXPECT_EQ(r.windows_used, 0);
  EXPECT_FALSE(r.axis.allFinite());
  AxisConsensusOptions bad;
  bad.max_iterations = 0;
  EXPECT_THROW(axis_consensus({Eigen::Vector3d::UnitX()}, bad), std::invalid_argument);
}

}  // namespace
}  // namespace imualign
