// The digital cadaver phantom against its own analytic model and the physics it claims.
#include "imualign/simulation/phantom.h"

#include <cmath>
#include <cstring>

#include "imualign/core/error.h"
#include "imualign/geometry/anatomical_frame.h"
#include "imualign/geometry/rotation.h"
#include "support/matchers.h"

namespace imualign {
namespace {

// Central difference with h = 1e-4 s: truncation h^2/6 |omega'''| (~1e-8 * 1e3) plus rounding 1e-16 / h.
constexpr double kGyroDerivativeTolRadS = 2e-5;
constexpr double kRateStepS = 1e-4;
// Second central difference with h = 1e-3 s: truncation h^2/12 |p''''| (~1e-7 * 1e3) plus rounding 4e-16 / h^2.
constexpr double kAccDerivativeTolMS2 = 2e-3;
constexpr double kAccStepS = 1e-3;
// Exactness of composed rotations and transforms: a few ulps of the unit-sized quantities.
constexpr double kExactTol = 1e-9;
// The paper's bands for "slow" (0.73/0.62 rad/s) and "fast" (1.55/1.51 rad/s), per sensor.
constexpr double kSlowMin = 0.5, kSlowMax = 0.9, kFastMin = 1.2, kFastMax = 1.8;
// "Flexion covers the requested range within a few degrees": band-limited jitter of 0.5 deg RMS on top.
constexpr double kRomTolDeg = 4.0;
// Mean of 50 rest samples: bias (<= 0.02 m/s^2 per axis, |.| <= 0.035) plus 4 sigma of noise (0.0196/sqrt(50)).
constexpr double kRestAccTolMS2 = 0.035 + 4.0 * 0.0196 / 7.07;
// Sample standard deviation of ~9000 Gaussian values is within 3 % of the true one (about 4 standard errors).
constexpr double kNoiseSdRelTol = 0.03;

Eigen::Vector3d body_rate_by_difference(const PhantomTrialMotion& m, double t, bool femur) {
  const auto pose = [&](double tt) {
    const PhantomState s = m.evaluate(tt);
    return Eigen::Quaterniond(femur ? s.femur_sensor.lab_from_body : s.tibia_sensor.lab_from_body);
  };
  return rotation_vector_from_quaternion(pose(t - kRateStepS).conjugate() * pose(t + kRateStepS)) / (2.0 * kRateStepS);
}

TEST(Phantom, GyroscopeIsTheDerivativeOfTheOrientationTrajectory) {
  const PhantomConfig config = phantom_preset("paper");
  const PhantomSpecimenModel specimen = phantom_specimen(config, 11);
  testing::SeededRng rng(3);
  for (int index : {0, 5, 10, 16}) {  // vertical slow, vertical mixed, horizontal mixed, mixed mixed
    const PhantomTrialMotion motion = phantom_trial_motion(config, specimen, 11, index);
    for (int k = 0; k < 40; ++k) {
      const double t = rng.uniform(0.2, 29.8);  // rest, ramp and motion alike
      const PhantomState s = motion.evaluate(t);
      EXPECT_LT((s.femur_sensor.omega_in_body - body_rate_by_difference(motion, t, true)).norm(),
                kGyroDerivativeTolRadS)
          << "trial " << index << " t " << t;
      EXPECT_LT((s.tibia_sensor.omega_in_body - body_rate_by_difference(motion, t, false)).norm(),
                kGyroDerivativeTolRadS)
          << "trial " << index << " t " << t;
    }
  }
}

TEST(Phantom, AccelerometerIsTheSpecificForceOfThePositionTrajectory) {
  const PhantomConfig config = phantom_preset("paper");
  const PhantomSpecimenModel specimen = phantom_specimen(config, 12);
  testing::SeededRng rng(4);
  for (int index : {1, 9, 17}) {
    const PhantomTrialMotion motion = phantom_trial_motion(config, specimen, 12, index);
    for (int k = 0; k < 30; ++k) {
      const double t = rng.uniform(0.2, 29.8);
      const PhantomState s = motion.evaluate(t);
      for (bool femur : {true, false}) {
        const auto position = [&](double tt) {
          const PhantomState x = motion.evaluate(tt);
          return femur ? x.femur_sensor.position_in_lab : x.tibia_sensor.position_in_lab;
        };
        const Eigen::Vector3d acc =
            (position(t + kAccStepS) - 2.0 * position(t) + position(t - kAccStepS)) / (kAccStepS * kAccStepS);
        const BodyState& b = femur ? s.femur_sensor : s.tibia_sensor;
        const Eigen::Vector3d expected = b.lab_from_body.transpose() * (acc - kGravityInLab);
        EXPECT_LT((b.specific_force_in_body - expected).norm(), kAccDerivativeTolMS2) << "t " << t;
      }
    }
  }
}

TEST(Phantom, AccelerometerAtRestReadsGravity) {
  const PhantomConfig config = phantom_preset("paper");
  const PhantomStudy study = simulate_phantom(config, 5);
  const PhantomSpecimenModel specimen = phantom_specimen(config, 5);
  const int rest_samples = static_cast<int>(config.excitation.rest_s * config.sample_rate_hz);
  ASSERT_GE(rest_samples, 50);
  for (int index : {0, 8, 13}) {
    const PhantomTrialMotion motion = phantom_trial_motion(config, specimen, 5, index);
    const Trial& trial = study.study.trials[index];
    const PhantomTrialTruth& truth = study.truth.trials[index];
    const PhantomState s = motion.evaluate(0.25);
    for (bool femur : {true, false}) {
      const BodyState& b = femur ? s.femur_sensor : s.tibia_sensor;
      const Eigen::Vector3d up_in_body = b.lab_from_body.transpose() * Eigen::Vector3d::UnitZ();
      EXPECT_NEAR(b.specific_force_in_body.norm(), 9.81, kExactTol);
      EXPECT_LT((b.specific_force_in_body - 9.81 * up_in_body).norm(), kExactTol);
      EXPECT_LT(b.omega_in_body.norm(), kExactTol);
      const ImuRecording& imu = femur ? trial.imu_femur : trial.imu_tibia;
      const Eigen::Vector3d mean_acc = imu.acc_m_s2.topRows(rest_samples).colwise().mean().transpose();
      EXPECT_LT((mean_acc - 9.81 * up_in_body).norm(), kRestAccTolMS2);
      // At rest the gyroscope reads its bias.
      const Eigen::Vector3d mean_gyr = imu.gyr_rad_s.topRows(rest_samples).colwise().mean().transpose();
      const Eigen::Vector3d bias = femur ? truth.gyro_bias_femur_rad_s : truth.gyro_bias_tibia_rad_s;
      EXPECT_LT((mean_gyr - bias).norm(), 4.0 * 0.001745 / 7.07);  // 4 sigma of the mean of 50 samples
    }
  }
}

TEST(Phantom, RatesAndRangeOfMotionMeetTheProtocol) {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    SCOPED_TRACE(seed);
    const PhantomStudy study = simulate_phantom(phantom_preset("paper"), seed);
    ASSERT_EQ(study.truth.trials.size(), 18u);
    for (const PhantomTrialTruth& t : study.truth.trials) {
      SCOPED_TRACE(t.info.id);
      for (double rate : {t.mean_rate_femur_rad_s, t.mean_rate_tibia_rad_s}) {
        switch (t.info.excitation) {
          case Excitation::slow:
            EXPECT_GE(rate, kSlowMin);
            EXPECT_LE(rate, kSlowMax);
            break;
          case Excitation::fast:
            EXPECT_GE(rate, kFastMin);
            EXPECT_LE(rate, kFastMax);
            break;
          case Excitation::mixed:  // a time-mix of the two levels
            EXPECT_GT(rate, kSlowMin);
            EXPECT_LT(rate, kFastMax);
            break;
        }
      }
      EXPECT_NEAR(t.flexion_range_deg, t.info.rom_deg, kRomTolDeg);
      EXPECT_GT(t.flexion_min_deg, 0.0);
    }
  }
}

TEST(Phantom, MovementPlanesOrientTheFlexionAxis) {
  // Femur flexion axis in the lab: horizontal for vertical-plane trials, vertical for horizontal-plane trials,
  // and turning between the two for mixed.
  const PhantomConfig config = phantom_preset("hinge");
  const PhantomSpecimenModel specimen = phantom_specimen(config, 9);
  const std::vector<TrialInfo> design = phantom_trial_design(config);
  const Eigen::Vector3d axis_in_anat = specimen.femur.anat_from_mech.col(0);
  for (std::size_t i = 0; i < design.size(); ++i) {
    const PhantomTrialMotion motion = phantom_trial_motion(config, specimen, 9, static_cast<int>(i));
    double min_vertical = 1.0, max_vertical = 0.0;
    for (int k = 0; k < 300; ++k) {
      const PhantomState s = motion.evaluate(0.1 * k);
      const Eigen::Vector3d axis_in_lab =
          s.lab_from_femur_ct.linear() * specimen.femur.ct_from_anat.linear() * axis_in_anat;
      const double vertical = std::abs(axis_in_lab.z());
      min_vertical = std::min(min_vertical, vertical);
      max_vertical = std::max(max_vertical, vertical);
    }
    // Out-of-plane hip motion (2.5 deg RMS each) and the plane tilt (<= 3 deg) stay below ~12 deg.
    constexpr double kSin12 = 0.21;
    switch (design[i].plane) {
      case MovementPlane::vertical:
        EXPECT_LT(max_vertical, kSin12) << design[i].id;
        break;
      case MovementPlane::horizontal:
        EXPECT_GT(min_vertical, std::cos(rad_from_deg(12.0))) << design[i].id;
        break;
      case MovementPlane::mixed:
        EXPECT_LT(min_vertical, kSin12) << design[i].id;
        EXPECT_GT(max_vertical, std::cos(rad_from_deg(12.0))) << design[i].id;
        break;
    }
  }
}

TEST(Phantom, RecordedSignalsAreTheModelPlusStatedNoise) {
  const PhantomConfig hinge = phantom_preset("hinge");
  const PhantomStudy exact = simulate_phantom(hinge, 21);
  const PhantomSpecimenModel specimen = phantom_specimen(hinge, 21);
  const PhantomTrialMotion motion = phantom_trial_motion(hinge, specimen, 21, 4);
  const Trial& trial = exact.study.trials[4];
  for (int i = 0; i < 3000; i += 97) {
    const PhantomState s = motion.evaluate(trial.imu_femur.time_s[i]);
    EXPECT_EQ(Eigen::Vector3d(trial.imu_femur.gyr_rad_s.row(i)), s.femur_sensor.omega_in_body);
    EXPECT_EQ(Eigen::Vector3d(trial.imu_tibia.acc_m_s2.row(i)), s.tibia_sensor.specific_force_in_body);
    const Eigen::Vector3d marker = s.lab_from_tibia_ct * exact.truth.tibia.cluster_noise_free[1].position_in_ct;
    const int column = trial.markers.index_of(exact.truth.tibia.cluster_noise_free[1].name);
    ASSERT_GE(column, 0);
    EXPECT_LT((Eigen::Vector3d(trial.markers.positions_in_lab[column].row(i)) - marker).norm(), kExactTol);
  }

  const PhantomConfig paper = phantom_preset("paper");
  const PhantomStudy noisy = simulate_phantom(paper, 21);
  const PhantomSpecimenModel paper_specimen = phantom_specimen(paper, 21);
  const PhantomTrialMotion paper_motion = phantom_trial_motion(paper, paper_specimen, 21, 4);
  const Trial& nt = noisy.study.trials[4];
  const PhantomTrialTruth& truth = noisy.truth.trials[4];
  Eigen::ArrayXd gyro_err(9000), acc_err(9000);
  for (int i = 0; i < 3000; ++i) {
    const PhantomState s = paper_motion.evaluate(nt.imu_femur.time_s[i]);
    const Eigen::Vector3d g =
        nt.imu_femur.gyr_rad_s.row(i).transpose() - s.femur_sensor.omega_in_body - truth.gyro_bias_femur_rad_s;
    const Eigen::Vector3d a =
        nt.imu_femur.acc_m_s2.row(i).transpose() - s.femur_sensor.specific_force_in_body - truth.acc_bias_femur_m_s2;
    gyro_err.segment<3>(3 * i) = g.array();
    acc_err.segment<3>(3 * i) = a.array();
  }
  const auto sd = [](const Eigen::ArrayXd& x) { return std::sqrt((x - x.mean()).square().sum() / (x.size() - 1)); };
  const double fs = paper.sample_rate_hz;
  EXPECT_NEAR(sd(gyro_err), paper.noise.gyro_noise_density_rad_s_sqrt_hz * std::sqrt(fs),
              kNoiseSdRelTol * paper.noise.gyro_noise_density_rad_s_sqrt_hz * std::sqrt(fs));
  EXPECT_NEAR(sd(acc_err), paper.noise.acc_noise_density_m_s2_sqrt_hz * std::sqrt(fs),
              kNoiseSdRelTol * paper.noise.acc_noise_density_m_s2_sqrt_hz * std::sqrt(fs));
  EXPECT_LE(truth.gyro_bias_femur_rad_s.cwiseAbs().maxCoeff(), paper.noise.gyro_bias_max_rad_s);
  EXPECT_GT(truth.gyro_bias_femur_rad_s.norm(), 0.0);

  // Gaps: NaN rows, short, counted in the truth; none in the hinge preset.
  int nan_rows = 0;
  for (const Series3& p : nt.markers.positions_in_lab)
    for (Eigen::Index i = 0; i < p.rows(); ++i) nan_rows += std::isnan(p(i, 0)) ? 1 : 0;
  EXPECT_EQ(nan_rows, truth.gap_samples);
  EXPECT_GT(truth.gap_count, 0);
  EXPECT_LE(truth.gap_samples, truth.gap_count * paper.noise.gap_max_samples);
  for (const Series3& p : trial.markers.positions_in_lab) EXPECT_TRUE(p.allFinite());
}

bool bitwise_equal(const double* a, const double* b, Eigen::Index n) {
  return std::memcmp(a, b, static_cast<std::size_t>(n) * sizeof(double)) == 0;
}

TEST(Phantom, SameSeedGivesBitIdenticalStudies) {
  const PhantomConfig config = phantom_preset("paper");
  const PhantomStudy a = simulate_phantom(config, 42);
  const PhantomStudy b = simulate_phantom(config, 42);
  const PhantomStudy c = simulate_phantom(config, 43);
  ASSERT_EQ(a.study.trials.size(), b.study.trials.size());
  bool differs_from_other_seed = false;
  for (std::size_t i = 0; i < a.study.trials.size(); ++i) {
    const Trial& x = a.study.trials[i];
    const Trial& y = b.study.trials[i];
    EXPECT_TRUE(
        bitwise_equal(x.imu_femur.gyr_rad_s.data(), y.imu_femur.gyr_rad_s.data(), x.imu_femur.gyr_rad_s.size()));
    EXPECT_TRUE(bitwise_equal(x.imu_femur.acc_m_s2.data(), y.imu_femur.acc_m_s2.data(), x.imu_femur.acc_m_s2.size()));
    EXPECT_TRUE(
        bitwise_equal(x.imu_tibia.gyr_rad_s.data(), y.imu_tibia.gyr_rad_s.data(), x.imu_tibia.gyr_rad_s.size()));
    EXPECT_TRUE(bitwise_equal(x.imu_tibia.acc_m_s2.data(), y.imu_tibia.acc_m_s2.data(), x.imu_tibia.acc_m_s2.size()));
    ASSERT_EQ(x.markers.names, y.markers.names);
    for (std::size_t m = 0; m < x.markers.positions_in_lab.size(); ++m)
      EXPECT_TRUE(bitwise_equal(x.markers.positions_in_lab[m].data(), y.markers.positions_in_lab[m].data(),
                                x.markers.positions_in_lab[m].size()));
    differs_from_other_seed = differs_from_other_seed ||
                              !bitwise_equal(x.imu_femur.gyr_rad_s.data(), c.study.trials[i].imu_femur.gyr_rad_s.data(),
                                             x.imu_femur.gyr_rad_s.size());
  }
  for (std::size_t k = 0; k < a.study.specimen.femur.landmarks.size(); ++k)
    EXPECT_EQ(a.study.specimen.femur.landmarks[k].position_in_ct, b.study.specimen.femur.landmarks[k].position_in_ct);
  EXPECT_TRUE(differs_from_other_seed);
}

TEST(Phantom, ASelectionOfTrialsIsBitIdenticalToThoseTrialsOfTheWholeStudy) {
  // What sweeps rely on to simulate only the trials a unit needs.
  const PhantomConfig config = phantom_preset("paper");
  const PhantomStudy whole = simulate_phantom(config, 7);
  const PhantomStudy some = simulate_phantom(config, 7, [](const TrialInfo& t) {
    return t.plane == MovementPlane::horizontal || t.id == "T02";
  });
  std::vector<const Trial*> expected;
  for (const Trial& t : whole.study.trials)
    if (t.info.plane == MovementPlane::horizontal || t.info.id == "T02") expected.push_back(&t);
  ASSERT_EQ(some.study.trials.size(), expected.size());
  ASSERT_EQ(some.truth.trials.size(), expected.size());
  ASSERT_EQ(expected.size(), 7u);  // T02 and the 6 horizontal trials
  for (std::size_t i = 0; i < expected.size(); ++i) {
    const Trial& x = some.study.trials[i];
    const Trial& y = *expected[i];
    EXPECT_EQ(x.info.id, y.info.id);
    ASSERT_EQ(x.imu_femur.gyr_rad_s.size(), y.imu_femur.gyr_rad_s.size());
    EXPECT_TRUE(
        bitwise_equal(x.imu_femur.gyr_rad_s.data(), y.imu_femur.gyr_rad_s.data(), x.imu_femur.gyr_rad_s.size()));
    EXPECT_TRUE(bitwise_equal(x.imu_tibia.acc_m_s2.data(), y.imu_tibia.acc_m_s2.data(), x.imu_tibia.acc_m_s2.size()));
    for (std::size_t m = 0; m < x.markers.positions_in_lab.size(); ++m)
      EXPECT_TRUE(bitwise_equal(x.markers.positions_in_lab[m].data(), y.markers.positions_in_lab[m].data(),
                                x.markers.positions_in_lab[m].size()));
  }
  for (std::size_t k = 0; k < whole.study.specimen.tibia.cluster.size(); ++k)
    EXPECT_EQ(some.study.specimen.tibia.cluster[k].position_in_ct, whole.study.specimen.tibia.cluster[k].position_in_ct);
}

PlaneAngles planes_of(const Eigen::Vector3d& v, Bone bone) {
  if (bone == Bone::femur) return {deg_from_rad(std::atan2(v.y(), v.x())), deg_from_rad(std::atan2(v.z(), v.x()))};
  return {deg_from_rad(std::atan2(v.y(), v.z())), deg_from_rad(std::atan2(v.x(), v.z()))};
}

TEST(Phantom, OffsetPresetPutsTheOffsetsInTheTruthWithTheirSigns) {
  const PhantomConfig config = phantom_preset("offset");
  const PhantomStudy study = simulate_phantom(config, 1);
  const PhantomTruth& truth = study.truth;
  constexpr double kAngleTolDeg = 1e-9;  // exact geometry, rounding only
  EXPECT_NEAR(truth.femur.plane_errors_written.first_deg, 3.0, kAngleTolDeg);
  EXPECT_NEAR(truth.femur.plane_errors_written.second_deg, -4.0, kAngleTolDeg);
  EXPECT_NEAR(truth.tibia.plane_errors_written.first_deg, 2.0, kAngleTolDeg);
  EXPECT_NEAR(truth.tibia.plane_errors_written.second_deg, -3.0, kAngleTolDeg);

  // What the pipeline does with a perfect estimate: frames from the written specimen, the true ct_from_sensor.
  const AnatomicalFrames frames = anatomical_frames(study.study.specimen);
  const Eigen::Vector3d femur_axis =
      frames.femur_anat_from_ct.linear() * (truth.femur.ct_from_sensor * truth.femur.axis_in_sensor);
  const PlaneAngles femur = planes_of(femur_axis, Bone::femur);
  EXPECT_NEAR(femur.first_deg, 3.0, kAngleTolDeg);
  EXPECT_NEAR(femur.second_deg, -4.0, kAngleTolDeg);
  const Eigen::Vector3d tibia_axis =
      frames.tibia_anat_from_ct.linear() * (truth.tibia.ct_from_sensor * truth.tibia.axis_in_sensor);
  const PlaneAngles tibia = planes_of(tibia_axis, Bone::tibia);
  EXPECT_NEAR(tibia.first_deg, 2.0, kAngleTolDeg);
  EXPECT_NEAR(tibia.second_deg, -3.0, kAngleTolDeg);

  // And the data move about that axis: the relative angular velocity of a pure hinge lies along the femur
  // flexion axis in the femur sensor frame (the quantity the hinge models estimate).
  const PhantomSpecimenModel specimen = phantom_specimen(config, 1);
  const PhantomTrialMotion motion = phantom_trial_motion(config, specimen, 1, 16);
  for (int k = 0; k < 50; ++k) {
    const PhantomState s = motion.evaluate(2.0 + 0.5 * k);
    const Eigen::Vector3d relative_in_femur_sensor =
        s.femur_sensor.lab_from_body.transpose() * (s.tibia_sensor.lab_from_body * s.tibia_sensor.omega_in_body -
                                                    s.femur_sensor.lab_from_body * s.femur_sensor.omega_in_body);
    if (relative_in_femur_sensor.norm() < 0.05) continue;
    EXPECT_LT(axis_angle_deg(relative_in_femur_sensor, truth.femur.axis_in_sensor), 1e-7);
  }
}

TEST(Phantom, PaperPresetTruthAgainstNoiseFreeAndWrittenLandmarks) {
  const PhantomConfig config = phantom_preset("paper");
  const PhantomStudy study = simulate_phantom(config, 1);
  const PhantomTruth& truth = study.truth;
  constexpr double kAngleTolDeg = 1e-9;
  EXPECT_NEAR(truth.femur.plane_errors_noise_free.first_deg, config.knee.femur_transverse_offset_deg, kAngleTolDeg);
  EXPECT_NEAR(truth.femur.plane_errors_noise_free.second_deg, config.knee.femur_frontal_offset_deg, kAngleTolDeg);
  EXPECT_NEAR(truth.tibia.plane_errors_noise_free.first_deg, config.knee.tibia_sagittal_offset_deg, kAngleTolDeg);
  EXPECT_NEAR(truth.tibia.plane_errors_noise_free.second_deg, config.knee.tibia_frontal_offset_deg, kAngleTolDeg);
  // CT landmark noise of 0.75 mm on a ~45 mm condyle line tilts the written frame by ~1-2 deg, not more than 5.
  constexpr double kLandmarkTiltMaxDeg = 5.0;
  const double tilt =
      rotation_angle_between_deg(truth.femur.anat_from_sensor_written, truth.femur.anat_from_sensor_noise_free);
  EXPECT_GT(tilt, 0.0);
  EXPECT_LT(tilt, kLandmarkTiltMaxDeg);
  // Written truth is the frame of the written landmarks.
  const AnatomicalFrames frames = anatomical_frames(study.study.specimen);
  EXPECT_THAT(Eigen::Quaterniond(frames.femur_anat_from_ct.linear()) * truth.femur.ct_from_sensor,
              testing::RotationNearDeg(truth.femur.anat_from_sensor_written, 1e-9));
  EXPECT_THAT(Eigen::Quaterniond(frames.tibia_anat_from_ct.linear()) * truth.tibia.ct_from_sensor,
              testing::RotationNearDeg(truth.tibia.anat_from_sensor_written, 1e-9));
  // ct_from_sensor is the rotation from the sensor to the tracked CT (cluster) frame at every instant.
  const PhantomSpecimenModel specimen = phantom_specimen(config, 1);
  const PhantomTrialMotion motion = phantom_trial_motion(config, specimen, 1, 3);
  const PhantomState s = motion.evaluate(12.3);
  EXPECT_THAT(Eigen::Quaterniond(s.lab_from_femur_ct.linear()) * truth.femur.ct_from_sensor,
              testing::RotationNearDeg(Eigen::Quaterniond(s.femur_sensor.lab_from_body), 1e-9));
  EXPECT_THAT(Eigen::Quaterniond(s.lab_from_tibia_ct.linear()) * truth.tibia.ct_from_sensor,
              testing::RotationNearDeg(Eigen::Quaterniond(s.tibia_sensor.lab_from_body), 1e-9));
  EXPECT_LT((s.lab_from_tibia_ct * truth.tibia.sensor_position_in_ct - s.tibia_sensor.position_in_lab).norm(),
            kExactTol);
}

TEST(Phantom, SpecimenGeometryMatchesTheDesign) {
  const PhantomConfig config = phantom_preset("hinge");
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const PhantomStudy study = simulate_phantom(config, seed);
    const Specimen& sp = study.study.specimen;
    const Eigen::Vector3d femur_origin = 0.5 * (sp.femur.landmark("FMCC") + sp.femur.landmark("FLCC"));
    const double femur_length = (sp.femur.landmark("FHC") - femur_origin).norm();
    EXPECT_GE(femur_length, 0.40);
    EXPECT_LE(femur_length, 0.44);
    const Eigen::Vector3d tibia_origin = 0.5 * (sp.tibia.landmark("TMCC") + sp.tibia.landmark("TLCC"));
    const double tibia_length = (tibia_origin - sp.tibia.landmark("TAC")).norm();
    EXPECT_GE(tibia_length, 0.36);
    EXPECT_LE(tibia_length, 0.40);
    EXPECT_EQ(sp.femur.cluster.size(), 3u);
    // Knee scanned at a small flexion: the angle between the femur and tibia long axes (pure hinge here).
    const AnatomicalFrames frames = anatomical_frames(sp);
    const double scan_angle = direction_angle_deg(frames.femur_anat_from_ct.linear().row(2).transpose(),
                                                  frames.tibia_anat_from_ct.linear().row(2).transpose());
    EXPECT_NEAR(scan_angle, study.truth.ct_flexion_deg, 1e-9);
    EXPECT_GE(study.truth.ct_flexion_deg, 3.0);
    EXPECT_LE(study.truth.ct_flexion_deg, 10.0);
  }
}

TEST(Phantom, LeftAndRightLegsAreAnatomicallyCorrect) {
  for (Side side : {Side::left, Side::right}) {
    SCOPED_TRACE(to_string(side));
    PhantomConfig config = phantom_preset("paper");
    config.side = side;
    config.geometry.markers_per_cluster = 4;
    const PhantomStudy study = simulate_phantom(config, 8);
    EXPECT_EQ(study.study.specimen.side, side);
    EXPECT_EQ(study.study.specimen.femur.cluster.size(), 4u);
    EXPECT_EQ(study.study.trials[0].markers.names.size(), 8u);
    // Medial condyles on the specimen's right (+I) for a left leg, on its left for a right leg.
    const double medial_x = side == Side::left ? 1.0 : -1.0;
    const AnatomicalFrames frames = anatomical_frames(study.study.specimen);
    EXPECT_GT(medial_x * (frames.femur_anat_from_ct * study.study.specimen.femur.landmark("FMCC")).x(), 0.0);
    EXPECT_GT(medial_x * (frames.tibia_anat_from_ct * study.study.specimen.tibia.landmark("TMCC")).x(), 0.0);
    EXPECT_NEAR(frames.femur_anat_from_ct.linear().determinant(), 1.0, kExactTol);

    // Clinical signs: internal rotation turns the tibia's anterior axis medially; adduction (varus) moves the
    // ankle medially; flexion moves the ankle posteriorly.
    PhantomConfig zero = phantom_preset("hinge");
    zero.side = side;
    const PhantomSpecimenModel specimen = phantom_specimen(zero, 8);
    const Eigen::Isometry3d internal = femur_anat_from_tibia_anat(specimen, 0.0, 0.0, rad_from_deg(10.0), 0.0);
    EXPECT_GT(medial_x * internal.linear().col(1).x(), 0.0);
    const Eigen::Isometry3d varus = femur_anat_from_tibia_anat(specimen, 0.0, rad_from_deg(5.0), 0.0, 0.0);
    EXPECT_GT(medial_x * (varus * Eigen::Vector3d(0.0, 0.0, -0.38)).x(), 0.0);
    const Eigen::Isometry3d flexed = femur_anat_from_tibia_anat(specimen, rad_from_deg(30.0), 0.0, 0.0, 0.0);
    EXPECT_LT((flexed * Eigen::Vector3d(0.0, 0.0, -0.38)).y(), -0.1);
    // Roll-back: the femur sits posteriorly on the tibia, i.e. the tibia origin moves anteriorly.
    const Eigen::Isometry3d rolled = femur_anat_from_tibia_anat(specimen, 0.0, 0.0, 0.0, 0.008);
    EXPECT_NEAR(rolled.translation().y(), 0.008, kExactTol);

    // Secondary kinematics of the paper preset are coupled to flexion with these signs.
    const PhantomSpecimenModel paper_specimen = phantom_specimen(config, 8);
    const PhantomTrialMotion motion = phantom_trial_motion(config, paper_specimen, 8, 1);
    double internal_at_high = 0.0, internal_at_low = 0.0;
    int high = 0, low = 0;
    for (int i = 0; i < 3000; ++i) {
      const KneeAngles k = motion.evaluate(i / 100.0).knee;
      if (k.flexion.v > rad_from_deg(90.0)) internal_at_high += k.internal_rotation.v, ++high;
      if (k.flexion.v < rad_from_deg(15.0)) internal_at_low += k.internal_rotation.v, ++low;
    }
    ASSERT_GT(high, 0);
    ASSERT_GT(low, 0);
    EXPECT_GT(internal_at_high / high - internal_at_low / low, rad_from_deg(2.0));
  }
}

TEST(Phantom, HingePresetIsAPureHingeAboutTheAnatomicalAxis) {
  const PhantomConfig config = phantom_preset("hinge");
  const PhantomStudy study = simulate_phantom(config, 2);
  EXPECT_LT(axis_angle_deg(study.truth.femur.axis_in_anat_written, Eigen::Vector3d::UnitX()), 1e-9);
  for (const PhantomTrialTruth& t : study.truth.trials) {
    EXPECT_EQ(t.gyro_bias_femur_rad_s, Eigen::Vector3d::Zero());
    EXPECT_EQ(t.gap_count, 0);
    EXPECT_EQ(t.adduction_range_deg, 0.0);
    EXPECT_EQ(t.internal_rotation_range_deg, 0.0);
  }
}

TEST(Phantom, Knee2DofPresetAddsALargeIndependentAxialRotationToThePaperKnee) {
  const PhantomConfig paper = phantom_preset("paper");
  const PhantomConfig knee = phantom_preset("knee_2dof");
  EXPECT_EQ(knee.preset, "knee_2dof");
  // The paper's knee otherwise (offsets, screw-home coupling, roll-back, noise), without ab/adduction.
  EXPECT_EQ(knee.knee.femur_frontal_offset_deg, paper.knee.femur_frontal_offset_deg);
  EXPECT_EQ(knee.knee.internal_rotation_at_110_deg, paper.knee.internal_rotation_at_110_deg);
  EXPECT_EQ(knee.knee.rollback_at_110_m, paper.knee.rollback_at_110_m);
  EXPECT_EQ(knee.knee.adduction_rms_deg, 0.0);
  EXPECT_EQ(knee.knee.adduction_at_110_deg, 0.0);
  EXPECT_EQ(knee.noise.gyro_noise_density_rad_s_sqrt_hz, paper.noise.gyro_noise_density_rad_s_sqrt_hz);
  // Amplitude A = 12 deg as the RMS of a sinusoid, A / sqrt(2).
  EXPECT_DOUBLE_EQ(knee.knee.internal_rotation_rms_deg, kKnee2DofAxialRotationDeg / std::sqrt(2.0));
  EXPECT_DOUBLE_EQ(knee_2dof_preset(20.0).knee.internal_rotation_rms_deg, 20.0 / std::sqrt(2.0));
  EXPECT_THROW(knee_2dof_preset(-1.0), InputError);
  EXPECT_THROW(knee_2dof_preset(kMaxKnee2DofAxialRotationDeg + 1.0), InputError);
  PhantomConfig short_paper = paper, short_knee = knee;
  short_paper.trial_duration_s = short_knee.trial_duration_s = 11.0;
  short_paper.windows.count = short_knee.windows.count = 2;
  const PhantomStudy a = simulate_phantom(short_paper, 4);
  const PhantomStudy b = simulate_phantom(short_knee, 4);
  for (std::size_t i = 0; i < a.truth.trials.size(); ++i) {
    // A band-limited signal of RMS 8.5 deg spans well over 2 x 8.5 deg in 10 s; the paper's spans a few degrees.
    EXPECT_GT(b.truth.trials[i].internal_rotation_range_deg, 15.0) << i;
    EXPECT_GT(b.truth.trials[i].internal_rotation_range_deg, 2.0 * a.truth.trials[i].internal_rotation_range_deg);
  }
  // Same specimen and truth axes for the same seed (up to rounding: the tibia's CT pose follows the knee
  // kinematics at the scan flexion): only the knee's motion differs.
  EXPECT_THAT(a.truth.femur.axis_in_sensor, testing::DirectionNearDeg(b.truth.femur.axis_in_sensor, 1e-9));
  EXPECT_THAT(a.truth.tibia.axis_in_sensor, testing::DirectionNearDeg(b.truth.tibia.axis_in_sensor, 1e-9));
}

TEST(Phantom, ConfigValidationAndPresets) {
  EXPECT_EQ(phantom_preset_names(), (std::vector<std::string>{"paper", "hinge", "offset", "knee_2dof"}));
  EXPECT_THROW(phantom_preset("hinges"), InputError);
  PhantomConfig c;
  c.geometry.markers_per_cluster = 2;
  EXPECT_THROW(c.validate(), InputError);
  c = PhantomConfig{};
  c.excitation.mixed_period_s = {0.5, 2.0};  // shorter than the 1 s transition
  EXPECT_THROW(c.validate(), InputError);
  c = PhantomConfig{};
  c.rom_deg = {};
  EXPECT_THROW(simulate_phantom(c, 1), InputError);
  for (const std::string& name : phantom_preset_names()) EXPECT_NO_THROW(phantom_preset(name).validate());
}

}  // namespace
}  // namespace imualign
