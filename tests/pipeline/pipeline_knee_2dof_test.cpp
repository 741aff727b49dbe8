// The knee_2dof model (beyond the paper) through the whole pipeline, on the hinge and knee_2dof phantom presets.
#include <algorithm>
#include <vector>

#include "imualign/geometry/rotation.h"
#include "imualign/pipeline/pipeline.h"
#include "imualign/simulation/phantom.h"
#include "support/matchers.h"

namespace imualign {
namespace {

// Noise-free hinge: exact gyroscope rates and optical poses, so l is recovered to the alignment's O(dt^2) error;
// the bound for the hinge preset.
constexpr double kHingeAxisTolDeg = 0.01;
// knee_2dof preset (paper noise, ab/adduction and roll-back left in): the targets for the median angle to
// the mechanical axes over all windows of a (shortened) study. Measured on the full 72-window study:
// docs/models.md.
constexpr double kFemurMedianDeg = 1.0;
constexpr double kTibiaMedianDeg = 1.5;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

TEST(Knee2DofPipeline, HingePresetGivesTheFlexionAxisExactlyAndFlagsTheTibiaAxis) {
  PhantomConfig config = phantom_preset("hinge");
  config.trial_duration_s = 11.0;
  config.windows.length = 500;
  config.windows.count = 2;
  config.windows.offset = 0;
  PhantomStudy phantom = simulate_phantom(config, 3);
  phantom.study.models = {ModelKind::knee_2dof};
  const PipelineResult result = run_pipeline(phantom.study, PipelineOptions{}, {2});
  int femur_rows = 0, tibia_rows = 0;
  for (const WindowRecord& r : result.windows) {
    ASSERT_EQ(r.model, ModelKind::knee_2dof);
    if (r.axis == AnatomicalAxis::femur_flexion) {
      ++femur_rows;
      EXPECT_TRUE(r.converged) << r.termination;
      EXPECT_TRUE(r.identifiable) << r.termination;
      EXPECT_THAT(r.axis_in_sensor, testing::AxisNearDeg(phantom.truth.femur.axis_in_sensor, kHingeAxisTolDeg))
          << r.trial.id << " w" << r.window;
    } else {
      ++tibia_rows;
      // A pure hinge leaves k free: the row must say so.
      EXPECT_FALSE(r.identifiable) << r.trial.id << " w" << r.window;
    }
  }
  EXPECT_EQ(femur_rows, static_cast<int>(phantom.study.trials.size()) * 2);
  EXPECT_EQ(tibia_rows, femur_rows);
}

TEST(Knee2DofPipeline, Knee2DofPresetRecoversBothMechanicalAxes) {
  PhantomConfig config = phantom_preset("knee_2dof");
  config.trial_duration_s = 11.0;
  config.windows.length = 500;
  config.windows.count = 2;
  config.windows.offset = 0;
  PhantomStudy phantom = simulate_phantom(config, 1);
  phantom.study.models = {ModelKind::knee_2dof, ModelKind::two_axes_pca};
  const PipelineResult result = run_pipeline(phantom.study, PipelineOptions{}, {2});
  std::vector<double> femur, tibia, femur_pca, tibia_pca;
  for (const WindowRecord& r : result.windows) {
    const bool is_femur = r.axis == AnatomicalAxis::femur_flexion;
    const double e = axis_angle_deg(r.axis_in_sensor,
                                    is_femur ? phantom.truth.femur.axis_in_sensor : phantom.truth.tibia.axis_in_sensor);
    if (r.model == ModelKind::knee_2dof) (is_femur ? femur : tibia).push_back(e);
    else (is_femur ? femur_pca : tibia_pca).push_back(e);
  }
  ASSERT_EQ(femur.size(), phantom.study.trials.size() * 2);
  EXPECT_LT(median(femur), kFemurMedianDeg);
  EXPECT_LT(median(tibia), kTibiaMedianDeg);
  // The 2-DoF model fits what the batch two-axes criterion only approximates.
  EXPECT_LT(median(femur), median(femur_pca));
  EXPECT_LT(median(tibia), median(tibia_pca));
}

}  // namespace
}  // namespace imualign
