// Knee angles of a marker study (pipeline/knee_angles.h): the optical Grood & Suntay angles against the phantom's
// true knee angles, the IMU-only flexion against the optical one, and marker gaps leaving the optical angles empty.
#include "imualign/pipeline/knee_angles.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "imualign/geometry/cluster_tracking.h"
#include "imualign/geometry/rotation.h"
#include "imualign/simulation/phantom.h"

namespace imualign {
namespace {

/// Noise-free markers and CT landmarks: the cluster fits and the anatomical frames are exact to rounding, so the
/// optical angles are the true ones to ~1e-12 rad; 1e-6 deg leaves room for the atan2/asin near their branch.
constexpr double kExactAngleDeg = 1e-6;
/// The target for the IMU-only flexion angle (RMSE after removing a constant, 30 s trial).
constexpr double kFlexionRmseDeg = 2.0;
/// A pure hinge: the IMU-only flexion is the optical flexion plus a constant, so |r| is 1 up to the heading
/// filter's start-up and the residual above (RMSE <= 2 deg on a 40-110 deg range gives r > 0.99).
constexpr double kMinCorrelation = 0.99;

PhantomConfig noise_free_paper(Side side) {
  PhantomConfig c = phantom_preset("paper");
  c.side = side;
  PhantomNoise& n = c.noise;
  n.gyro_noise_density_rad_s_sqrt_hz = n.gyro_bias_max_rad_s = 0.0;
  n.acc_noise_density_m_s2_sqrt_hz = n.acc_bias_max_m_s2 = 0.0;
  n.marker_noise_m = n.gap_rate_per_s = 0.0;
  n.ct_landmark_noise_m = n.ct_marker_noise_m = 0.0;
  // The knee's kinematic chain turns about the mechanical axes; with them on the anatomical ones, its angles are
  // the Grood & Suntay angles of the anatomical frames.
  KneeKinematics& k = c.knee;
  k.femur_transverse_offset_deg = k.femur_frontal_offset_deg = 0.0;
  k.tibia_sagittal_offset_deg = k.tibia_frontal_offset_deg = 0.0;
  return c;
}

struct Tracked {
  ClusterTrack femur, tibia;
};
Tracked track(const Study& study, const Trial& trial) {
  return {track_cluster(trial.markers, study.specimen.femur.cluster),
          track_cluster(trial.markers, study.specimen.tibia.cluster)};
}

TEST(KneeAngles, OpticalGroodSuntayAnglesAreThePhantomsTrueAngles) {
  constexpr std::uint64_t kSeed = 7;
  for (Side side : {Side::left, Side::right}) {
    const PhantomConfig config = noise_free_paper(side);
    const PhantomSpecimenModel specimen = phantom_specimen(config, kSeed);
    // The mixed-plane, mixed-excitation trial with the large RoM: flexion, ab/adduction and axial rotation all move.
    const auto wanted = [](const TrialInfo& t) { return t.plane == MovementPlane::mixed && t.excitation == Excitation::mixed && t.rom_deg > 100.0; };
    const PhantomStudy phantom = simulate_phantom(config, kSeed, wanted);
    ASSERT_FALSE(phantom.study.trials.empty());
    const Trial& trial = phantom.study.trials.front();
    int index = 0;
    const std::vector<TrialInfo> design = phantom_trial_design(config);
    while (design[static_cast<std::size_t>(index)].id != trial.info.id) ++index;
    const PhantomTrialMotion motion = phantom_trial_motion(config, specimen, kSeed, index);
    const Tracked t = track(phantom.study, trial);
    const OpticalKneeAngles a =
        optical_knee_angles(t.femur.lab_from_ct_rotation, t.femur.valid, t.tibia.lab_from_ct_rotation, t.tibia.valid,
                            anatomical_frames(phantom.study.specimen), side);
    double range_add = 0.0, range_rot = 0.0;
    for (std::size_t k = 0; k < a.flexion_deg.size(); k += 7) {
      const KneeAngles truth = motion.evaluate(trial.imu_femur.time_s[static_cast<Eigen::Index>(k)]).knee;
      ASSERT_TRUE(std::isfinite(a.flexion_deg[k])) << k;
      EXPECT_NEAR(a.flexion_deg[k], deg_from_rad(truth.flexion.v), kExactAngleDeg) << k;
      EXPECT_NEAR(a.adduction_deg[k], deg_from_rad(truth.adduction.v), kExactAngleDeg) << k;
      EXPECT_NEAR(a.internal_rotation_deg[k], deg_from_rad(truth.internal_rotation.v), kExactAngleDeg) << k;
      range_add = std::max(range_add, std::abs(deg_from_rad(truth.adduction.v)));
      range_rot = std::max(range_rot, std::abs(deg_from_rad(truth.internal_rotation.v)));
    }
    // The secondary angles moved, so their signs were checked, not only zeros.
    EXPECT_GT(range_add, 1.0);
    EXPECT_GT(range_rot, 1.0);
  }
}

TEST(KneeAngles, ImuOnlyFlexionAgainstOpticalOnAPhantomHinge) {
  const PhantomConfig config = phantom_preset("hinge");
  constexpr std::uint64_t kSeed = 4;
  const PhantomStudy phantom = simulate_phantom(config, kSeed);
  const AnatomicalFrames frames = anatomical_frames(phantom.study.specimen);
  for (std::size_t index : {std::size_t{0}, std::size_t{13}}) {
    const Trial& trial = phantom.study.trials[index];
    const Tracked t = track(phantom.study, trial);
    const TrialKneeAngles r =
        trial_knee_angles(trial, t.femur.lab_from_ct_rotation, t.femur.valid, t.tibia.lab_from_ct_rotation,
                          t.tibia.valid, frames, phantom.study.specimen.side, phantom.study.sample_rate_hz);
    EXPECT_TRUE(r.imu_note.empty()) << r.imu_note;
    EXPECT_GT(r.as_produced.samples, 2900) << trial.info.id;
    EXPECT_LT(r.sign_corrected.rmse_deg, kFlexionRmseDeg) << trial.info.id;
    EXPECT_GT(r.sign_corrected.correlation, kMinCorrelation) << trial.info.id;
    // The metrics as produced differ from the corrected ones only by the sign.
    EXPECT_NEAR(std::abs(r.as_produced.correlation), r.sign_corrected.correlation, 1e-12);
    EXPECT_EQ(r.sign_agrees, r.as_produced.correlation > 0.0);
    EXPECT_EQ(r.sign_corrected_sign, r.sign_agrees ? 1 : -1);
    RecordProperty("rmse_deg_" + trial.info.id, std::to_string(r.sign_corrected.rmse_deg));
    RecordProperty("correlation_" + trial.info.id, std::to_string(r.sign_corrected.correlation));
    RecordProperty("sign_agrees_" + trial.info.id, r.sign_agrees ? "1" : "0");
    std::printf("%s: rmse %.3f deg, r %.5f, offset %.2f deg, sign_agrees %d (as produced r %.5f)\n",
                trial.info.id.c_str(), r.sign_corrected.rmse_deg, r.sign_corrected.correlation,
                r.sign_corrected.offset_deg, r.sign_agrees ? 1 : 0, r.as_produced.correlation);
  }
}

TEST(KneeAngles, MarkerGapsLeaveTheOpticalAnglesEmpty) {
  const PhantomStudy phantom = simulate_phantom(phantom_preset("hinge"), 4, [](const TrialInfo& t) {
    return t.id == "T01";
  });
  Trial trial = phantom.study.trials.front();
  // Every femur marker lost for 50 samples: longer than the tracker bridges, so the femur pose is invalid there.
  constexpr Eigen::Index kGapStart = 1000, kGapLength = 50;
  for (const NamedPoint& m : phantom.study.specimen.femur.cluster) {
    const int i = trial.markers.index_of(m.name);
    ASSERT_GE(i, 0);
    trial.markers.positions_in_lab[static_cast<std::size_t>(i)]
        .middleRows(kGapStart, kGapLength)
        .setConstant(std::numeric_limits<double>::quiet_NaN());
  }
  const Tracked t = track(phantom.study, trial);
  const TrialKneeAngles r =
      trial_knee_angles(trial, t.femur.lab_from_ct_rotation, t.femur.valid, t.tibia.lab_from_ct_rotation,
                        t.tibia.valid, anatomical_frames(phantom.study.specimen), phantom.study.specimen.side,
                        phantom.study.sample_rate_hz);
  for (Eigen::Index k = kGapStart; k < kGapStart + kGapLength; ++k) {
    const auto u = static_cast<std::size_t>(k);
    EXPECT_FALSE(std::isfinite(r.optical.flexion_deg[u])) << k;
    EXPECT_FALSE(std::isfinite(r.optical.internal_rotation_deg[u])) << k;
    EXPECT_FALSE(std::isfinite(r.optical.adduction_deg[u])) << k;
  }
  EXPECT_TRUE(std::isfinite(r.optical.flexion_deg[static_cast<std::size_t>(kGapStart - 1)]));
  // The IMU-only flexion does not need the markers; the comparison leaves the gap out.
  EXPECT_TRUE(std::isfinite(r.imu_flexion_deg[static_cast<std::size_t>(kGapStart + 10)]));
  EXPECT_LE(r.as_produced.samples, static_cast<int>(r.time_s.size()) - kGapLength);
}

TEST(KneeAngles, WindowsTooShortForTheImuOnlyPathLeaveOnlyTheOpticalAngles) {
  const PhantomStudy phantom = simulate_phantom(phantom_preset("hinge"), 4, [](const TrialInfo& t) {
    return t.id == "T01";
  });
  const Trial& trial = phantom.study.trials.front();
  const Tracked t = track(phantom.study, trial);
  KneeAngleOptions options;
  options.window_length = 5;  // a study may have such windows; the IMU-only path needs 10 samples
  const TrialKneeAngles r =
      trial_knee_angles(trial, t.femur.lab_from_ct_rotation, t.femur.valid, t.tibia.lab_from_ct_rotation,
                        t.tibia.valid, anatomical_frames(phantom.study.specimen), phantom.study.specimen.side,
                        phantom.study.sample_rate_hz, options);
  EXPECT_FALSE(r.imu_note.empty());
  EXPECT_FALSE(std::isfinite(r.imu_flexion_deg[100]));
  EXPECT_TRUE(std::isfinite(r.optical.flexion_deg[100]));
  EXPECT_EQ(r.as_produced.samples, 0);
  EXPECT_FALSE(r.sign_agrees);
}

TEST(KneeAngles, CompareAnglesRemovesTheOffset) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<double> reference = {0.0, 10.0, 20.0, 30.0, nan, 40.0};
  const std::vector<double> estimate = {5.0, 15.0, 25.0, 35.0, 99.0, nan};
  const AngleComparison c = compare_angles(estimate, reference);
  EXPECT_EQ(c.samples, 4);
  EXPECT_NEAR(c.offset_deg, 5.0, 1e-12);
  EXPECT_NEAR(c.rmse_deg, 0.0, 1e-12);
  EXPECT_NEAR(c.correlation, 1.0, 1e-12);
  const std::vector<double> negated = {-5.0, -15.0, -25.0, -35.0, 99.0, nan};
  EXPECT_NEAR(compare_angles(negated, reference).correlation, -1.0, 1e-12);
  EXPECT_EQ(compare_angles({nan, 1.0}, {1.0, nan}).samples, 0);
  EXPECT_FALSE(std::isfinite(compare_angles({nan, 1.0}, {1.0, nan}).rmse_deg));
  EXPECT_THROW(compare_angles({1.0}, {1.0, 2.0}), std::invalid_argument);
}

}  // namespace
}  // namespace imualign
