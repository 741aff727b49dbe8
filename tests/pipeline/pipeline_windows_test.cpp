// Window placement (consecutive, explicit starts, active), rows without an axis, and the models' low-pass, through
// the whole marker-based pipeline on the phantom.
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <vector>

#include "imualign/core/error.h"
#include "imualign/geometry/rotation.h"
#include "imualign/pipeline/pipeline.h"
#include "imualign/pipeline/window_selection.h"
#include "imualign/simulation/phantom.h"

namespace imualign {
namespace {

// A hinge-knee study whose trials rest for the first 8 s (window 1 of 5 s is still throughout) and move after.
PhantomStudy resting_start_study() {
  PhantomConfig config = phantom_preset("hinge");
  config.trial_duration_s = 20.0;
  config.excitation.rest_s = 8.0;
  config.windows.count = 4;
  PhantomStudy phantom = simulate_phantom(config, 3);
  phantom.study.trials.resize(3);
  phantom.truth.trials.resize(3);
  return phantom;
}

// Eq. (2) on the hinge preset's moving windows: the clean hinge leaves it about 0.001 deg from the true axis
// (ModelLowPassRemovesSkinWobble below); 1 deg says "the right axis, not a window of rest", not a precision claim.
constexpr double kHingeAxisDeg = 1.0;

double mechanical_error_deg(const WindowRecord& r, const PhantomTruth& truth) {
  return axis_angle_deg(r.axis_in_sensor, r.axis == AnatomicalAxis::femur_flexion ? truth.femur.axis_in_sensor
                                                                                   : truth.tibia.axis_in_sensor);
}

TEST(PipelineWindows, StillWindowsHaveNoAxisNeverAPlaceholder) {
  const PhantomStudy phantom = resting_start_study();
  const PipelineResult result = run_pipeline(phantom.study, PipelineOptions{}, {2});
  int still_rows = 0;
  for (const WindowRecord& r : result.windows) {
    SCOPED_TRACE(r.trial.id + " w" + std::to_string(r.window) + " " + to_string(r.model) + " " + to_string(r.axis));
    if (r.window == 1) {
      ++still_rows;
      EXPECT_EQ(r.trust, Trust::no_motion);
      EXPECT_FALSE(r.axis_in_sensor.allFinite());
      EXPECT_FALSE(r.error.axis_in_anat.allFinite());
      EXPECT_TRUE(std::isnan(r.error.err_deg));
      EXPECT_FALSE(r.error.frontal_deg.has_value());
    } else {
      EXPECT_TRUE(r.axis_in_sensor.allFinite());
      EXPECT_TRUE(std::isfinite(r.error.err_deg));
    }
  }
  EXPECT_EQ(still_rows, 3 * (1 + 1 + 2));  // 3 trials x (hinge_norm, hinge_rotation, two_axes x 2 axes)
}

TEST(PipelineWindows, ActiveWindowsSkipTheRest) {
  PhantomStudy phantom = resting_start_study();
  phantom.study.windows.placement = WindowPlacement::active;
  phantom.study.windows.count = 0;
  const std::vector<int> starts = trial_window_starts(phantom.study.windows, phantom.study.trials[0]);
  // 20 s at 100 Hz: motion from 8 s on (after a 1 s ramp) leaves room for two 500-sample windows.
  ASSERT_EQ(starts.size(), 2u);
  EXPECT_GE(starts[0], 700);  // the window's 80 % must be after the rest (800 samples)
  const PipelineResult result = run_pipeline(phantom.study, PipelineOptions{}, {2});
  for (const WindowRecord& r : result.windows) {
    EXPECT_NE(r.trust, Trust::no_motion) << r.trial.id << " w" << r.window;
    EXPECT_TRUE(r.axis_in_sensor.allFinite());
    if (r.model == ModelKind::hinge_norm) {
      EXPECT_LT(mechanical_error_deg(r, phantom.truth), kHingeAxisDeg) << r.trial.id << " w" << r.window;
    }
  }
}

TEST(PipelineWindows, ExplicitStartsPlaceTheWindowsAndAreChecked) {
  PhantomStudy phantom = resting_start_study();
  WindowSpec& w = phantom.study.windows;
  w.placement = WindowPlacement::starts;
  w.length = 400;
  w.starts = {{"T01", {900, 1400}}, {"T02", {1000}}, {"T03", {850, 1300, 1600}}};
  const PipelineResult result = run_pipeline(phantom.study, PipelineOptions{}, {1});
  std::set<std::pair<std::string, int>> seen;
  for (const WindowRecord& r : result.windows) seen.insert({r.trial.id, r.start});
  EXPECT_EQ(seen, (std::set<std::pair<std::string, int>>{
                      {"T01", 900}, {"T01", 1400}, {"T02", 1000}, {"T03", 850}, {"T03", 1300}, {"T03", 1600}}));
  w.starts["T02"] = {1700};  // 1700 + 400 > 2000 samples
  EXPECT_THROW(run_pipeline(phantom.study, PipelineOptions{}, {1}), InputError);
  w.starts.erase("T02");
  EXPECT_THROW(run_pipeline(phantom.study, PipelineOptions{}, {1}), InputError);
}

// Skin-mounted sensors wobble at 10-15 Hz about the limb's long axis. Added to the phantom's gyroscopes (the
// markers, on bone pins, do not see it), it pulls Eq. (2) off the flexion axis; the models' 4 Hz low-pass removes it
// (a 2nd-order Butterworth run twice attenuates 12 Hz about 90-fold at 100 Hz). The filter has a cost of its own:
// Eq. (2) relates |omega_F x j_F| and |omega_T x j_T| sample by sample, which a linear filter of each gyroscope
// preserves only for motion slower than the cut-off; hence off by default for the in-vitro design.
TEST(PipelineWindows, ModelLowPassRemovesSkinWobble) {
  PhantomStudy clean = resting_start_study();
  clean.study.windows.offset = 1000;
  clean.study.windows.count = 2;
  clean.study.models = {ModelKind::hinge_norm};
  PhantomStudy wobbly = clean;
  constexpr double kWobbleHz = 12.0, kWobbleRadS = 1.5;
  for (Trial& t : wobbly.study.trials)
    for (ImuRecording* imu : {&t.imu_femur, &t.imu_tibia})
      for (Eigen::Index i = 0; i < imu->gyr_rad_s.rows(); ++i)
        imu->gyr_rad_s(i, 2) += kWobbleRadS * std::sin(2.0 * M_PI * kWobbleHz * static_cast<double>(i) / 100.0 +
                                                       (imu == &t.imu_femur ? 0.0 : 1.0));
  const auto worst_error = [&](const PhantomStudy& p, double lowpass_hz) {
    PipelineOptions options;
    options.models.lowpass_hz = lowpass_hz;
    double worst = 0.0;
    for (const WindowRecord& r : run_pipeline(p.study, options, {2}).windows)
      worst = std::max(worst, mechanical_error_deg(r, p.truth));
    return worst;
  };
  const double clean_raw = worst_error(clean, 0.0), clean_filtered = worst_error(clean, 4.0);
  const double wobbly_raw = worst_error(wobbly, 0.0), wobbly_filtered = worst_error(wobbly, 4.0);
  // Measured (seed 3, 3 trials x 2 windows): clean 0.001 / 1.10 deg raw / filtered, wobbly 46.8 / 1.51 deg.
  constexpr double kWobbleDamageDeg = 10.0;      // the wobble is a gross error without the filter
  constexpr double kFilterCostDeg = 2.0;         // the low-pass's own cost on the hinge preset's fast trials
  constexpr double kWobbleLeftoverDeg = 0.6;     // 1 % of the wobble passes the filter
  constexpr double kCleanRawDeg = 0.01;          // measured 0.001 deg: Eq. (2) on the clean hinge, unfiltered
  EXPECT_LT(clean_raw, kCleanRawDeg);
  EXPECT_GT(wobbly_raw, kWobbleDamageDeg);
  EXPECT_LT(clean_filtered, kFilterCostDeg);
  EXPECT_LT(wobbly_filtered, clean_filtered + kWobbleLeftoverDeg);
  PipelineOptions above_nyquist;
  above_nyquist.models.lowpass_hz = 60.0;
  EXPECT_THROW(run_pipeline(clean.study, above_nyquist, {1}), InputError);
}

}  // namespace
}  // namespace imualign
