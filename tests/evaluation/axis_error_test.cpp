#include "imualign/evaluation/axis_error.h"

#include <cmath>

#include "imualign/core/error.h"
#include "imualign/geometry/rotation.h"
#include "support/matchers.h"

namespace imualign {
namespace {

using testing::SeededRng;

// atan2 of exactly constructed components: rounding of a few ulps of 90 degrees.
constexpr double kExactDeg = 1e-12;

TEST(AxisError, TruthAxes) {
  EXPECT_EQ(truth_axis_in_anat(AnatomicalAxis::femur_flexion), Eigen::Vector3d::UnitX());
  EXPECT_EQ(truth_axis_in_anat(AnatomicalAxis::tibia_rotation), Eigen::Vector3d::UnitZ());
}

TEST(AxisError, FemurPlaneErrorsAreTheConstructedAnglesWithSigns) {
  // v = (1, tan(t), tan(f)) has transverse error t (toward +J about K) and frontal error f (toward +K).
  for (double t_deg : {-25.0, -3.0, 0.0, 4.5, 30.0})
    for (double f_deg : {-12.0, 0.0, 7.0}) {
      const Eigen::Vector3d v(1.0, std::tan(rad_from_deg(t_deg)), std::tan(rad_from_deg(f_deg)));
      for (double scale : {1.0, -2.5}) {  // any length, either sign
        const AxisError e = axis_error(AnatomicalAxis::femur_flexion, scale * v);
        ASSERT_TRUE(e.transverse_deg && e.frontal_deg);
        EXPECT_FALSE(e.sagittal_deg.has_value());
        EXPECT_NEAR(*e.transverse_deg, t_deg, kExactDeg);
        EXPECT_NEAR(*e.frontal_deg, f_deg, kExactDeg);
        EXPECT_GE(e.axis_in_anat.x(), 0.0);
        EXPECT_NEAR(e.axis_in_anat.norm(), 1.0, 1e-15);
        const double expected_err =
            deg_from_rad(std::atan(std::hypot(std::tan(rad_from_deg(t_deg)), std::tan(rad_from_deg(f_deg)))));
        EXPECT_NEAR(e.err_deg, expected_err, kExactDeg);
      }
    }
}

TEST(AxisError, TibiaPlaneErrorsAreTheConstructedAnglesWithSigns) {
  // v = (tan(f), tan(s), 1) has sagittal error s (toward +J) and frontal error f (toward +I).
  for (double s_deg : {-20.0, 0.0, 6.0})
    for (double f_deg : {-9.0, 0.0, 15.0, 40.0}) {
      const Eigen::Vector3d v(std::tan(rad_from_deg(f_deg)), std::tan(rad_from_deg(s_deg)), 1.0);
      for (double scale : {0.3, -1.0}) {
        const AxisError e = axis_error(AnatomicalAxis::tibia_rotation, scale * v);
        ASSERT_TRUE(e.sagittal_deg && e.frontal_deg);
        EXPECT_FALSE(e.transverse_deg.has_value());
        EXPECT_NEAR(*e.sagittal_deg, s_deg, kExactDeg);
        EXPECT_NEAR(*e.frontal_deg, f_deg, kExactDeg);
        EXPECT_GE(e.axis_in_anat.z(), 0.0);
      }
    }
}

TEST(AxisError, RotationsAboutAnatomicalAxesGiveTheirAngles) {
  // The truth axis rotated about the plane normal by a: femur about K by +a -> transverse +a;
  // femur about J by -a -> frontal +a; tibia about I by -a -> sagittal +a; tibia about J by +a -> frontal +a.
  for (double a_deg : {-35.0, -1.0, 2.0, 10.0}) {
    const double a = rad_from_deg(a_deg);
    const Eigen::Vector3d ex = Eigen::Vector3d::UnitX(), ez = Eigen::Vector3d::UnitZ();
    EXPECT_NEAR(
        *axis_error(AnatomicalAxis::femur_flexion, Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()) * ex).transverse_deg,
        a_deg, kExactDeg);
    EXPECT_NEAR(
        *axis_error(AnatomicalAxis::femur_flexion, Eigen::AngleAxisd(-a, Eigen::Vector3d::UnitY()) * ex).frontal_deg,
        a_deg, kExactDeg);
    EXPECT_NEAR(
        *axis_error(AnatomicalAxis::tibia_rotation, Eigen::AngleAxisd(-a, Eigen::Vector3d::UnitX()) * ez).sagittal_deg,
        a_deg, kExactDeg);
    EXPECT_NEAR(
        *axis_error(AnatomicalAxis::tibia_rotation, Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()) * ez).frontal_deg,
        a_deg, kExactDeg);
    EXPECT_NEAR(axis_error(AnatomicalAxis::femur_flexion, Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()) * ex).err_deg,
                std::abs(a_deg), kExactDeg);
  }
}

TEST(AxisError, AngularErrorIsSignFreeAndAtMost90) {
  SeededRng rng(71);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d v = rng.unit_vector();
    for (AnatomicalAxis axis : {AnatomicalAxis::femur_flexion, AnatomicalAxis::tibia_rotation}) {
      const AxisError a = axis_error(axis, v), b = axis_error(axis, -v);
      EXPECT_NEAR(a.err_deg, b.err_deg, 1e-12);
      EXPECT_LE(a.err_deg, 90.0);
      EXPECT_NEAR(a.err_deg, axis_angle_deg(v, truth_axis_in_anat(axis)), 1e-9);
      EXPECT_LT((a.axis_in_anat - b.axis_in_anat).norm(), 1e-15);
    }
  }
}

TEST(AxisError, ZeroOrNonFiniteEstimateThrows) {
  EXPECT_THROW(axis_error(AnatomicalAxis::femur_flexion, Eigen::Vector3d::Zero()), InputError);
  EXPECT_THROW(axis_error(AnatomicalAxis::tibia_rotation, Eigen::Vector3d(std::nan(""), 0, 1)), InputError);
}

}  // namespace
}  // namespace imualign
