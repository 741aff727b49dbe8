// The whole validation pipeline on phantom studies whose truth is known.
#include <algorithm>
#include <map>

#include "imualign/calibration/clock_offset.h"
#include "imualign/core/error.h"
#include "imualign/core/physical_limits.h"
#include "imualign/geometry/rotation.h"
#include "imualign/pipeline/pipeline.h"
#include "imualign/simulation/phantom.h"
#include "support/matchers.h"

namespace imualign {
namespace {

// Noise-free hinge: the models see exact gyroscope rates and exact optical poses; what remains is the
// O(dt^2) error of the optical body rate used by the alignment, far below the 0.01 deg.
constexpr double kHingeAxisTolDeg = 0.01;
constexpr double kHingeAlignmentTolDeg = 0.01;
// Offset preset (mild noise): the median over windows of each signed plane error lands on the simulated offset
// within the 0.2 deg.
constexpr double kOffsetMedianTolDeg = 0.2;
// Re-expressing the lab frame changes only rounding, and the iterative solvers stop on a relative cost change
// of 1e-10: axes agree to ~1e-5 deg; 1e-3 deg leaves margin while catching any frame mistake (degrees).
constexpr double kLabInvarianceTolDeg = 1e-3;

PipelineResult run_phantom(const PhantomStudy& phantom, int jobs = 2) {
  PipelineOptions options;
  return run_pipeline(phantom.study, options, {jobs});
}

double median(std::vector<double> v) {
  EXPECT_FALSE(v.empty());
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

class HingePhantom : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    PhantomConfig config = phantom_preset("hinge");
    config.trial_duration_s = 21.0;  // 4 x 500 samples fit; a shorter study keeps the test quick
    phantom_ = new PhantomStudy(simulate_phantom(config, 3));
    phantom_->study.models = {ModelKind::hinge_norm, ModelKind::hinge_rotation, ModelKind::two_axes,
                              ModelKind::two_axes_pca};
    result_ = new PipelineResult(run_phantom(*phantom_));
  }
  static void TearDownTestSuite() {
    delete phantom_;
    delete result_;
  }
  static PhantomStudy* phantom_;
  static PipelineResult* result_;
};
PhantomStudy* HingePhantom::phantom_ = nullptr;
PipelineResult* HingePhantom::result_ = nullptr;

TEST_F(HingePhantom, PooledAlignmentRecoversSensorToCluster) {
  int pooled_rows = 0;
  for (const AlignmentRecord& a : result_->alignments) {
    if (a.label != "pooled") continue;
    ++pooled_rows;
    const PhantomBoneTruth& truth = a.bone == Bone::femur ? phantom_->truth.femur : phantom_->truth.tibia;
    EXPECT_TRUE(a.converged);
    EXPECT_TRUE(a.identifiable);
    EXPECT_THAT(a.ct_from_sensor, testing::RotationNearDeg(truth.ct_from_sensor, kHingeAlignmentTolDeg))
        << to_string(a.bone);
  }
  EXPECT_EQ(pooled_rows, 2);
}

TEST_F(HingePhantom, HingeModelsAndPcaRecoverTheFlexionAxis) {
  std::map<ModelKind, int> checked;
  for (const WindowRecord& r : result_->windows) {
    if (r.axis != AnatomicalAxis::femur_flexion || r.model == ModelKind::two_axes) continue;
    if (!r.identifiable || !r.converged) continue;
    ++checked[r.model];
    EXPECT_LT(r.error.err_deg, kHingeAxisTolDeg) << to_string(r.model) << " " << r.trial.id << " w" << r.window;
    EXPECT_THAT(r.error.axis_in_anat, testing::DirectionNearDeg(phantom_->truth.femur.axis_in_anat_written,
                                                                 kHingeAxisTolDeg));
    EXPECT_THAT(r.axis_in_sensor, testing::AxisNearDeg(phantom_->truth.femur.axis_in_sensor, kHingeAxisTolDeg));
  }
  // Every window of a noise-free hinge with a moving limb is identifiable: none may be skipped.
  const int windows = static_cast<int>(phantom_->study.trials.size()) * phantom_->study.windows.count;
  for (ModelKind m : {ModelKind::hinge_norm, ModelKind::hinge_rotation, ModelKind::two_axes_pca})
    EXPECT_EQ(checked[m], windows) << to_string(m);
}

TEST_F(HingePhantom, TablesHaveOneRowPerWindowModelAndAxis) {
  const std::size_t windows = phantom_->study.trials.size() * static_cast<std::size_t>(phantom_->study.windows.count);
  EXPECT_EQ(result_->windows.size(), windows * (1 + 1 + 2 + 2));
  EXPECT_EQ(result_->alignments.size(), 2 + 2 * phantom_->study.trials.size());
}

TEST(OffsetPhantom, SignedPlaneErrorsEqualTheSimulatedOffsets) {
  PhantomConfig config = phantom_preset("offset");
  config.trial_duration_s = 21.0;
  const PhantomStudy phantom = simulate_phantom(config, 11);
  const PipelineResult result = run_phantom(phantom);
  const PlaneAngles& expected = phantom.truth.femur.plane_errors_written;
  // The offsets must be large enough that a sign error could not pass.
  ASSERT_GT(std::abs(expected.first_deg), 4 * kOffsetMedianTolDeg);
  ASSERT_GT(std::abs(expected.second_deg), 4 * kOffsetMedianTolDeg);
  for (ModelKind m : {ModelKind::hinge_norm, ModelKind::hinge_rotation}) {
    std::vector<double> transverse, frontal;
    for (const WindowRecord& r : result.windows)
      if (r.model == m && r.axis == AnatomicalAxis::femur_flexion) {
        transverse.push_back(r.error.transverse_deg.value());
        frontal.push_back(r.error.frontal_deg.value());
        EXPECT_FALSE(r.error.sagittal_deg.has_value());
      }
    EXPECT_NEAR(median(transverse), expected.first_deg, kOffsetMedianTolDeg) << to_string(m);
    EXPECT_NEAR(median(frontal), expected.second_deg, kOffsetMedianTolDeg) << to_string(m);
  }
}

// The paper preset, 11-s trials with two 500-sample windows each, the first `trials` trials of the design.
PhantomStudy short_paper_study(std::uint64_t seed, std::size_t trials) {
  PhantomConfig config = phantom_preset("paper");
  config.trial_duration_s = 11.0;
  config.windows.length = 500;
  config.windows.count = 2;
  config.windows.offset = 0;
  PhantomStudy phantom = simulate_phantom(config, seed);
  phantom.study.trials.resize(trials);
  return phantom;
}

TEST(LabFrame, ReExpressingTheLabFrameLeavesAxisErrorsUnchanged) {
  PhantomStudy phantom = short_paper_study(5, 4);
  const PipelineResult base = run_phantom(phantom);

  const Eigen::Quaterniond new_lab_from_lab = Eigen::Quaterniond(Eigen::AngleAxisd(1.1, Eigen::Vector3d(1, -2, 0.5).normalized()));
  const Eigen::Vector3d shift(0.7, -1.3, 2.1);
  for (Trial& trial : phantom.study.trials)
    for (Series3& m : trial.markers.positions_in_lab)
      for (Eigen::Index i = 0; i < m.rows(); ++i)
        if (m.row(i).allFinite()) m.row(i) = (new_lab_from_lab * Eigen::Vector3d(m.row(i).transpose()) + shift).transpose();
  const PipelineResult moved = run_phantom(phantom);

  ASSERT_EQ(base.windows.size(), moved.windows.size());
  ASSERT_FALSE(base.windows.empty());
  for (std::size_t i = 0; i < base.windows.size(); ++i) {
    EXPECT_NEAR(base.windows[i].error.err_deg, moved.windows[i].error.err_deg, kLabInvarianceTolDeg);
    EXPECT_THAT(moved.windows[i].error.axis_in_anat,
                testing::DirectionNearDeg(base.windows[i].error.axis_in_anat, kLabInvarianceTolDeg));
  }
}

TEST(Pipeline, ResultsDoNotDependOnTheNumberOfThreads) {
  PhantomStudy phantom = short_paper_study(6, 3);
  const PipelineResult one = run_phantom(phantom, 1);
  const PipelineResult two = run_phantom(phantom, 2);
  ASSERT_EQ(one.windows.size(), two.windows.size());
  for (std::size_t i = 0; i < one.windows.size(); ++i) {
    EXPECT_EQ(one.windows[i].error.err_deg, two.windows[i].error.err_deg);  // bit-identical
    EXPECT_EQ(one.windows[i].cost, two.windows[i].cost);
  }
}

TEST(Pipeline, ReleasingTheMarkersGivesTheSameResult) {
  // run_pipeline_releasing_markers frees each trial's markers once it is tracked; nothing later may read them, so
  // every table is bit-identical to run_pipeline's, and the study keeps everything but the markers.
  PhantomStudy phantom = short_paper_study(8, 3);
  const PipelineResult kept = run_pipeline(phantom.study, PipelineOptions{}, {2});
  Study study = phantom.study;
  const PipelineResult released = run_pipeline_releasing_markers(study, PipelineOptions{}, {2});
  ASSERT_EQ(kept.windows.size(), released.windows.size());
  for (std::size_t i = 0; i < kept.windows.size(); ++i) {
    EXPECT_EQ(kept.windows[i].error.err_deg, released.windows[i].error.err_deg);
    EXPECT_EQ(kept.windows[i].axis_in_sensor, released.windows[i].axis_in_sensor);
    EXPECT_EQ(kept.windows[i].cost, released.windows[i].cost);
    EXPECT_EQ(kept.windows[i].trust, released.windows[i].trust);
  }
  ASSERT_EQ(kept.alignments.size(), released.alignments.size());
  for (std::size_t i = 0; i < kept.alignments.size(); ++i) {
    EXPECT_EQ(kept.alignments[i].ct_from_sensor.coeffs(), released.alignments[i].ct_from_sensor.coeffs());
  }
  ASSERT_EQ(kept.knee_angles.size(), released.knee_angles.size());
  for (std::size_t i = 0; i < kept.knee_angles.size(); ++i) {
    EXPECT_EQ(kept.knee_angles[i].optical.flexion_deg, released.knee_angles[i].optical.flexion_deg);
    EXPECT_EQ(kept.knee_angles[i].imu_flexion_deg.size(), released.knee_angles[i].imu_flexion_deg.size());
  }
  for (std::size_t i = 0; i < study.trials.size(); ++i) {
    EXPECT_EQ(study.trials[i].markers.time_s.size(), 0);
    EXPECT_TRUE(study.trials[i].markers.positions_in_lab.empty());
    EXPECT_EQ(study.trials[i].imu_femur.gyr_rad_s, phantom.study.trials[i].imu_femur.gyr_rad_s);
  }
}

TEST(Pipeline, TrialTooShortForItsWindowsIsAnInputErrorNamingIt) {
  PhantomConfig config = phantom_preset("hinge");
  config.trial_duration_s = 11.0;
  PhantomStudy phantom = simulate_phantom(config, 2);
  phantom.study.windows.length = 500;
  phantom.study.windows.count = 4;
  phantom.study.windows.offset = 0;
  try {
    run_phantom(phantom);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr(phantom.study.trials.front().info.id));
  }
}

// The femur and tibia IMU files of one trial swapped: with `alignment: pooled` the trial's own alignment lies far
// from the pooled one, an error naming the trial; `alignment: per_trial` (sensors remounted) accepts it.
TEST(Mounting, ATrialWhoseIMUsAreSwappedIsAnErrorUnderPooledAlignment) {
  const PhantomStudy phantom = short_paper_study(8, 4);
  const PipelineResult ok = run_pipeline(phantom.study, PipelineOptions{}, PipelineRunOptions{});
  PhantomStudy swapped = phantom;
  std::swap(swapped.study.trials[2].imu_femur, swapped.study.trials[2].imu_tibia);
  try {
    (void)run_pipeline(swapped.study, PipelineOptions{}, PipelineRunOptions{});
    ADD_FAILURE() << "swapped IMU files were accepted";
  } catch (const InputError& e) {
    EXPECT_THAT(std::string(e.what()), ::testing::HasSubstr("trial " + swapped.study.trials[2].info.id +
                                                            ": the femur IMU's own sensor-to-cluster rotation is "));
    EXPECT_THAT(std::string(e.what()), ::testing::HasSubstr("use `alignment: per_trial`"));
  }
  PipelineOptions per_trial;
  per_trial.alignment_mode = AlignmentMode::per_trial;
  EXPECT_NO_THROW((void)run_pipeline(swapped.study, per_trial, PipelineRunOptions{}));
  PipelineRunOptions unchecked;
  unchecked.check_plausibility = false;
  EXPECT_NO_THROW((void)run_pipeline(swapped.study, PipelineOptions{}, unchecked));
  // The right files: every trial's own fit within a degree of the pooled one (the phantom's pins are rigid).
  constexpr double kMountedSpreadDeg = 1.0;
  for (const AlignmentRecord& a : ok.alignments) EXPECT_LT(a.angle_to_pooled_deg, kMountedSpreadDeg) << a.label;
}

// A trial whose IMUs are 0.05 s ahead of its markers: its alignment residual stands out from the other trials' and the
// trial is flagged; no trial of the clean study is.
TEST(Mounting, ATrialOutOfStepWithItsMarkersIsFlagged) {
  const auto out_of_step_flags = [](const PipelineResult& r) {
    std::vector<std::string> trials;
    for (const FlaggedWindow& f : r.flagged)
      if (f.reason.find("out of step") != std::string::npos && !f.axis.empty())  // the residual flags, per bone
        trials.push_back(f.trial + " " + f.axis);
    return trials;
  };
  const PhantomStudy phantom = short_paper_study(9, 5);
  EXPECT_TRUE(out_of_step_flags(run_pipeline(phantom.study, PipelineOptions{}, PipelineRunOptions{})).empty());
  PhantomStudy shifted = phantom;
  constexpr Eigen::Index kShift = 5;  // samples at 100 Hz: 0.05 s
  for (ImuRecording* imu : {&shifted.study.trials[3].imu_femur, &shifted.study.trials[3].imu_tibia}) {
    const Eigen::Index n = imu->gyr_rad_s.rows();
    imu->gyr_rad_s.topRows(n - kShift) = Series3(imu->gyr_rad_s.bottomRows(n - kShift));
    imu->acc_m_s2.topRows(n - kShift) = Series3(imu->acc_m_s2.bottomRows(n - kShift));
  }
  const std::string id = shifted.study.trials[3].info.id;
  EXPECT_EQ(out_of_step_flags(run_pipeline(shifted.study, PipelineOptions{}, PipelineRunOptions{})),
            (std::vector<std::string>{id + " femur", id + " tibia"}));
}

// A femur marker 200 mm off for 20 frames (a swap or a ghost): those frames are left out of the femur's track,
// counted in the trial's tracking record and flagged; the other trials are untouched.
TEST(MarkerOutliers, FramesThatAreNoRigidPoseAreLeftOutCountedAndFlagged) {
  const PhantomStudy phantom = short_paper_study(7, 2);
  const PipelineResult clean = run_pipeline(phantom.study, PipelineOptions{}, PipelineRunOptions{});
  PhantomStudy spiked = phantom;
  MarkerRecording& markers = spiked.study.trials[0].markers;
  const int index = markers.index_of(spiked.study.specimen.femur.cluster.front().name);
  ASSERT_GE(index, 0);
  markers.positions_in_lab[static_cast<std::size_t>(index)].middleRows(600, 20).col(0).array() += 0.2;
  const PipelineResult r = run_pipeline(spiked.study, PipelineOptions{}, PipelineRunOptions{});
  EXPECT_EQ(r.tracking[0].rejected_frames_femur, 20);
  EXPECT_EQ(r.tracking[0].rejected_frames_tibia, 0);
  EXPECT_EQ(r.tracking[0].invalid_femur, clean.tracking[0].invalid_femur + 20);
  EXPECT_EQ(r.tracking[1].rejected_frames_femur, 0);
  const auto flag = std::find_if(r.flagged.begin(), r.flagged.end(), [&](const FlaggedWindow& f) {
    return f.trial == spiked.study.trials[0].info.id && f.reason.find("max_fit_rms_mm") != std::string::npos;
  });
  ASSERT_NE(flag, r.flagged.end());
  EXPECT_THAT(flag->reason, ::testing::HasSubstr("20 femur and 0 tibia frames left out"));
  // The frames are exactly missing ones: the run equals one where the marker is absent from them (3-marker
  // clusters, a 20-frame gap is not bridged), to rounding: the rejected frames' fits still warm-start the next
  // frame's Newton iteration on the quaternion quartic, which converges to the same root; the tracks' rounding
  // differences (~1e-15 rad) then pass through the alignment's and the models' iterations, which stop at their
  // tolerances (measured up to 1e-8 deg).
  constexpr double kSameToRoundingDeg = 1e-6;
  PhantomStudy missing = phantom;
  missing.study.trials[0].markers.positions_in_lab[static_cast<std::size_t>(index)].middleRows(600, 20).setConstant(
      std::nan(""));
  const PipelineResult gap = run_pipeline(missing.study, PipelineOptions{}, PipelineRunOptions{});
  ASSERT_EQ(r.windows.size(), gap.windows.size());
  for (std::size_t k = 0; k < r.windows.size(); ++k) {
    EXPECT_NEAR(r.windows[k].error.err_deg, gap.windows[k].error.err_deg, kSameToRoundingDeg) << k;
    EXPECT_EQ(r.windows[k].invalid_frames, gap.windows[k].invalid_frames) << k;
  }
}

// A gyroscope in another unit than declared: the alignment (a rotation) and the models (scale-invariant axes)
// would take it; the turn check does not.
constexpr double kDegPerRad = 57.29577951308232;
// The phantom's IMUs turn with their clusters: RMS ratio within the gain and noise of the sensors; measured
// 0.993-1.005 on the sample study (paper preset), 1 % leaves room for other seeds.
constexpr double kTurnRatioTol = 0.01;

TEST(RateUnits, AGyroscopeInAnotherUnitIsAnErrorNamingTheTrialAndBone) {
  PhantomStudy phantom = short_paper_study(6, 3);
  const PipelineResult ok = run_pipeline(phantom.study, PipelineOptions{}, PipelineRunOptions{});
  ASSERT_EQ(ok.tracking.size(), 3u);
  for (const TrialTracking& t : ok.tracking) {
    EXPECT_NEAR(t.turn_ratio_femur, 1.0, kTurnRatioTol) << t.trial;
    EXPECT_NEAR(t.turn_ratio_tibia, 1.0, kTurnRatioTol) << t.trial;
  }
  for (const double factor : {1.0 / kDegPerRad, kDegPerRad}) {  // rad/s read as deg/s, deg/s read as rad/s
    PhantomStudy wrong = phantom;
    wrong.study.trials[1].imu_tibia.gyr_rad_s *= factor;
    try {
      (void)run_pipeline(wrong.study, PipelineOptions{}, PipelineRunOptions{});
      ADD_FAILURE() << "a tibia gyroscope scaled by " << factor << " was accepted";
    } catch (const InputError& e) {
      EXPECT_THAT(std::string(e.what()), ::testing::HasSubstr("trial " + wrong.study.trials[1].info.id +
                                                              ": the tibia IMU turns "));
      EXPECT_THAT(std::string(e.what()), ::testing::HasSubstr("check the gyroscope's unit (units.gyroscope"));
    }
    // A sweep (simulated units, right by construction) runs without the check. A gyroscope 57 times too large
    // exceeds the physical range (core/physical_limits.h), which the models refuse whatever the run options.
    PipelineRunOptions unchecked;
    unchecked.check_plausibility = false;
    if (factor > 1.0) {
      ASSERT_GT(wrong.study.trials[1].imu_tibia.gyr_rad_s.cwiseAbs().maxCoeff(), kMaxGyroscope_rad_s);
      try {
        (void)run_pipeline(wrong.study, PipelineOptions{}, unchecked);
        ADD_FAILURE() << "a tibia gyroscope beyond the physical range was fitted";
      } catch (const InputError& e) {
        EXPECT_THAT(std::string(e.what()), ::testing::HasSubstr("beyond the gyroscope's physical range"));
      }
      continue;
    }
    const PipelineResult r = run_pipeline(wrong.study, PipelineOptions{}, unchecked);
    EXPECT_NEAR(r.tracking[1].turn_ratio_tibia, factor, kTurnRatioTol * factor);
  }
}

}  // namespace
}  // namespace imualign

namespace imualign {
namespace {

// Both IMUs measure the same gravity: in the lab frame their mean specific forces agree (measured within 0.22 deg
// over the sample study; a degree is far beyond the phantom's noise). One accelerometer negated (gravity's
// direction reported instead of the specific force) puts them 180 deg apart, an error naming the trial; both
// negated cannot be told apart from a lab upside down, and are accepted.
constexpr double kGravityAgreementTolDeg = 1.0;
// A negated accelerometer points exactly the other way, up to the means' noise.
constexpr double kOppositeGravityTolDeg = 1.0;

TEST(GravityAgreement, AnAccelerometerOfTheOppositeSignIsAnErrorNamingTheTrial) {
  const PhantomStudy phantom = short_paper_study(5, 3);
  const PipelineResult ok = run_pipeline(phantom.study, PipelineOptions{}, PipelineRunOptions{});
  for (const TrialTracking& t : ok.tracking) EXPECT_LT(t.gravity_angle_femur_to_tibia_deg, kGravityAgreementTolDeg);
  PhantomStudy wrong = phantom;
  wrong.study.trials[2].imu_tibia.acc_m_s2 *= -1.0;
  try {
    (void)run_pipeline(wrong.study, PipelineOptions{}, PipelineRunOptions{});
    ADD_FAILURE() << "a negated tibia accelerometer was accepted";
  } catch (const InputError& e) {
    EXPECT_THAT(std::string(e.what()),
                ::testing::HasSubstr("trial " + wrong.study.trials[2].info.id + ": in the lab frame"));
    EXPECT_THAT(std::string(e.what()), ::testing::HasSubstr("one accelerometer has the opposite sign"));
  }
  PipelineRunOptions unchecked;
  unchecked.check_plausibility = false;
  const PipelineResult r = run_pipeline(wrong.study, PipelineOptions{}, unchecked);
  EXPECT_NEAR(r.tracking[2].gravity_angle_femur_to_tibia_deg, 180.0, kOppositeGravityTolDeg);
  PhantomStudy both = wrong;
  both.study.trials[2].imu_femur.acc_m_s2 *= -1.0;
  const PipelineResult consistent = run_pipeline(both.study, PipelineOptions{}, PipelineRunOptions{});
  EXPECT_LT(consistent.tracking[2].gravity_angle_femur_to_tibia_deg, kGravityAgreementTolDeg);
  // No accelerometer recorded (all zeros): nothing to judge.
  PhantomStudy none = phantom;
  none.study.trials[0].imu_tibia.acc_m_s2.setZero();
  const PipelineResult without = run_pipeline(none.study, PipelineOptions{}, PipelineRunOptions{});
  EXPECT_TRUE(std::isnan(without.tracking[0].gravity_angle_femur_to_tibia_deg));
}

}  // namespace
}  // namespace imualign

namespace imualign {
namespace {

// The clocks left after the declared sync: ~0 on a hardware-synchronised phantom (within 0.73 ms over the sample
// study), the shift itself when every trial's IMUs run ahead of their markers by whole samples. 2 ms is well above
// the first and a fifth of a sample.
constexpr double kClockOffsetTolS = 0.002;

std::vector<std::string> clock_flags(const PipelineResult& r) {
  std::vector<std::string> trials;
  for (const FlaggedWindow& f : r.flagged)
    if (f.reason.find("after the declared sync") != std::string::npos) trials.push_back(f.trial);
  return trials;
}

TEST(ClockOffsetInData, ALatencySharedByEveryTrialIsMeasuredAndFlagged) {
  const PhantomStudy phantom = short_paper_study(9, 3);
  const PipelineResult clean = run_pipeline(phantom.study, PipelineOptions{}, PipelineRunOptions{});
  EXPECT_TRUE(clock_flags(clean).empty());
  for (const TrialTracking& t : clean.tracking) EXPECT_NEAR(t.clock_offset_in_data_s, 0.0, kClockOffsetTolS) << t.trial;
  PhantomStudy late = phantom;
  constexpr Eigen::Index kShift = 3;  // samples at 100 Hz: 0.03 s, a latency too small for the residual flag
  for (Trial& trial : late.study.trials)
    for (ImuRecording* imu : {&trial.imu_femur, &trial.imu_tibia}) {
      const Eigen::Index n = imu->gyr_rad_s.rows();
      imu->gyr_rad_s.topRows(n - kShift) = Series3(imu->gyr_rad_s.bottomRows(n - kShift));
      imu->acc_m_s2.topRows(n - kShift) = Series3(imu->acc_m_s2.bottomRows(n - kShift));
    }
  const PipelineResult r = run_pipeline(late.study, PipelineOptions{}, PipelineRunOptions{});
  std::vector<std::string> ids;
  for (const Trial& t : late.study.trials) ids.push_back(t.info.id);
  EXPECT_EQ(clock_flags(r), ids);
  // The IMUs show each motion 0.03 s early: the markers match them 0.03 s later.
  for (const TrialTracking& t : r.tracking) EXPECT_NEAR(t.clock_offset_in_data_s, 0.03, kClockOffsetTolS) << t.trial;
  // A sweep does not run the estimate.
  PipelineRunOptions unchecked;
  unchecked.check_plausibility = false;
  const PipelineResult swept = run_pipeline(late.study, PipelineOptions{}, unchecked);
  EXPECT_TRUE(clock_flags(swept).empty());
  EXPECT_TRUE(std::isnan(swept.tracking[0].clock_offset_in_data_s));
}

// A study of one trial whose IMU files are another trial's: no other trial for the mounting check or the residual
// flag to compare with, but the rate norms do not correlate (below 0.5 at every lag), so the trial is flagged; its
// own files correlate at 0.9 or more (0.93-0.99 on the sample study). (The third trial's files instead fail the
// gravity check, 93 deg: the other trial's IMUs are turned otherwise against these clusters.)
constexpr double kOwnRecordingMinCorrelation = 0.9;

TEST(ClockOffsetInData, IMUFilesOfAnotherRecordingAreFlagged) {
  const PhantomStudy phantom = short_paper_study(9, 3);
  const auto motion_flags = [](const PipelineResult& r) {
    int n = 0;
    for (const FlaggedWindow& f : r.flagged) n += f.reason.find("do not show the same motion") != std::string::npos;
    return n;
  };
  PhantomStudy own = phantom;
  own.study.trials.resize(1);
  const PipelineResult right = run_pipeline(own.study, PipelineOptions{}, PipelineRunOptions{});
  EXPECT_EQ(motion_flags(right), 0);
  EXPECT_GT(right.tracking[0].clock_offset_peak_correlation, kOwnRecordingMinCorrelation);
  PhantomStudy other = own;
  other.study.trials[0].imu_femur = phantom.study.trials[1].imu_femur;
  other.study.trials[0].imu_tibia = phantom.study.trials[1].imu_tibia;
  const PipelineResult r = run_pipeline(other.study, PipelineOptions{}, PipelineRunOptions{});
  EXPECT_EQ(motion_flags(r), 1);
  EXPECT_LT(r.tracking[0].clock_offset_peak_correlation, ClockOffsetOptions{}.min_peak_correlation);
}

}  // namespace
}  // namespace imualign
