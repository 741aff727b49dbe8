// Grood & Suntay angles recover the phantom's knee angles from its own kinematic chain, for both sides.
#include "imualign/geometry/joint_angles.h"

#include <gtest/gtest.h>

#include <numbers>
#include <random>

#include "imualign/simulation/phantom_motion.h"

namespace imualign {
namespace {

// Angles from atan2/asin of a product of three exact rotations: rounding only.
constexpr double kRoundingTolDeg = 1e-10;

TEST(JointAngles, InvertsThePhantomKneeChainOnBothSides) {
  constexpr double kRadPerDeg = std::numbers::pi / 180.0;
  std::mt19937_64 rng(20240611);
  std::uniform_real_distribution<double> flexion(-10.0, 150.0), secondary(-30.0, 30.0), rollback(-0.02, 0.02);
  for (Side side : {Side::left, Side::right}) {
    PhantomSpecimenModel specimen;  // identity anat_from_mech: the chain's axes are the anatomical ones
    specimen.side = side;
    specimen.joint_gap_m = 0.01;
    for (int i = 0; i < 200; ++i) {
      const double f = flexion(rng), a = secondary(rng), r = secondary(rng);
      const Eigen::Isometry3d pose =
          femur_anat_from_tibia_anat(specimen, f * kRadPerDeg, a * kRadPerDeg, r * kRadPerDeg, rollback(rng));
      const KneeAnglesDeg got = grood_suntay_angles(pose.linear(), side);
      EXPECT_NEAR(got.flexion_deg, f, kRoundingTolDeg) << "side " << to_string(side) << " sample " << i;
      EXPECT_NEAR(got.adduction_deg, a, kRoundingTolDeg);
      EXPECT_NEAR(got.internal_rotation_deg, r, kRoundingTolDeg);
    }
  }
}

TEST(JointAngles, IdentityIsZeroAndPureFlexionIsAboutFemurX) {
  const KneeAnglesDeg zero = grood_suntay_angles(Eigen::Matrix3d::Identity(), Side::left);
  EXPECT_EQ(zero.flexion_deg, 0.0);
  EXPECT_EQ(zero.adduction_deg, 0.0);
  EXPECT_EQ(zero.internal_rotation_deg, 0.0);
  // Flexion rotates the tibia about femur I by -flexion (tibia long axis swings posteriorly).
  const Eigen::Matrix3d flexed = Eigen::AngleAxisd(-std::numbers::pi / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  EXPECT_NEAR(grood_suntay_angles(flexed, Side::right).flexion_deg, 90.0, kRoundingTolDeg);
}

}  // namespace
}  // namespace imualign
