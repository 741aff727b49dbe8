#include "imualign/geometry/rigid_registration.h"

#include <cmath>

#include "support/matchers.h"

namespace imualign {
namespace {

using testing::RotationNearDeg;
using testing::SeededRng;

// Noise-free registration loses only rounding (points of ~0.1 m, SVD of a 3x3).
constexpr double kExactRotDeg = 1e-9;
constexpr double kExactTransM = 1e-12;
// 0.5 mm marker noise on a tetrahedral cluster of 8 cm arms, randomly rotated: rotation error per axis
// ~ sigma / (r sqrt(n / 2)) ~ 0.25 deg at 1 sigma; 1.5 deg is beyond 5 sigma.
constexpr double kMarkerNoiseM = 5e-4;
constexpr double kNoisyRotDeg = 1.5;
// The centroid of 4 points with 0.5 mm noise per axis is off by ~0.43 mm (3D, 1 sigma); 1.5 mm is > 5 sigma.
constexpr double kNoisyCentroidM = 1.5e-3;

Eigen::Isometry3d random_transform(SeededRng& rng) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = rng.rotation().toRotationMatrix();
  t.translation() = Eigen::Vector3d(rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(0, 2));
  return t;
}

Eigen::Matrix3Xd random_cluster(SeededRng& rng, int n) {
  Eigen::Matrix3Xd p(3, n);
  for (int i = 0; i < n; ++i)
    p.col(i) = Eigen::Vector3d(rng.uniform(-0.08, 0.08), rng.uniform(-0.08, 0.08), rng.uniform(-0.08, 0.08)) +
               Eigen::Vector3d(0.1, 0.3, -0.2);
  return p;
}

TEST(RigidRegistration, RecoversRandomTransformExactly) {
  SeededRng rng(21);
  for (int trial = 0; trial < 100; ++trial) {
    const int n = 3 + trial % 5;
    const Eigen::Isometry3d truth = random_transform(rng);
    const Eigen::Matrix3Xd source = random_cluster(rng, n);
    const Eigen::Matrix3Xd target = truth * source;
    const RigidFit fit = fit_rigid(source, target);
    ASSERT_TRUE(fit.ok);
    EXPECT_THAT(Eigen::Quaterniond(fit.target_from_source.linear()),
                RotationNearDeg(Eigen::Quaterniond(truth.linear()), kExactRotDeg));
    EXPECT_LT((fit.target_from_source.translation() - truth.translation()).norm(), kExactTransM);
    EXPECT_NEAR(fit.target_from_source.linear().determinant(), 1.0, 1e-12);
    EXPECT_LT(fit.rms_m, kExactTransM);
  }
}

TEST(RigidRegistration, NoisyFitWithinStatedBound) {
  SeededRng rng(22);
  Eigen::Matrix3Xd tetrahedron(3, 4);
  tetrahedron << 0.08, -0.08, 0.0, 0.0, 0.0, 0.0, 0.08, -0.08, -0.04, -0.04, 0.04, 0.04;
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Isometry3d truth = random_transform(rng);
    const Eigen::Matrix3Xd source =
        (rng.rotation().toRotationMatrix() * tetrahedron).colwise() + Eigen::Vector3d(0.1, 0.3, -0.2);
    Eigen::Matrix3Xd target = truth * source;
    for (int i = 0; i < target.cols(); ++i)
      target.col(i) += kMarkerNoiseM * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal());
    const RigidFit fit = fit_rigid(source, target);
    ASSERT_TRUE(fit.ok);
    EXPECT_THAT(Eigen::Quaterniond(fit.target_from_source.linear()),
                RotationNearDeg(Eigen::Quaterniond(truth.linear()), kNoisyRotDeg));
    // Translation checked at the cluster centroid: at the CT origin it carries the rotation error times the
    // 0.37 m lever arm.
    const Eigen::Vector3d centroid = source.rowwise().mean();
    EXPECT_LT((fit.target_from_source * centroid - truth * centroid).norm(), kNoisyCentroidM);
    EXPECT_GT(fit.rms_m, 0.0);
    EXPECT_LT(fit.rms_m, 4.0 * kMarkerNoiseM);
  }
}

TEST(RigidRegistration, ReflectionIsNeverReturned) {
  // Targets that are a mirror image of the source: the best proper rotation, det +1, is returned.
  SeededRng rng(23);
  const Eigen::Matrix3Xd source = random_cluster(rng, 5);
  Eigen::Matrix3Xd target = source;
  target.row(0) *= -1.0;
  const RigidFit fit = fit_rigid(source, target);
  ASSERT_TRUE(fit.ok);
  EXPECT_NEAR(fit.target_from_source.linear().determinant(), 1.0, 1e-12);
  EXPECT_GT(fit.rms_m, 1e-3);
}

TEST(RigidRegistration, SkipsNaNColumns) {
  SeededRng rng(24);
  const Eigen::Isometry3d truth = random_transform(rng);
  const Eigen::Matrix3Xd source = random_cluster(rng, 5);
  Eigen::Matrix3Xd target = truth * source;
  target(1, 2) = std::nan("");
  target(1, 4) = 1e3;  // an outlier that is masked next
  target.col(4).setConstant(std::nan(""));
  const RigidFit fit = fit_rigid(source, target);
  ASSERT_TRUE(fit.ok);
  EXPECT_THAT(Eigen::Quaterniond(fit.target_from_source.linear()),
              RotationNearDeg(Eigen::Quaterniond(truth.linear()), kExactRotDeg));
  target.col(0).setConstant(std::nan(""));  // 2 points left
  EXPECT_FALSE(fit_rigid(source, target).ok);
}

TEST(RigidRegistration, CollinearAndTooFewPointsAreRejected) {
  Eigen::Matrix3Xd line(3, 4);
  for (int i = 0; i < 4; ++i) line.col(i) = Eigen::Vector3d(0.1, 0.2, 0.3) + 0.03 * i * Eigen::Vector3d(1, -2, 0.5);
  EXPECT_LT(point_spread_ratio(line), kMinPointSpreadRatio);
  EXPECT_FALSE(fit_rigid(line, line).ok);
  Eigen::Matrix3Xd near_line = line;
  near_line(2, 1) += 1e-6;  // 1 micrometre off the line
  EXPECT_FALSE(fit_rigid(near_line, near_line).ok);
  const Eigen::Matrix3Xd two = line.leftCols(2);
  EXPECT_FALSE(fit_rigid(two, two).ok);
  // A planar triangle is fine although its smallest singular value is 0.
  Eigen::Matrix3Xd triangle(3, 3);
  triangle << 0, 0.1, 0, 0, 0, 0.1, 0, 0, 0;
  EXPECT_NEAR(point_spread_ratio(triangle), 0.5, 0.5);
  EXPECT_TRUE(fit_rigid(triangle, triangle).ok);
}

}  // namespace
}  // namespace imualign
