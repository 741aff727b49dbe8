// Degenerate and extreme inputs to the public estimators (models/): every one either throws an InputError naming
// the problem or returns a result whose flags say what happened, with finite axes; never an allocation failure, a
// zero "axis" or an identifiable estimate from numbers that overflow.
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include "imualign/core/error.h"
#include "imualign/core/physical_limits.h"
#include "imualign/models/axis_consensus.h"
#include "imualign/models/axis_uncertainty.h"
#include "imualign/models/hinge.h"
#include "imualign/models/knee_2dof.h"
#include "imualign/models/two_axes.h"
#include "imualign/models/two_axes_uncertainty.h"
#include "knee_motion.h"
#include "support/matchers.h"

namespace imualign {
namespace {

using ::testing::HasSubstr;
using testing::KneeMotion;
using testing::KneeMotionSpec;
using testing::SeededRng;

// A unit vector computed from finite inputs is unit to rounding (a few ulp); 1e-12 is far above that and far below
// any error that would matter.
constexpr double kUnitNormTol = 1e-12;
// Rates of this size have squares (1e400) beyond the largest double: the costs and J^T J would be infinite.
constexpr double kOverflowingRate = 1e200;

KneeMotion motion(int samples, std::uint64_t seed = 7) {
  SeededRng rng(seed);
  KneeMotionSpec spec;
  spec.samples = samples;
  spec.secondary_amplitude_rad = 0.3;
  return make_knee_motion(rng, spec);
}

template <typename F>
void expect_input_error(F&& f, const std::string& substring) {
  try {
    f();
    ADD_FAILURE() << "no InputError (expected one saying \"" << substring << "\")";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(substring));
  }
}

TEST(EstimatorEdgeCases, RatesWhoseSquaresOverflowAreRefused) {
  const KneeMotion m = motion(200);
  const Series3 huge_femur = m.omega_femur_in_sensor * kOverflowingRate;
  const Series3 huge_tibia = m.omega_tibia_in_sensor * kOverflowingRate;
  Series3 one_huge_sample = m.omega_femur_in_sensor;
  one_huge_sample(5, 0) = 1e300;
  using Pair = std::pair<const Series3*, const Series3*>;
  const RotationSeries& r = m.tibia_sensor_from_femur_sensor;
  // Beyond any gyroscope's range, they are refused by the physical limit (core/physical_limits.h).
  for (const auto& [wf, wt] : {Pair{&huge_femur, &huge_tibia}, Pair{&one_huge_sample, &m.omega_tibia_in_sensor}}) {
    expect_input_error([&] { estimate_hinge_norm(*wf, *wt); }, "physical range");
    expect_input_error([&] { estimate_hinge_rotation(*wf, *wt, r); }, "physical range");
    expect_input_error([&] { estimate_two_axes(*wf, *wt, r); }, "physical range");
    expect_input_error([&] { estimate_two_axes_pca(*wf, *wt, r); }, "physical range");
    expect_input_error([&] { estimate_knee_2dof(*wf, *wt, r); }, "physical range");
  }
}

// One sample no gyroscope reads, whose square does not overflow (1e150, and 1e154 just below overflow) or that
// is merely implausible (1000 rad/s, 57,000 deg/s): every estimator refuses it, naming the series and the sample.
// Before, all were fitted: on a 500-sample phantom window Eq. (2)'s femur axis moved by 61-72 deg (converged with
// the 1e150 sample), and the two-axes and 2-DoF models reported converged.
constexpr Eigen::Index kBadSample = 17;
TEST(EstimatorEdgeCases, ARateNoGyroscopeReadsIsRefusedNamingTheSeriesAndSample) {
  const KneeMotion m = motion(200);
  const RotationSeries& r = m.tibia_sensor_from_femur_sensor;
  for (const double bad : {1e150, -1e154, 1000.0}) {
    for (const bool femur : {true, false}) {
      SCOPED_TRACE(::testing::Message() << bad << (femur ? " femur" : " tibia"));
      Series3 wf = m.omega_femur_in_sensor, wt = m.omega_tibia_in_sensor;
      (femur ? wf : wt)(kBadSample, 1) = bad;
      const std::string named =
          std::string(femur ? "omega_femur_in_sensor" : "omega_tibia_in_sensor") + " sample 17 (0-based)";
      expect_input_error([&] { estimate_hinge_norm(wf, wt); }, named);
      expect_input_error([&] { estimate_hinge_rotation(wf, wt, r); }, named);
      expect_input_error([&] { estimate_two_axes(wf, wt, r); }, named);
      expect_input_error([&] { estimate_two_axes_pca(wf, wt, r); }, named);
      expect_input_error([&] { estimate_knee_2dof(wf, wt, r); }, named);
      expect_input_error([&] { two_axes_bootstrap_spread(wf, wt, r, {}, false, {}, {}); }, named);
      expect_input_error([&] { estimate_hinge_norm(wf, wt); }, "physical range of +-69.8 rad/s (4000 deg/s)");
    }
  }
}

// The limit itself is a reading: a sample at +-kMaxGyroscope_rad_s in every component is fitted, not refused.
TEST(EstimatorEdgeCases, ARateAtThePhysicalLimitIsAccepted) {
  const KneeMotion m = motion(200);
  Series3 wf = m.omega_femur_in_sensor;
  wf.row(kBadSample) << kMaxGyroscope_rad_s, -kMaxGyroscope_rad_s, kMaxGyroscope_rad_s;
  const RotationSeries& r = m.tibia_sensor_from_femur_sensor;
  EXPECT_NO_THROW(estimate_hinge_norm(wf, m.omega_tibia_in_sensor));
  EXPECT_NO_THROW(estimate_hinge_rotation(wf, m.omega_tibia_in_sensor, r));
  EXPECT_NO_THROW(estimate_two_axes(wf, m.omega_tibia_in_sensor, r));
  EXPECT_NO_THROW(estimate_knee_2dof(wf, m.omega_tibia_in_sensor, r));
}

// The accelerometer term's specific force beyond +-32 g (a 1e150 sample) is refused by name, also in a window
// without motion; before, it was fitted into the joint positions.
TEST(EstimatorEdgeCases, AnAccelerationNoAccelerometerReadsIsRefusedByName) {
  const Eigen::Index n = 50;
  const Series3 still = Series3::Zero(n, 3);
  const RotationSeries identity(static_cast<std::size_t>(n), Eigen::Quaterniond::Identity());
  HingeOptions o;
  o.accelerometer_weight = 0.3;
  for (const double bad : {1e150, -400.0}) {
    SCOPED_TRACE(bad);
    HingeAccelerometers acc{Series3::Zero(n, 3), Series3::Zero(n, 3), Series3::Zero(n, 3), Series3::Zero(n, 3)};
    acc.acc_tibia_in_sensor(3, 2) = bad;
    expect_input_error([&] { estimate_hinge_norm(still, still, acc, o); }, "acc_tibia_in_sensor sample 3 (0-based)");
    expect_input_error([&] { estimate_hinge_rotation(still, still, identity, acc, o); },
                       "beyond the accelerometer's physical range");
  }
}

TEST(EstimatorEdgeCases, InitialAxesWhoseNormOverflowsAreRefused) {
  // 1e200 is finite, but its squared norm is not: normalised it would be the zero vector, reported as the axis.
  const Eigen::Vector3d huge = Eigen::Vector3d::Constant(1e200);
  HingeOptions h;
  h.initial_axis_femur = huge;
  h.initial_axis_tibia = Eigen::Vector3d::UnitX();
  expect_input_error([&] { h.validate(); }, "initial axes");
  Knee2DofOptions k;
  k.initial_axis_femur = Eigen::Vector3d::UnitX();
  k.initial_axis_tibia = huge;
  expect_input_error([&] { k.validate(); }, "initial axes");
}

TEST(EstimatorEdgeCases, BlockSizeBeyondTheWindowIsOneShortBlock) {
  // A block larger than the window (here the largest int) is one block: not enough for an axis, and neither an
  // allocation of block_size samples nor an overflow of (block_size + 1) / 2.
  const KneeMotion m = motion(60);
  TwoAxesOptions o;
  o.block_size = std::numeric_limits<int>::max();
  for (const bool batch : {false, true}) {
    SCOPED_TRACE(batch ? "pca" : "iterative");
    const TwoAxesResult r = batch ? estimate_two_axes_pca(m.omega_femur_in_sensor, m.omega_tibia_in_sensor,
                                                          m.tibia_sensor_from_femur_sensor, o)
                                  : estimate_two_axes(m.omega_femur_in_sensor, m.omega_tibia_in_sensor,
                                                      m.tibia_sensor_from_femur_sensor, o);
    EXPECT_FALSE(r.identifiable);
    EXPECT_FALSE(r.converged);
    EXPECT_THAT(r.termination, HasSubstr("not identifiable"));
  }
}

TEST(EstimatorEdgeCases, ConsensusOfHugeAndTinyAxesIsAUnitAxis) {
  // Finite non-zero axes whose squared norm overflows (1e200) or underflows (1e-200, a denormal) are still axes.
  for (const double scale : {1e200, 1e-200, 4e-320}) {
    SCOPED_TRACE(scale);
    const Eigen::Vector3d a = scale * Eigen::Vector3d(1.0, 0.0, 0.0);
    const Eigen::Vector3d b = scale * Eigen::Vector3d(1.0, 0.0, 0.0);
    const AxisConsensusResult r = axis_consensus({a, b});
    ASSERT_TRUE(r.found);
    EXPECT_EQ(r.windows_used, 2);
    ASSERT_TRUE(r.axis.allFinite());
    EXPECT_NEAR(r.axis.norm(), 1.0, kUnitNormTol);
    EXPECT_NEAR(r.axis.x(), 1.0, kUnitNormTol);
  }
}

TEST(EstimatorEdgeCases, BootstrapSpreadOfAShortWindowStillChecksItsInputs) {
  // Fewer samples than one block give the cap without a bootstrap, but broken inputs are still broken.
  const KneeMotion m = motion(10);
  const Series3& wf = m.omega_femur_in_sensor;
  const Series3& wt = m.omega_tibia_in_sensor;
  const RotationSeries& r = m.tibia_sensor_from_femur_sensor;
  const TwoAxesSpread ok = two_axes_bootstrap_spread(wf, wt, r, {}, false, {}, {});
  EXPECT_EQ(ok.femur_sd_deg, kMaxAxisSdDeg);
  EXPECT_EQ(ok.tibia_sd_deg, kMaxAxisSdDeg);
  EXPECT_EQ(ok.replicates, 0);
  const Series3 short_tibia = wt.topRows(7);
  expect_input_error([&] { two_axes_bootstrap_spread(wf, short_tibia, r, {}, false, {}, {}); }, "tibia samples");
  Series3 nan_femur = wf;
  nan_femur(2, 1) = std::numeric_limits<double>::quiet_NaN();
  expect_input_error([&] { two_axes_bootstrap_spread(nan_femur, wt, r, {}, true, {}, {}); }, "non-finite");
  BlockBootstrapOptions no_replicates;
  no_replicates.replicates = 0;
  expect_input_error([&] { two_axes_bootstrap_spread(wf, wt, r, {}, false, {}, no_replicates); }, "replicates");
  TwoAxesOptions no_gain;
  no_gain.low_pass_gain = 0.0;
  expect_input_error([&] { two_axes_bootstrap_spread(wf, wt, r, {}, false, no_gain, {}); }, "low_pass_gain");
}

TEST(EstimatorEdgeCases, AccelerometerInputsAreCheckedAlsoInAWindowWithoutMotion) {
  // With the accelerometer term on, NaN or mis-sized accelerometer series are broken inputs whether or not the
  // gyroscopes moved; before, a still window returned "no motion" and never looked at them.
  const Eigen::Index n = 50;
  const Series3 still = Series3::Zero(n, 3);
  const RotationSeries identity(static_cast<std::size_t>(n), Eigen::Quaterniond::Identity());
  HingeAccelerometers nan_acc{Series3::Zero(n, 3), Series3::Zero(n, 3), Series3::Zero(n, 3), Series3::Zero(n, 3)};
  nan_acc.acc_tibia_in_sensor(3, 2) = std::numeric_limits<double>::quiet_NaN();
  const HingeAccelerometers short_acc{Series3::Zero(n - 1, 3), Series3::Zero(n, 3), Series3::Zero(n, 3),
                                      Series3::Zero(n, 3)};
  for (const auto form : {AccelerometerResiduals::joint_centre, AccelerometerResiduals::raw_projection}) {
    HingeOptions o;
    o.accelerometer_weight = 0.3;
    o.accelerometer_residuals = form;
    expect_input_error([&] { estimate_hinge_norm(still, still, nan_acc, o); }, "non-finite accelerometer");
    expect_input_error([&] { estimate_hinge_rotation(still, still, identity, nan_acc, o); },
                       "non-finite accelerometer");
    expect_input_error([&] { estimate_hinge_norm(still, still, short_acc, o); }, "samples of the gyroscope series");
    expect_input_error([&] { estimate_hinge_rotation(still, still, identity, short_acc, o); },
                       "samples of the gyroscope series");
  }
}

TEST(EstimatorEdgeCases, FreeFallAccelerometersInAStillOrFewSampleWindowAreNotIdentifiable) {
  // All-zero accelerometers (free fall) add no information: a window without motion stays "no motion", and one of
  // 1 to 3 samples (fewer Eq. (2) rows than the 4 axis parameters) is not identifiable, in both residual forms.
  const KneeMotion m = motion(3);
  for (const auto form : {AccelerometerResiduals::joint_centre, AccelerometerResiduals::raw_projection}) {
    HingeOptions o;
    o.accelerometer_weight = 0.3;
    o.accelerometer_residuals = form;
    for (int n = 1; n <= 3; ++n) {
      SCOPED_TRACE(::testing::Message() << "samples " << n);
      const Series3 wf = m.omega_femur_in_sensor.topRows(n), wt = m.omega_tibia_in_sensor.topRows(n);
      const HingeAccelerometers free_fall{Series3::Zero(n, 3), Series3::Zero(n, 3), Series3::Zero(n, 3),
                                          Series3::Zero(n, 3)};
      const HingeResult r = estimate_hinge_norm(wf, wt, free_fall, o);
      EXPECT_FALSE(r.identifiable);
      EXPECT_TRUE(r.axis_femur_in_sensor.allFinite());
      EXPECT_TRUE(r.axis_tibia_in_sensor.allFinite());
      EXPECT_TRUE(std::isfinite(r.final_cost));
    }
    const Series3 still = Series3::Zero(40, 3);
    const HingeAccelerometers free_fall{still, still, still, still};
    const HingeResult r = estimate_hinge_norm(still, still, free_fall, o);
    EXPECT_FALSE(r.identifiable);
    EXPECT_THAT(r.termination, HasSubstr("no motion"));
  }
}

}  // namespace
}  // namespace imualign
