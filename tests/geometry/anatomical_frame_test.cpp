#include "imualign/geometry/anatomical_frame.h"

#include "imualign/core/error.h"
#include "support/matchers.h"

namespace imualign {
namespace {

using testing::SeededRng;

// Frames are built from normalised cross products of ~0.1 m vectors: rounding only.
constexpr double kOrthoTol = 1e-12;
constexpr double kPositionTolM = 1e-12;

/// A specimen in a CT frame that is anatomical-aligned: x to the specimen's right, y anterior, z superior.
/// The medial condyle is on the right of a left leg.
Specimen aligned_specimen(Side side) {
  const double medial_x = side == Side::left ? 0.04 : -0.04;  // medial condyle +x (right) for a left leg
  Specimen s;
  s.side = side;
  s.femur.landmarks = {
      {"FHC", {-medial_x * 0.5, 0.01, 0.42}}, {"FMCC", {medial_x, 0.0, 0.0}}, {"FLCC", {-medial_x, 0.0, 0.0}}};
  s.tibia.landmarks = {{"TMCC", {medial_x, 0.0, -0.02}}, {"TLCC", {-medial_x, 0.0, -0.02}}, {"TAC", {0.0, 0.0, -0.40}}};
  return s;
}

void expect_proper_frame(const Eigen::Isometry3d& anat_from_ct) {
  const Eigen::Matrix3d r = anat_from_ct.linear();
  EXPECT_LT((r * r.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), kOrthoTol);
  EXPECT_NEAR(r.determinant(), 1.0, kOrthoTol);
}

TEST(AnatomicalFrame, RightHandedOrthonormalAndSideCorrect) {
  for (Side side : {Side::left, Side::right}) {
    SCOPED_TRACE(to_string(side));
    const Specimen s = aligned_specimen(side);
    const AnatomicalFrames f = anatomical_frames(s);
    expect_proper_frame(f.femur_anat_from_ct);
    expect_proper_frame(f.tibia_anat_from_ct);
    const Eigen::Matrix3d femur_rows = f.femur_anat_from_ct.linear();
    const Eigen::Matrix3d tibia_rows = f.tibia_anat_from_ct.linear();
    // I to the right (+x of this CT), J anterior (+y), K superior (+z) for either side.
    EXPECT_GT(femur_rows.row(0).x(), 0.99);
    EXPECT_GT(femur_rows.row(1).y(), 0.99);
    EXPECT_GT(femur_rows.row(2).z(), 0.99);
    EXPECT_GT(tibia_rows.row(0).x(), 0.99);
    EXPECT_GT(tibia_rows.row(1).y(), 0.99);
    EXPECT_GT(tibia_rows.row(2).z(), 0.99);
    // For a left leg the medial condyle lies at +I, for a right leg at -I.
    const Eigen::Vector3d medial_in_anat = f.femur_anat_from_ct * s.femur.landmark("FMCC");
    EXPECT_EQ(medial_in_anat.x() > 0.0, side == Side::left);
    // Origins at the condyle midpoints.
    EXPECT_LT((f.femur_anat_from_ct * Eigen::Vector3d(0, 0, 0)).norm(), kPositionTolM);
    EXPECT_LT((f.tibia_anat_from_ct * Eigen::Vector3d(0, 0, -0.02)).norm(), kPositionTolM);
    // FHC lies on the femur K axis (superior) in the I-K plane; TAC on -K of the tibia.
    const Eigen::Vector3d fhc = f.femur_anat_from_ct * s.femur.landmark("FHC");
    EXPECT_NEAR(fhc.y(), 0.0, kPositionTolM);
    EXPECT_NEAR(fhc.x(), 0.0, kPositionTolM);
    EXPECT_GT(fhc.z(), 0.4);
    const Eigen::Vector3d tac = f.tibia_anat_from_ct * s.tibia.landmark("TAC");
    EXPECT_LT(tac.head<2>().norm(), kPositionTolM);
    EXPECT_LT(tac.z(), -0.3);
  }
}

TEST(AnatomicalFrame, KIsExactlyTheLongAxisAndIIsOrthogonalisedCondyleLine) {
  // Femur with a head offset: K points exactly at FHC; I is the condyle line with its K component removed.
  Specimen s = aligned_specimen(Side::left);
  s.femur.landmarks[0].position_in_ct = {0.05, 0.03, 0.40};
  const Eigen::Isometry3d f = femur_anat_from_ct(s.femur, s.side);
  const Eigen::Vector3d k_expected = Eigen::Vector3d(0.05, 0.03, 0.40).normalized();
  EXPECT_LT((f.linear().row(2).transpose() - k_expected).norm(), kOrthoTol);
  const Eigen::Vector3d i_raw(1, 0, 0);
  const Eigen::Vector3d i_expected = (i_raw - i_raw.dot(k_expected) * k_expected).normalized();
  EXPECT_LT((f.linear().row(0).transpose() - i_expected).norm(), kOrthoTol);
}

TEST(AnatomicalFrame, FollowsARigidMotionOfTheCtFrame) {
  // Re-expressing every landmark in another CT frame (p' = M p) must give anat_from_ct' = anat_from_ct * M^-1.
  SeededRng rng(31);
  for (Side side : {Side::left, Side::right}) {
    const Specimen s = aligned_specimen(side);
    Eigen::Isometry3d m = Eigen::Isometry3d::Identity();
    m.linear() = rng.rotation().toRotationMatrix();
    m.translation() = Eigen::Vector3d(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    Specimen moved = s;
    for (auto* bone : {&moved.femur, &moved.tibia})
      for (auto& p : bone->landmarks) p.position_in_ct = m * p.position_in_ct;
    const AnatomicalFrames a = anatomical_frames(s);
    const AnatomicalFrames b = anatomical_frames(moved);
    EXPECT_LT(((b.femur_anat_from_ct * m).matrix() - a.femur_anat_from_ct.matrix()).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT(((b.tibia_anat_from_ct * m).matrix() - a.tibia_anat_from_ct.matrix()).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(AnatomicalFrame, MissingOrDegenerateLandmarksThrow) {
  Specimen s = aligned_specimen(Side::right);
  Specimen missing = s;
  missing.femur.landmarks.pop_back();
  EXPECT_THROW(anatomical_frames(missing), InputError);
  Specimen coincident = s;
  coincident.tibia.landmarks[1].position_in_ct = coincident.tibia.landmarks[0].position_in_ct;
  EXPECT_THROW(anatomical_frames(coincident), InputError);
  Specimen parallel = s;
  parallel.femur.landmarks[0].position_in_ct = {0.3, 0.0, 0.0};  // FHC on the condyle line
  EXPECT_THROW(anatomical_frames(parallel), InputError);
}

}  // namespace
}  // namespace imualign
