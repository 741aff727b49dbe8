// A marker-free study through run_pipeline: the phantom's IMUs without markers or specimen. Every row has an axis in
// its sensor frame and no error; each trial's consensus axes are the phantom's true axes in the sensor frames.
#include <gtest/gtest.h>

#include <cmath>

#include "imualign/core/error.h"
#include "imualign/geometry/rotation.h"
#include "imualign/pipeline/pipeline.h"
#include "imualign/simulation/phantom.h"

namespace imualign {
namespace {

// The hinge phantom's knee turns about one axis: Eq. (2) and Eq. (3) recover it to a few hundredths of a degree on
// the IMU-only path (tests/pipeline/imu_only_test.cpp), so 0.5 deg leaves room for the shorter trials here; the
// two-axes model's iterative l, a low-passed running estimate, scatters more.
constexpr double kHingeConsensusDeg = 0.5;
constexpr double kTwoAxesConsensusDeg = 2.0;

constexpr std::uint64_t kSeed = 4;

PhantomConfig hinge_config() {
  PhantomConfig config = phantom_preset("hinge");
  config.trial_duration_s = 20.0;
  return config;
}

PhantomStudy marker_free_hinge_study() {
  PhantomStudy phantom = simulate_phantom(hinge_config(), kSeed);
  phantom.study.trials.resize(4);
  phantom.truth.trials.resize(4);
  phantom.study.optical = false;
  phantom.study.specimen = {};
  for (Trial& t : phantom.study.trials) t.markers = {};
  phantom.study.models = {ModelKind::hinge_norm, ModelKind::hinge_rotation, ModelKind::two_axes};
  return phantom;
}

TEST(MarkerFreePipeline, RowsHaveSensorAxesAndNoErrorsAndTheConsensusIsTheTruth) {
  const PhantomStudy phantom = marker_free_hinge_study();
  const PipelineResult result = run_pipeline(phantom.study, PipelineOptions{}, {2});
  EXPECT_FALSE(result.truth);
  EXPECT_TRUE(result.alignments.empty());
  ASSERT_FALSE(result.windows.empty());
  for (const WindowRecord& r : result.windows) {
    SCOPED_TRACE(r.trial.id + " w" + std::to_string(r.window) + " " + to_string(r.model) + " " + to_string(r.axis));
    EXPECT_TRUE(std::isnan(r.error.err_deg));
    EXPECT_FALSE(r.error.axis_in_anat.allFinite());
    if (r.trust == Trust::no_motion || r.trust == Trust::not_fitted) {
      EXPECT_FALSE(r.axis_in_sensor.allFinite());
    }
  }
  ASSERT_EQ(result.consensus.size(), 4u * 3u * 2u);  // trials x models x (femur, tibia)
  // The hinge axis in the tibia sensor frame: the femur's flexion axis seen from the tibia (any instant).
  const PhantomSpecimenModel specimen = phantom_specimen(hinge_config(), kSeed);
  const PhantomState s0 = phantom_trial_motion(hinge_config(), specimen, kSeed, 0).evaluate(0.0);
  const Eigen::Vector3d j_f = phantom.truth.femur.axis_in_sensor;
  const Eigen::Vector3d j_t = s0.tibia_sensor.lab_from_body.transpose() * s0.femur_sensor.lab_from_body * j_f;
  for (const ConsensusRecord& c : result.consensus) {
    SCOPED_TRACE(c.trial + " " + to_string(c.model) + " " + to_string(c.axis));
    const bool femur = c.axis == AnatomicalAxis::femur_flexion;
    if (!femur && c.model == ModelKind::two_axes) continue;  // k is free on a pure hinge
    ASSERT_TRUE(c.axis_in_sensor.allFinite());
    const Eigen::Vector3d& truth = femur ? j_f : j_t;
    EXPECT_LT(axis_angle_deg(c.axis_in_sensor, truth),
              c.model == ModelKind::two_axes ? kTwoAxesConsensusDeg : kHingeConsensusDeg);
    EXPECT_GT(c.windows_used, 0);
  }
  ASSERT_EQ(result.imu_only.size(), 4u);
  ASSERT_EQ(result.knee_angles.size(), 4u);
  for (const TrialKneeAngles& a : result.knee_angles) {
    EXPECT_EQ(a.imu_flexion_deg.size(), a.time_s.size());
    EXPECT_EQ(a.as_produced.samples, 0) << "no optical angle to compare with";
  }
}

TEST(MarkerFreePipeline, ModelsItCannotRunAreRefused) {
  PhantomStudy phantom = marker_free_hinge_study();
  phantom.study.models = {ModelKind::hinge_norm, ModelKind::knee_2dof};
  EXPECT_THROW(run_pipeline(phantom.study, PipelineOptions{}, {1}), InputError);
  phantom.study.models = {ModelKind::hinge_norm};
  PipelineOptions accelerometer;
  accelerometer.hinge.accelerometer_weight = 0.01;
  EXPECT_THROW(run_pipeline(phantom.study, accelerometer, {1}), InputError);
}

}  // namespace
}  // namespace imualign
