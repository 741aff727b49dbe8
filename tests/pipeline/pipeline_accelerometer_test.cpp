// The hinge models' accelerometer term through the pipeline (hinge.accelerometer_weight): joint positions on the
// hinge rows only, against the noise-free hinge phantom's true joint centre; none with the default options.
#include <string>

#include "imualign/core/error.h"
#include "imualign/geometry/rotation.h"
#include "imualign/io/tables/results_writer.h"
#include "imualign/pipeline/pipeline.h"
#include "imualign/simulation/phantom.h"
#include "imualign/simulation/phantom_truth.h"
#include "support/matchers.h"

namespace imualign {
namespace {

// Noise-free hinge: what remains is the O(dt^2) central-difference angular acceleration; the model-level test
// measured < 0.2 mm perpendicular joint error on single windows, 1 mm is the bound.
constexpr double kJointTolM = 1e-3;
// The same differencing error perturbs the axis by < 0.007 deg in the measured runs (BENCHMARKS.md); 0.05 deg.
constexpr double kAxisTolDeg = 0.05;
constexpr double kWeightSPerM = 0.3;

Eigen::Vector3d perpendicular(const Eigen::Vector3d& r, const Eigen::Vector3d& axis) {
  const Eigen::Vector3d j = axis.normalized();
  return r - r.dot(j) * j;
}

class AccelerometerPipeline : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    phantom_ = new PhantomStudy(simulate_phantom(phantom_preset("hinge"), 3));
    phantom_->study.trials.resize(3);
    phantom_->study.models = {ModelKind::hinge_norm, ModelKind::hinge_rotation, ModelKind::two_axes_pca};
  }
  static void TearDownTestSuite() {
    delete phantom_;
    phantom_ = nullptr;
  }
  static PhantomStudy* phantom_;
};
PhantomStudy* AccelerometerPipeline::phantom_ = nullptr;

TEST_F(AccelerometerPipeline, DefaultOptionsEstimateNoJointPositions) {
  const PipelineResult result = run_pipeline(phantom_->study, PipelineOptions{}, {2});
  ASSERT_FALSE(result.windows.empty());
  for (const WindowRecord& r : result.windows) {
    EXPECT_FALSE(r.joint_femur_in_sensor.has_value());
    EXPECT_FALSE(r.joint_tibia_in_sensor.has_value());
    // Six empty joint cells, then consensus_angle_deg, the last column.
    const std::string row = windows_csv_row(r);
    const std::string before_last = row.substr(0, row.rfind(','));
    EXPECT_EQ(before_last.substr(before_last.size() - 6), ",,,,,,") << row;
  }
}

TEST_F(AccelerometerPipeline, HingeRowsCarryTheTrueJointCentre) {
  PipelineOptions options;
  options.hinge.accelerometer_weight = kWeightSPerM;
  const PipelineResult result = run_pipeline(phantom_->study, options, {2});
  const PhantomTruth& truth = phantom_->truth;
  const Eigen::Vector3d centre_in_ct = truth.femur.anat_from_ct_noise_free.inverse().translation();
  const Eigen::Vector3d joint_femur =
      truth.femur.ct_from_sensor.conjugate() * (centre_in_ct - truth.femur.sensor_position_in_ct);
  const Eigen::Vector3d joint_tibia =
      truth.tibia.ct_from_sensor.conjugate() * (centre_in_ct - truth.tibia.sensor_position_in_ct);
  // The hinge axis in the tibia sensor frame: the femur's flexion axis carried by the CT-pose relative rotation.
  const Eigen::Vector3d axis_tibia = truth.tibia.ct_from_sensor.conjugate() *
                                     (truth.femur.ct_from_sensor * truth.femur.axis_in_sensor);
  int hinge_rows = 0;
  for (const WindowRecord& r : result.windows) {
    const bool hinge = r.model == ModelKind::hinge_norm || r.model == ModelKind::hinge_rotation;
    ASSERT_EQ(r.joint_femur_in_sensor.has_value(), hinge) << to_string(r.model);
    ASSERT_EQ(r.joint_tibia_in_sensor.has_value(), hinge) << to_string(r.model);
    if (!hinge) continue;
    ++hinge_rows;
    EXPECT_TRUE(r.converged && r.identifiable) << r.termination;
    EXPECT_THAT(r.axis_in_sensor, testing::AxisNearDeg(truth.femur.axis_in_sensor, kAxisTolDeg));
    EXPECT_LT(perpendicular(*r.joint_femur_in_sensor - joint_femur, truth.femur.axis_in_sensor).norm(), kJointTolM)
        << r.trial.id << " window " << r.window << " " << to_string(r.model);
    EXPECT_LT(perpendicular(*r.joint_tibia_in_sensor - joint_tibia, axis_tibia).norm(), kJointTolM)
        << r.trial.id << " window " << r.window << " " << to_string(r.model);
  }
  EXPECT_EQ(hinge_rows, 2 * 3 * phantom_->study.windows.count);
}

TEST_F(AccelerometerPipeline, MissingAccelerometerSamplesAreAnInputErrorNamingTheOption) {
  Study study = phantom_->study;
  study.trials.front().imu_tibia.acc_m_s2.resize(0, 3);
  PipelineOptions options;
  EXPECT_NO_THROW(run_pipeline(study, options, {2}));  // the default does not read accelerometers
  options.hinge.accelerometer_weight = kWeightSPerM;
  try {
    run_pipeline(study, options, {2});
    ADD_FAILURE() << "accepted a trial without accelerometer samples";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("pipeline.hinge.accelerometer_weight"));
  }
}

}  // namespace
}  // namespace imualign
