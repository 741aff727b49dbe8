// axis_sd_deg, residual_ratio and trust through the whole pipeline, judged against phantom truth.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "imualign/geometry/rotation.h"
#include "imualign/pipeline/pipeline.h"
#include "imualign/simulation/phantom.h"
#include "support/matchers.h"

namespace imualign {
namespace {

// Mechanical-axis errors the calibration (docs/models.md) sorts rows by: an `ok` row must not be beyond the
// "bad" bound, except for the calibrated fraction; a short study has few rows, so these checks are per row.
constexpr double kBadErrorDeg = 10.0;

PhantomStudy short_study(const std::string& preset, std::uint64_t seed) {
  PhantomConfig config = phantom_preset(preset);
  config.trial_duration_s = 11.0;
  config.windows.length = 500;
  config.windows.count = 2;
  config.windows.offset = 0;
  PhantomStudy phantom = simulate_phantom(config, seed);
  phantom.study.models = {ModelKind::hinge_norm, ModelKind::hinge_rotation, ModelKind::two_axes,
                          ModelKind::two_axes_pca, ModelKind::knee_2dof};
  return phantom;
}

double mechanical_error_deg(const WindowRecord& r, const PhantomTruth& truth) {
  return axis_angle_deg(r.axis_in_sensor, r.axis == AnatomicalAxis::femur_flexion ? truth.femur.axis_in_sensor
                                                                                   : truth.tibia.axis_in_sensor);
}

TEST(TrustPipeline, PureHingeFlexionAxesAreOkAndTheFreeTibiaAxisIsNot) {
  const PhantomStudy phantom = short_study("offset", 4);
  const PipelineResult result = run_pipeline(phantom.study, PipelineOptions{}, {2});
  ASSERT_FALSE(result.windows.empty());
  for (const WindowRecord& r : result.windows) {
    SCOPED_TRACE(to_string(r.model) + " " + to_string(r.axis) + " " + r.trial.id + " w" + std::to_string(r.window));
    EXPECT_TRUE(std::isfinite(r.axis_sd_deg));
    EXPECT_TRUE(std::isfinite(r.residual_ratio));
    if (r.trust == Trust::no_motion) continue;
    const bool hinge_like = r.model == ModelKind::hinge_norm || r.model == ModelKind::hinge_rotation ||
                            r.model == ModelKind::two_axes_pca;
    if (r.axis == AnatomicalAxis::femur_flexion && hinge_like) {
      EXPECT_LT(mechanical_error_deg(r, phantom.truth), 1.0);
      EXPECT_EQ(r.trust, Trust::ok) << r.termination << " sd " << r.axis_sd_deg << " ratio " << r.residual_ratio;
    }
    // A pure hinge leaves k free (and knee_2dof's l with it: any l with k on the hinge fits): never ok when wrong.
    if (mechanical_error_deg(r, phantom.truth) > kBadErrorDeg) {
      EXPECT_NE(r.trust, Trust::ok);
    }
  }
  // The offset preset's noise is white and its trials start still: the residual ratio of the hinge models is of
  // order 1 (noise alone), far below any mismatch threshold.
  for (const WindowRecord& r : result.windows)
    if (r.model == ModelKind::hinge_rotation && r.trust != Trust::no_motion) {
      EXPECT_LT(r.residual_ratio, 5.0);
    }
}

TEST(TrustPipeline, HingeModelsOnAKneeThatRotatesAxiallyAreNotOkWhereTheyAreWrong) {
  const PhantomStudy phantom = short_study("knee_2dof", 2);
  const PipelineResult result = run_pipeline(phantom.study, PipelineOptions{}, {2});
  int bad = 0, bad_ok = 0;
  for (const WindowRecord& r : result.windows) {
    if (mechanical_error_deg(r, phantom.truth) <= kBadErrorDeg) continue;
    ++bad;
    bad_ok += r.trust == Trust::ok ? 1 : 0;
  }
  ASSERT_GT(bad, 20) << "the knee_2dof preset makes the hinge and two-axes models miss";
  // The calibration target is >= 95 % not ok among such rows; a short study allows a little more.
  EXPECT_LE(bad_ok, bad / 10) << bad_ok << " of " << bad << " rows beyond " << kBadErrorDeg << " deg are ok";
}

TEST(TrustPipeline, GyroNoiseComesFromStillPeriodsOrTheStatedDensity) {
  const PhantomStudy phantom = short_study("paper", 5);
  const PipelineResult result = run_pipeline(phantom.study, PipelineOptions{}, {2});
  const double stated = default_trust_options().gyro_noise_density_rad_s_sqrt_hz * std::sqrt(phantom.study.sample_rate_hz);
  for (const TrialTracking& t : result.tracking) {
    for (const auto& [sd, source] : {std::pair{t.gyro_noise_femur_rad_s, t.gyro_noise_source_femur},
                                     std::pair{t.gyro_noise_tibia_rad_s, t.gyro_noise_source_tibia}}) {
      ASSERT_TRUE(source == "still" || source == "stated") << source;
      if (source == "stated") {
        EXPECT_DOUBLE_EQ(sd, stated);
      }
      EXPECT_GT(sd, 0.0);
    }
  }
}

}  // namespace
}  // namespace imualign
