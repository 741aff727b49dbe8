#include "imualign/geometry/rotation.h"

#include "support/matchers.h"

namespace imualign {
namespace {

using testing::SeededRng;
// Round trips through exp/log lose only rounding: a few ulps of pi.
constexpr double kRoundTripTolRad = 1e-12;

TEST(Rotation, RotationVectorRoundTrip) {
  SeededRng rng(7);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d phi = rng.unit_vector() * rng.uniform(0.0, kPi - 1e-6);
    const Eigen::Vector3d back = rotation_vector_from_quaternion(quaternion_from_rotation_vector(phi));
    EXPECT_LT((back - phi).norm(), kRoundTripTolRad);
  }
}

TEST(Rotation, SignOfQuaternionDoesNotMatter) {
  SeededRng rng(8);
  const Eigen::Quaterniond q = rng.rotation();
  Eigen::Quaterniond minus_q(-q.w(), -q.x(), -q.y(), -q.z());
  EXPECT_LT((rotation_vector_from_quaternion(q) - rotation_vector_from_quaternion(minus_q)).norm(), kRoundTripTolRad);
  EXPECT_LT(rotation_angle_between_deg(q, minus_q), 1e-6);
}

TEST(Rotation, MatchesEigenAngleAxis) {
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 2, 3).normalized();
  const Eigen::Quaterniond q = quaternion_from_rotation_vector(0.7 * axis);
  const Eigen::Quaterniond e(Eigen::AngleAxisd(0.7, axis));
  EXPECT_LT(rotation_angle_between_deg(q, e), 1e-10);
}

TEST(Rotation, SkewIsCrossProduct) {
  const Eigen::Vector3d a(0.3, -1.2, 2.0), b(-0.7, 0.4, 1.1);
  EXPECT_LT((skew(a) * b - a.cross(b)).norm(), 1e-15);
}

TEST(Rotation, SphericalRoundTripAndAxisAngles) {
  SeededRng rng(9);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector3d v = rng.unit_vector();
    const Eigen::Vector2d tp = spherical_from_unit(v);
    EXPECT_LT((unit_from_spherical(tp[0], tp[1]) - v).norm(), 1e-12);
    EXPECT_NEAR(axis_angle_deg(v, -v), 0.0, 1e-12);
    EXPECT_NEAR(direction_angle_deg(v, -v), 180.0, 1e-9);
    EXPECT_NEAR(any_orthogonal(v).dot(v), 0.0, 1e-12);
  }
}

}  // namespace
}  // namespace imualign
