// axis_sd_deg of the least-squares models against Monte Carlo truth, and the two-axes bootstrap spread.
#include "imualign/models/axis_uncertainty.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "imualign/core/error.h"

#include "imualign/models/block_bootstrap.h"
#include "imualign/models/gauss_newton.h"
#include "imualign/models/hinge.h"
#include "imualign/models/knee_2dof.h"
#include "imualign/models/two_axes_uncertainty.h"
#include "knee_motion.h"

namespace imualign {
namespace {

using testing::KneeMotion;
using testing::KneeMotionSpec;
using testing::SeededRng;

// White gyroscope noise of 0.02 rad/s on ~1 rad/s rates: errors of a few hundredths of a degree, well inside the
// linear regime in which sigma^2 (J^T J)^-1 is the covariance.
constexpr double kNoiseRadS = 0.02;
// Noise replicates per Monte Carlo check: the RMS of 200 draws is within ~5 % (1 / sqrt(2 * 200)) of its
// expectation.
constexpr int kReplicates = 200;
// Predicted RMS angle / Monte Carlo RMS angle: 1 in expectation; 5 % Monte Carlo error and the spread of the
// per-replicate prediction make [0.8, 1.25] a four-sigma band.
constexpr double kLowRatio = 0.8;
constexpr double kHighRatio = 1.25;

KneeMotion clean_motion(std::uint64_t seed, double secondary) {
  SeededRng rng(seed);
  KneeMotionSpec spec;
  spec.secondary_amplitude_rad = secondary;
  return testing::make_knee_motion(rng, spec);
}

KneeMotion with_noise(const KneeMotion& clean, SeededRng& rng, double sd) {
  KneeMotion m = clean;
  for (Eigen::Index t = 0; t < m.omega_femur_in_sensor.rows(); ++t)
    for (int c = 0; c < 3; ++c) {
      m.omega_femur_in_sensor(t, c) += rng.normal(sd);
      m.omega_tibia_in_sensor(t, c) += rng.normal(sd);
    }
  return m;
}

struct MonteCarlo {
  double rms_error_deg = 0.0;      ///< RMS over replicates of the angle to the truth
  double mean_predicted_deg = 0.0;  ///< mean over replicates of the predicted axis_sd_deg
};

// The femur axis of a hinge model over kReplicates noise draws on one clean motion.
template <typename Fit>
void expect_hinge_sd_matches_monte_carlo(std::uint64_t motion_seed, std::uint64_t noise_seed, Fit fit) {
  const KneeMotion clean = clean_motion(motion_seed, 0.0);
  SeededRng rng(noise_seed);
  MonteCarlo mc;
  for (int r = 0; r < kReplicates; ++r) {
    const HingeResult h = fit(with_noise(clean, rng, kNoiseRadS));
    const double e = axis_angle_deg(h.axis_femur_in_sensor, clean.hinge_in_femur_sensor);
    mc.rms_error_deg += e * e / kReplicates;
    mc.mean_predicted_deg +=
        axis_sd_deg(h.normal_matrix, true, residual_variance(h.final_cost, h.residual_rows)) / kReplicates;
  }
  mc.rms_error_deg = std::sqrt(mc.rms_error_deg);
  const double ratio = mc.mean_predicted_deg / mc.rms_error_deg;
  EXPECT_GT(ratio, kLowRatio) << mc.mean_predicted_deg << " vs " << mc.rms_error_deg;
  EXPECT_LT(ratio, kHighRatio) << mc.mean_predicted_deg << " vs " << mc.rms_error_deg;
}

TEST(AxisUncertainty, HingeRotationFemurAxisSdMatchesMonteCarlo) {
  expect_hinge_sd_matches_monte_carlo(11, 99, [](const KneeMotion& m) {
    return estimate_hinge_rotation(m.omega_femur_in_sensor, m.omega_tibia_in_sensor, m.tibia_sensor_from_femur_sensor);
  });
}

TEST(AxisUncertainty, HingeNormFemurAxisSdMatchesMonteCarlo) {
  expect_hinge_sd_matches_monte_carlo(
      12, 98, [](const KneeMotion& m) { return estimate_hinge_norm(m.omega_femur_in_sensor, m.omega_tibia_in_sensor); });
}

TEST(AxisUncertainty, Knee2DofBothAxesSdMatchMonteCarlo) {
  const KneeMotion clean = clean_motion(13, 0.3);
  SeededRng rng(97);
  MonteCarlo femur, tibia;
  for (int r = 0; r < kReplicates; ++r) {
    const KneeMotion m = with_noise(clean, rng, kNoiseRadS);
    const Knee2DofResult k =
        estimate_knee_2dof(m.omega_femur_in_sensor, m.omega_tibia_in_sensor, m.tibia_sensor_from_femur_sensor);
    const double variance = residual_variance(k.final_cost, k.samples_used);
    const double ef = axis_angle_deg(k.axis_femur_in_sensor, clean.hinge_in_femur_sensor);
    const double et = axis_angle_deg(k.axis_tibia_in_sensor, clean.secondary_in_tibia_sensor);
    femur.rms_error_deg += ef * ef / kReplicates;
    tibia.rms_error_deg += et * et / kReplicates;
    femur.mean_predicted_deg += axis_sd_deg(k.normal_matrix, true, variance) / kReplicates;
    tibia.mean_predicted_deg += axis_sd_deg(k.normal_matrix, false, variance) / kReplicates;
  }
  for (MonteCarlo* mc : {&femur, &tibia}) {
    mc->rms_error_deg = std::sqrt(mc->rms_error_deg);
    const double ratio = mc->mean_predicted_deg / mc->rms_error_deg;
    EXPECT_GT(ratio, kLowRatio) << mc->mean_predicted_deg << " vs " << mc->rms_error_deg;
    EXPECT_LT(ratio, kHighRatio) << mc->mean_predicted_deg << " vs " << mc->rms_error_deg;
  }
}

TEST(AxisUncertainty, UnconstrainedAxisGetsTheCapAndNoVarianceGivesNaN) {
  Eigen::Matrix4d jtj = Eigen::Matrix4d::Identity();
  jtj(3, 3) = 0.0;  // one tibia direction free
  EXPECT_EQ(axis_sd_deg(jtj, false, 1e-4), kMaxAxisSdDeg);
  EXPECT_LT(axis_sd_deg(jtj, true, 1e-4), kMaxAxisSdDeg);
  EXPECT_TRUE(std::isnan(axis_sd_deg(jtj, true, residual_variance(1.0, 4.0))));
  // Identity information, sigma^2 = 1e-4: sqrt(1e-4 * 2) rad.
  EXPECT_NEAR(axis_sd_deg(Eigen::Matrix4d::Identity(), true, 1e-4), std::sqrt(2e-4) * 180.0 / M_PI, 1e-12);
  EXPECT_DOUBLE_EQ(residual_variance(3.0, 10.0), 1.0);
}

TEST(AxisUncertainty, ANegativeCostOrVarianceIsRefusedNotReadAsCertainty) {
  // A negative variance was clamped to 0: an axis known to 0 deg from a broken input.
  EXPECT_THROW(residual_variance(-1.0, 100.0), InputError);
  EXPECT_THROW(axis_sd_deg(Eigen::Matrix4d::Identity(), true, -1e-3), InputError);
  EXPECT_THROW(axis_sd_deg(Eigen::Matrix4d::Identity(), false, -std::numeric_limits<double>::infinity()), InputError);
  EXPECT_EQ(residual_variance(0.0, 100.0), 0.0);  // a perfect fit is a variance of 0, not an error
}

TEST(BlockBootstrap, ReplicatesAreConsecutiveBlocksInRangeAndSeeded) {
  BlockBootstrapOptions o;
  o.block_size = 21;
  o.replicates = 10;
  const auto a = moving_block_indices(100, o);
  ASSERT_EQ(a.size(), 10u);
  for (const auto& r : a) {
    ASSERT_EQ(r.size(), 100u);
    for (std::size_t i = 0; i < r.size(); ++i) {
      EXPECT_GE(r[i], 0);
      EXPECT_LT(r[i], 100);
      if (i % 21 != 0) {
        EXPECT_EQ(r[i], r[i - 1] + 1) << "inside a block the indices are consecutive";
      }
    }
  }
  EXPECT_EQ(moving_block_indices(100, o), a);
  o.seed += 1;
  EXPECT_NE(moving_block_indices(100, o), a);
  EXPECT_THROW(moving_block_indices(20, o), InputError);
}

TEST(BlockBootstrap, TheSamplerGivesThePinnedSplitMix64SequenceOneReplicateAtATime) {
  // Block starts of the first two replicates of 100 samples in blocks of 21 (80 possible starts) from seed 2021,
  // computed independently of this code (SplitMix64 in Python): a replicate is 5 blocks, the last cut to 16.
  const std::vector<Eigen::Index> first_starts = {55, 43, 12, 45, 75}, second_starts = {35, 28, 37, 28, 73};
  BlockBootstrapOptions o;
  o.block_size = 21;
  o.replicates = 3;
  o.seed = 2021;
  MovingBlockSampler sampler(100, o);
  std::vector<Eigen::Index> r;
  for (const auto& starts : {first_starts, second_starts}) {
    ASSERT_TRUE(sampler.next(r));
    ASSERT_EQ(r.size(), 100u);
    for (std::size_t b = 0; b < starts.size(); ++b) EXPECT_EQ(r[21 * b], starts[b]) << "block " << b;
  }
  ASSERT_TRUE(sampler.next(r));
  const std::vector<Eigen::Index> third = r;
  EXPECT_FALSE(sampler.next(r));
  EXPECT_EQ(r, third);  // untouched after the last
  EXPECT_EQ(moving_block_indices(100, o).back(), third);
}

TEST(TwoAxesSpread, GrowsWithNoiseAndIsTheCapForAnAxisWithoutMotion) {
  // A pure hinge: l's spread then comes from the noise alone (an axial rotation would add the spread of the
  // dominant direction between blocks of the motion itself).
  const KneeMotion clean = clean_motion(14, 0.0);
  SeededRng rng(5);
  BlockBootstrapOptions bootstrap;
  double previous = -1.0;
  for (double sd : {0.01, 0.1, 0.5}) {
    const KneeMotion m = with_noise(clean, rng, sd);
    const TwoAxesResult a =
        estimate_two_axes_pca(m.omega_femur_in_sensor, m.omega_tibia_in_sensor, m.tibia_sensor_from_femur_sensor);
    const TwoAxesSpread s = two_axes_bootstrap_spread(m.omega_femur_in_sensor, m.omega_tibia_in_sensor,
                                                      m.tibia_sensor_from_femur_sensor, a, true, {}, bootstrap);
    EXPECT_EQ(s.replicates, bootstrap.replicates);
    EXPECT_GT(s.femur_sd_deg, previous);
    previous = s.femur_sd_deg;
  }
  // A pure hinge leaves k without a remainder: every replicate's k is unidentifiable.
  const KneeMotion hinge = clean_motion(15, 0.0);
  const TwoAxesResult a = estimate_two_axes_pca(hinge.omega_femur_in_sensor, hinge.omega_tibia_in_sensor,
                                                hinge.tibia_sensor_from_femur_sensor);
  const TwoAxesSpread s = two_axes_bootstrap_spread(hinge.omega_femur_in_sensor, hinge.omega_tibia_in_sensor,
                                                    hinge.tibia_sensor_from_femur_sensor, a, true, {}, bootstrap);
  EXPECT_DOUBLE_EQ(s.tibia_sd_deg, kMaxAxisSdDeg);
  EXPECT_LT(s.femur_sd_deg, 0.01);
}

}  // namespace
}  // namespace imualign
