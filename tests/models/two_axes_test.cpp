#include "imualign/models/two_axes.h"

#include <limits>

#include "imualign/core/error.h"
#include "imualign/models/block_bootstrap.h"
#include "knee_motion.h"
#include "support/matchers.h"

namespace imualign {
namespace {

using testing::AxisNearDeg;
using ::testing::HasSubstr;
using testing::KneeMotion;
using testing::KneeMotionSpec;
using testing::SeededRng;

// Exact hinge data: every relative rate is parallel to l, so both estimators are exact up to rounding (~1e-12 deg).
constexpr double kExactAxisTolDeg = 0.01;
// 0.01 rad/s gyroscope noise: PCA weights samples by rate^2 (observed <= 0.05 deg); the iterative estimator weights
// every normalised sample equally, so slow noisy samples count as much as fast ones, and its low-pass forgets early
// blocks (effective memory ~1/g = 5 blocks ~ 100 samples): observed <= 0.16 deg, hence the looser bound.
constexpr double kNoiseRadS = 0.01;
constexpr double kNoisyPcaTolDeg = 0.2;
constexpr double kNoisyIterativeTolDeg = 0.5;
// Concurrent flexion (0.5 rad) and secondary rotation (0.02 rad, faster): Eq. (4)'s l is the dominant direction of
// omega_r only up to the correlation of the two rates over the window, a bias of about (secondary / flexion rate)
// x correlation that grows linearly with the secondary amplitude (observed over seeds 1-6: PCA l 2.0, k 2.1 deg;
// iterative l 1.6, k 4.0 deg). This is a property of the criterion, not of the solver; the bounds add 50 %.
constexpr double kConcurrentSecondaryRad = 0.02;
constexpr double kConcurrentPcaTolDeg = 3.0;
constexpr double kConcurrentIterativeTolDeg = 6.0;
// Re-expressing the frames changes only rounding.
constexpr double kInvarianceTolDeg = 1e-8;

KneeMotion motion(std::uint64_t seed, KneeMotionSpec spec = {}) {
  SeededRng rng(seed);
  return make_knee_motion(rng, spec);
}

TwoAxesResult pca(const KneeMotion& m, const TwoAxesOptions& o = {}) {
  return estimate_two_axes_pca(m.omega_femur_in_sensor, m.omega_tibia_in_sensor, m.tibia_sensor_from_femur_sensor, o);
}
TwoAxesResult iterative(const KneeMotion& m, const TwoAxesOptions& o = {}) {
  return estimate_two_axes(m.omega_femur_in_sensor, m.omega_tibia_in_sensor, m.tibia_sensor_from_femur_sensor, o);
}

TEST(TwoAxes, ExactHingeGivesTheFlexionAxisButNoTibiaAxis) {
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    const KneeMotion m = motion(seed);
    for (const bool batch : {true, false}) {
      SCOPED_TRACE(batch ? "pca" : "iterative");
      const TwoAxesResult r = batch ? pca(m) : iterative(m);
      EXPECT_TRUE(r.femur_axis_identifiable) << r.termination;
      EXPECT_THAT(r.axis_femur_in_sensor, AxisNearDeg(m.hinge_in_femur_sensor, kExactAxisTolDeg));
      // A pure hinge leaves no remainder: k is undefined and must not be reported as identified.
      EXPECT_FALSE(r.tibia_axis_identifiable);
      EXPECT_FALSE(r.identifiable);
      EXPECT_THAT(r.termination, HasSubstr("tibia axis k"));
      EXPECT_LT(r.residual_rms, 1e-9);
    }
  }
}

TEST(TwoAxesPca, RecoversBothAxesWhenFlexionAndSecondaryRotationAlternate) {
  // Flexion in the first half, rotation about the tibia-fixed k (orthogonal to the hinge) in the second: no
  // cross terms in the scatter, so l is exact, and the remainder in the tibia frame is exactly along k.
  KneeMotionSpec spec;
  spec.secondary_amplitude_rad = 0.08;  // slower than flexion, so l stays the dominant direction
  spec.phase_split = 0.5;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    const KneeMotion m = motion(seed, spec);
    const TwoAxesResult r = pca(m);
    EXPECT_TRUE(r.converged && r.identifiable) << r.termination;
    EXPECT_THAT(r.axis_femur_in_sensor, AxisNearDeg(m.hinge_in_femur_sensor, kExactAxisTolDeg));
    EXPECT_THAT(r.axis_tibia_in_sensor, AxisNearDeg(m.secondary_in_tibia_sensor, kExactAxisTolDeg));
  }
}

TEST(TwoAxes, RecoversBothAxesWithConcurrentSecondaryRotation) {
  KneeMotionSpec spec;
  spec.secondary_amplitude_rad = kConcurrentSecondaryRad;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    const KneeMotion m = motion(seed, spec);
    const TwoAxesResult p = pca(m);
    const TwoAxesResult it = iterative(m);
    EXPECT_TRUE(p.converged && p.identifiable) << p.termination;
    EXPECT_TRUE(it.converged && it.identifiable) << it.termination;
    EXPECT_THAT(p.axis_femur_in_sensor, AxisNearDeg(m.hinge_in_femur_sensor, kConcurrentPcaTolDeg));
    EXPECT_THAT(p.axis_tibia_in_sensor, AxisNearDeg(m.secondary_in_tibia_sensor, kConcurrentPcaTolDeg));
    EXPECT_THAT(it.axis_femur_in_sensor, AxisNearDeg(m.hinge_in_femur_sensor, kConcurrentIterativeTolDeg));
    EXPECT_THAT(it.axis_tibia_in_sensor, AxisNearDeg(m.secondary_in_tibia_sensor, kConcurrentIterativeTolDeg));
    // PCA is the optimum of the "l explains most of omega_r" criterion: the iterative l cannot explain more.
    EXPECT_LE(p.final_cost, it.final_cost * (1.0 + 1e-12));
  }
}

TEST(TwoAxes, NoisyHingeWithinBound) {
  KneeMotionSpec spec;
  spec.noise_rad_s = kNoiseRadS;
  for (std::uint64_t seed = 11; seed <= 20; ++seed) {
    const KneeMotion m = motion(seed, spec);
    const TwoAxesResult p = pca(m);
    const TwoAxesResult it = iterative(m);
    EXPECT_TRUE(p.femur_axis_identifiable) << p.termination;
    EXPECT_TRUE(it.femur_axis_identifiable) << it.termination;
    EXPECT_THAT(p.axis_femur_in_sensor, AxisNearDeg(m.hinge_in_femur_sensor, kNoisyPcaTolDeg));
    EXPECT_THAT(it.axis_femur_in_sensor, AxisNearDeg(m.hinge_in_femur_sensor, kNoisyIterativeTolDeg));
    // Noise alone leaves no dominant remainder direction: k must not be claimed.
    EXPECT_FALSE(p.tibia_axis_identifiable) << p.termination;
  }
}

TEST(TwoAxes, EstimatesRotateWithTheSensorFrames) {
  KneeMotionSpec spec;
  spec.secondary_amplitude_rad = kConcurrentSecondaryRad;
  spec.noise_rad_s = kNoiseRadS;
  SeededRng rng(21);
  const KneeMotion m = motion(22, spec);
  const Eigen::Quaterniond qf = rng.rotation(), qt = rng.rotation();
  const KneeMotion mr = testing::reexpress(m, qf, qt);
  for (const bool batch : {true, false}) {
    const TwoAxesResult a = batch ? pca(m) : iterative(m);
    const TwoAxesResult b = batch ? pca(mr) : iterative(mr);
    EXPECT_THAT(b.axis_femur_in_sensor, AxisNearDeg(Eigen::Vector3d(qf * a.axis_femur_in_sensor), kInvarianceTolDeg));
    EXPECT_THAT(b.axis_tibia_in_sensor, AxisNearDeg(Eigen::Vector3d(qt * a.axis_tibia_in_sensor), kInvarianceTolDeg));
    EXPECT_EQ(b.identifiable, a.identifiable);
  }
}

void expect_not_confident(const TwoAxesResult& r) {
  EXPECT_FALSE(r.identifiable) << r.termination;
  EXPECT_THAT(r.termination, HasSubstr("not identifiable"));
}

TEST(TwoAxes, NoMotionIsNotIdentifiable) {
  KneeMotionSpec spec;
  spec.femur_amplitude_rad = 0.0;
  spec.flexion_amplitude_rad = 0.0;
  spec.noise_rad_s = 0.005;
  const KneeMotion m = motion(31, spec);
  for (const TwoAxesResult& r : {pca(m), iterative(m)}) {
    expect_not_confident(r);
    EXPECT_FALSE(r.converged);
    EXPECT_FALSE(r.femur_axis_identifiable);
    EXPECT_THAT(r.termination, HasSubstr("no motion"));
  }
}

TEST(TwoAxes, PureCommonRotationIsNotIdentifiable) {
  KneeMotionSpec spec;
  spec.flexion_amplitude_rad = 0.0;
  spec.noise_rad_s = 0.005;
  const KneeMotion m = motion(32, spec);
  for (const TwoAxesResult& r : {pca(m), iterative(m)}) {
    expect_not_confident(r);
    EXPECT_FALSE(r.femur_axis_identifiable);
    EXPECT_THAT(r.termination, HasSubstr("no relative rotation"));
  }
}

TEST(TwoAxes, OneBoneHeldStillDoesNotGiveATibiaAxis) {
  // Only relative motion enters Eq. (4): a still bone with a hinge-only knee still identifies l, but not k.
  for (const bool tibia_still : {false, true}) {
    KneeMotionSpec spec;
    spec.femur_amplitude_rad = tibia_still ? 0.8 : 0.0;
    spec.tibia_still = tibia_still;
    spec.noise_rad_s = 0.005;
    const KneeMotion m = motion(33, spec);
    for (const TwoAxesResult& r : {pca(m), iterative(m)}) {
      expect_not_confident(r);
      EXPECT_FALSE(r.tibia_axis_identifiable);
      EXPECT_TRUE(r.femur_axis_identifiable) << r.termination;
      EXPECT_THAT(r.axis_femur_in_sensor, AxisNearDeg(m.hinge_in_femur_sensor, kNoisyIterativeTolDeg));
    }
  }
}

TEST(TwoAxes, IsotropicRelativeRotationHasNoDominantAxis) {
  // Relative rates spread evenly over all directions: no l to find.
  SeededRng rng(34);
  const int n = 500;
  Series3 wf = Series3::Zero(n, 3), wt(n, 3);
  RotationSeries r(n, Eigen::Quaterniond::Identity());
  for (int t = 0; t < n; ++t) wt.row(t) = rng.unit_vector().transpose();
  const TwoAxesResult p = estimate_two_axes_pca(wf, wt, r);
  const TwoAxesResult it = estimate_two_axes(wf, wt, r);
  for (const TwoAxesResult& res : {p, it}) {
    expect_not_confident(res);
    EXPECT_FALSE(res.femur_axis_identifiable);
    EXPECT_THAT(res.termination, HasSubstr("no dominant"));
  }
}

TEST(TwoAxes, ResampledRatesGiveTheResultOfTheResampledInputsBitForBit) {
  // The bootstrap indexes the rates of the window instead of estimating resampled inputs from scratch: the axes,
  // counts, ratios and flags must be the same, to the bit.
  KneeMotionSpec spec;
  spec.noise_rad_s = kNoiseRadS;
  spec.secondary_amplitude_rad = 0.2;
  const KneeMotion m = motion(77, spec);
  const TwoAxesRates rates =
      two_axes_rates(m.omega_femur_in_sensor, m.omega_tibia_in_sensor, m.tibia_sensor_from_femur_sensor);
  BlockBootstrapOptions bootstrap;
  bootstrap.replicates = 10;
  const Eigen::Index n = m.omega_femur_in_sensor.rows();
  for (const std::vector<Eigen::Index>& idx : moving_block_indices(n, bootstrap)) {
    Series3 wf(n, 3), wt(n, 3);
    RotationSeries rel(static_cast<std::size_t>(n));
    for (Eigen::Index i = 0; i < n; ++i) {
      const Eigen::Index k = idx[static_cast<std::size_t>(i)];
      wf.row(i) = m.omega_femur_in_sensor.row(k);
      wt.row(i) = m.omega_tibia_in_sensor.row(k);
      rel[static_cast<std::size_t>(i)] = m.tibia_sensor_from_femur_sensor[static_cast<std::size_t>(k)];
    }
    for (const bool batch : {false, true}) {
      const TwoAxesResult a = batch ? estimate_two_axes_pca(wf, wt, rel) : estimate_two_axes(wf, wt, rel);
      // The bootstrap's path, indexing the window's rates: the same axes, counts, ratios and flags.
      const TwoAxesResult c = estimate_two_axes_resampled(rates, idx, batch);
      EXPECT_EQ(a.axis_femur_in_sensor, c.axis_femur_in_sensor);
      EXPECT_EQ(a.axis_tibia_in_sensor, c.axis_tibia_in_sensor);
      EXPECT_EQ(a.femur_axis_identifiable, c.femur_axis_identifiable);
      EXPECT_EQ(a.tibia_axis_identifiable, c.tibia_axis_identifiable);
      EXPECT_EQ(a.identifiable, c.identifiable);
      EXPECT_EQ(a.converged, c.converged);
      EXPECT_EQ(a.eigenvalue_ratio, c.eigenvalue_ratio);
      EXPECT_EQ(a.remainder_eigenvalue_ratio, c.remainder_eigenvalue_ratio);
      EXPECT_EQ(a.iterations, c.iterations);
      EXPECT_EQ(a.tibia_iterations, c.tibia_iterations);
      EXPECT_EQ(a.remainder_samples_used, c.remainder_samples_used);
    }
  }
  EXPECT_THROW(estimate_two_axes_resampled(rates, {0, -1}, false), InputError);
}

TEST(TwoAxes, BrokenInputsThrow) {
  const KneeMotion m = motion(41);
  const Series3 short_tibia = m.omega_tibia_in_sensor.topRows(10);
  EXPECT_THROW(estimate_two_axes(m.omega_femur_in_sensor, short_tibia, m.tibia_sensor_from_femur_sensor), InputError);
  RotationSeries short_r(m.tibia_sensor_from_femur_sensor.begin(), m.tibia_sensor_from_femur_sensor.begin() + 10);
  EXPECT_THROW(estimate_two_axes_pca(m.omega_femur_in_sensor, m.omega_tibia_in_sensor, short_r), InputError);
  TwoAxesOptions bad;
  bad.low_pass_gain = 0.0;
  EXPECT_THROW(bad.validate(), InputError);
}

}  // namespace
}  // namespace imualign
