#include "imualign/models/hinge.h"

#include <cmath>
#include <limits>

#include "imualign/core/error.h"
#include "knee_motion.h"
#include "support/matchers.h"

namespace imualign {
namespace {

using testing::AxisNearDeg;
using testing::DirectionNearDeg;
using ::testing::HasSubstr;
using testing::KneeMotion;
using testing::KneeMotionSpec;
using testing::SeededRng;

// Issue 3 requires < 0.01 deg on exact data; the solvers reach ~1e-7 deg, so this bound has a wide margin.
constexpr double kExactAxisTolDeg = 0.01;
// 0.01 rad/s white noise on ~1 rad/s rates over 500 samples: observed errors up to ~0.12 deg (Eq. 2) and ~0.03 deg
// (Eq. 3); the bound leaves a margin of ~2.5x for other seeds.
constexpr double kNoiseRadS = 0.01;
constexpr double kNoisyAxisTolDeg = 0.3;
// Central differences with h = 1e-6 have truncation error ~h^2 and rounding ~1e-16/h relative: both << 1e-6.
constexpr double kFiniteDifferenceStep = 1e-6;
constexpr double kJacobianRelTol = 1e-6;
// Gauss-Newton and NLopt stop at relative cost decreases of 1e-10 and 1e-15 at a quadratic minimum: the axes then
// agree to ~1e-5 deg and the costs to ~1e-10 relative; the required bounds are those of the brief.
constexpr double kSolverAgreementDeg = 0.01;
constexpr double kSolverAgreementCostRel = 1e-8;
// On exact data both loops stop at the rounding floor of a cost evaluation, 1e-14 of the signal energy
// (1/2 sum |w|^2, a few hundred (rad/s)^2 for these windows): costs of 1e-19 to 1e-12 are all "zero".
constexpr double kExactDataCostFloor = 1e-11;
// Re-expressed sensor frames give the same minimum up to the solvers' stopping precision (~1e-7 deg observed).
constexpr double kInvarianceTolDeg = 1e-4;
// The runner-up minimum is refined with the screening tolerance (relative decrease 1e-6), so its cost is known to
// about that precision.
constexpr double kRunnerUpCostRel = 1e-5;
// A local minimum counts as "stuck" when its cost exceeds the global one by this factor.
constexpr double kStuckCostFactor = 10.0;

KneeMotion motion(std::uint64_t seed, double noise = 0.0) {
  SeededRng rng(seed);
  KneeMotionSpec spec;
  spec.noise_rad_s = noise;
  return make_knee_motion(rng, spec);
}

HingeResult norm_fit(const KneeMotion& m, const HingeOptions& o = {}) {
  return estimate_hinge_norm(m.omega_femur_in_sensor, m.omega_tibia_in_sensor, o);
}
HingeResult rotation_fit(const KneeMotion& m, const HingeOptions& o = {}) {
  return estimate_hinge_rotation(m.omega_femur_in_sensor, m.omega_tibia_in_sensor, m.tibia_sensor_from_femur_sensor, o);
}

// Eq. (3) fixes the relative sign of the pair: j_T must follow j_F's sign.
void expect_signed_pair(const HingeResult& r, const KneeMotion& m, double tol_deg) {
  const double s = r.axis_femur_in_sensor.dot(m.hinge_in_femur_sensor) < 0.0 ? -1.0 : 1.0;
  EXPECT_THAT(Eigen::Vector3d(s * r.axis_femur_in_sensor), DirectionNearDeg(m.hinge_in_femur_sensor, tol_deg));
  EXPECT_THAT(Eigen::Vector3d(s * r.axis_tibia_in_sensor), DirectionNearDeg(m.hinge_in_tibia_sensor, tol_deg));
}

TEST(HingeNorm, RecoversAxesFromExactData) {
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    const KneeMotion m = motion(seed);
    const HingeResult r = norm_fit(m);
    EXPECT_TRUE(r.converged) << r.termination;
    EXPECT_TRUE(r.identifiable) << r.termination;
    EXPECT_THAT(r.axis_femur_in_sensor, AxisNearDeg(m.hinge_in_femur_sensor, kExactAxisTolDeg));
    EXPECT_THAT(r.axis_tibia_in_sensor, AxisNearDeg(m.hinge_in_tibia_sensor, kExactAxisTolDeg));
    EXPECT_NEAR(r.axis_femur_in_sensor.norm(), 1.0, 1e-12);
    EXPECT_EQ(r.samples_used, 500);
  }
}

TEST(HingeRotation, RecoversSignedAxesFromExactData) {
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    const KneeMotion m = motion(seed);
    const HingeResult r = rotation_fit(m);
    EXPECT_TRUE(r.converged) << r.termination;
    EXPECT_TRUE(r.identifiable) << r.termination;
    expect_signed_pair(r, m, kExactAxisTolDeg);
  }
}

TEST(Hinge, RecoversAxesFromNoisyDataWithinBound) {
  for (std::uint64_t seed = 11; seed <= 20; ++seed) {
    const KneeMotion m = motion(seed, kNoiseRadS);
    const HingeResult rn = norm_fit(m);
    EXPECT_TRUE(rn.converged && rn.identifiable) << rn.termination;
    EXPECT_THAT(rn.axis_femur_in_sensor, AxisNearDeg(m.hinge_in_femur_sensor, kNoisyAxisTolDeg));
    EXPECT_THAT(rn.axis_tibia_in_sensor, AxisNearDeg(m.hinge_in_tibia_sensor, kNoisyAxisTolDeg));
    // The residual of a correct fit is the noise: |e| ~ noise * sqrt(2) * (a factor <= 1 from the projection).
    EXPECT_LT(rn.residual_rms, 2.0 * kNoiseRadS);
    const HingeResult rr = rotation_fit(m);
    EXPECT_TRUE(rr.converged && rr.identifiable) << rr.termination;
    expect_signed_pair(rr, m, kNoisyAxisTolDeg);
  }
}

// Random (not hinge-consistent) data exercise every term of the Jacobian.
struct RandomData {
  Series3 wf, wt;
  RotationSeries r;
};
RandomData random_data(SeededRng& rng, int n) {
  RandomData d;
  d.wf.resize(n, 3);
  d.wt.resize(n, 3);
  for (int t = 0; t < n; ++t) {
    d.wf.row(t) = Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()).transpose();
    d.wt.row(t) = Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()).transpose();
    d.r.push_back(rng.rotation());
  }
  return d;
}

template <typename Residuals>
void expect_jacobian_matches_central_differences(const Residuals& residuals, const Eigen::Vector4d& x) {
  Eigen::VectorXd e;
  Eigen::MatrixXd jac;
  residuals(x, e, &jac);
  for (int k = 0; k < 4; ++k) {
    Eigen::Vector4d xp = x, xm = x;
    xp(k) += kFiniteDifferenceStep;
    xm(k) -= kFiniteDifferenceStep;
    Eigen::VectorXd ep, em;
    residuals(xp, ep, nullptr);
    residuals(xm, em, nullptr);
    const Eigen::VectorXd numeric = (ep - em) / (2.0 * kFiniteDifferenceStep);
    EXPECT_LT((jac.col(k) - numeric).norm(), kJacobianRelTol * jac.col(k).norm()) << "parameter " << k;
  }
}

TEST(HingeNorm, AnalyticJacobianMatchesCentralDifferences) {
  SeededRng rng(31);
  const RandomData d = random_data(rng, 50);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::Vector4d x(rng.uniform(-kPi, kPi), rng.uniform(-1.4, 1.4), rng.uniform(-kPi, kPi),
                            rng.uniform(-1.4, 1.4));
    expect_jacobian_matches_central_differences([&](const Eigen::Vector4d& xx, Eigen::VectorXd& e,
                                                    Eigen::MatrixXd* j) { hinge_norm_residuals(d.wf, d.wt, xx, e, j); },
                                                x);
  }
}

TEST(HingeRotation, AnalyticJacobianMatchesCentralDifferences) {
  SeededRng rng(32);
  const RandomData d = random_data(rng, 50);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::Vector4d x(rng.uniform(-kPi, kPi), rng.uniform(-1.4, 1.4), rng.uniform(-kPi, kPi),
                            rng.uniform(-1.4, 1.4));
    expect_jacobian_matches_central_differences(
        [&](const Eigen::Vector4d& xx, Eigen::VectorXd& e, Eigen::MatrixXd* j) {
          hinge_rotation_residuals(d.wf, d.wt, d.r, xx, e, j);
        },
        x);
  }
}

TEST(HingeNorm, VanishingCrossProductGivesZeroFiniteJacobianRow) {
  const Eigen::Vector4d x(0.3, -0.4, 1.1, 0.2);
  Series3 wf(2, 3), wt(2, 3);
  wf.row(0) = 2.0 * unit_from_spherical(0.3, -0.4).transpose();  // omega_F parallel to j_F: |w x j| = 0
  wf.row(1) = Eigen::RowVector3d(0.1, 0.7, -0.3);
  wt.row(0) = Eigen::RowVector3d(0.5, 0.2, 0.9);
  wt.row(1) = Eigen::RowVector3d(-0.4, 0.1, 0.6);
  Eigen::VectorXd e;
  Eigen::MatrixXd jac;
  hinge_norm_residuals(wf, wt, x, e, &jac);
  EXPECT_TRUE(jac.allFinite());
  EXPECT_EQ(jac(0, 0), 0.0);
  EXPECT_EQ(jac(0, 1), 0.0);
  EXPECT_NE(jac(0, 2), 0.0);  // the tibia part of the row is unaffected
}

TEST(Hinge, GaussNewtonAndNloptReachTheSameMinimum) {
  HingeOptions nlopt;
  nlopt.solver = HingeSolver::nlopt;
  for (std::uint64_t seed = 41; seed <= 44; ++seed) {
    const KneeMotion m = motion(seed, kNoiseRadS);  // noise: a non-zero minimum, so the cost comparison means something
    for (const bool with_rotation : {false, true}) {
      SCOPED_TRACE(with_rotation ? "Eq. 3" : "Eq. 2");
      const HingeResult gn = with_rotation ? rotation_fit(m) : norm_fit(m);
      const HingeResult nl = with_rotation ? rotation_fit(m, nlopt) : norm_fit(m, nlopt);
      EXPECT_TRUE(gn.converged) << gn.termination;
      EXPECT_TRUE(nl.converged) << nl.termination;
      EXPECT_THAT(nl.axis_femur_in_sensor, AxisNearDeg(gn.axis_femur_in_sensor, kSolverAgreementDeg));
      EXPECT_THAT(nl.axis_tibia_in_sensor, AxisNearDeg(gn.axis_tibia_in_sensor, kSolverAgreementDeg));
      EXPECT_NEAR(nl.final_cost, gn.final_cost, kSolverAgreementCostRel * gn.final_cost);
    }
  }
}

TEST(HingeRotation, ExactHessianReachesTheGaussNewtonMinima) {
  // The exact-Hessian steps near a minimum change how fast a start converges, not where: over windows of hinge and
  // of 2-DoF knees (model mismatch: large residuals), noise-free and noisy, planar and 3D femur motion, both loops
  // find the same minima. Where the data identify the axes: the same best minimum (or, where two minima tie in
  // cost to the solvers' precision, which a planar femur can make exact, the other one of them) and the same number
  // of distinct minima; everywhere: a cost no higher than plain Gauss-Newton's.
  HingeOptions plain;
  plain.exact_hessian = false;
  int windows = 0, identifiable = 0, faster = 0;
  for (std::uint64_t seed = 300; seed < 340; ++seed) {
    for (const double secondary : {0.0, 0.2}) {
      for (const int femur_rotations : {1, 3}) {
        SeededRng rng(seed);
        KneeMotionSpec spec;
        spec.noise_rad_s = seed % 2 == 0 ? kNoiseRadS : 0.0;
        spec.secondary_amplitude_rad = secondary;
        spec.femur_rotations = femur_rotations;
        const KneeMotion m = testing::make_knee_motion(rng, spec);
        SCOPED_TRACE(::testing::Message() << "seed " << seed << ", secondary " << secondary << ", femur rotations "
                                          << femur_rotations);
        const HingeResult newton = rotation_fit(m);
        const HingeResult gn = rotation_fit(m, plain);
        ++windows;
        EXPECT_LE(newton.final_cost, gn.final_cost * (1.0 + kSolverAgreementCostRel) + kExactDataCostFloor);
        if (!gn.identifiable) continue;  // a flat valley: neither loop need converge along it
        ++identifiable;
        EXPECT_TRUE(newton.converged) << newton.termination;
        EXPECT_TRUE(newton.identifiable);
        EXPECT_EQ(newton.distinct_minima, gn.distinct_minima);
        EXPECT_NEAR(newton.final_cost, gn.final_cost, kSolverAgreementCostRel * gn.final_cost + kExactDataCostFloor);
        const bool tie = gn.distinct_minima >= 2 &&
                         gn.second_minimum_cost - gn.final_cost <= kSolverAgreementCostRel * gn.final_cost;
        const double femur_deg = axis_angle_deg(newton.axis_femur_in_sensor, gn.axis_femur_in_sensor);
        if (tie && femur_deg > kSolverAgreementDeg) {
          EXPECT_NEAR(femur_deg, gn.second_minimum_angle_deg, kSolverAgreementDeg);
        } else {
          EXPECT_LE(femur_deg, kSolverAgreementDeg);
          EXPECT_THAT(newton.axis_tibia_in_sensor, AxisNearDeg(gn.axis_tibia_in_sensor, kSolverAgreementDeg));
        }
        if (newton.iterations < gn.iterations) ++faster;
      }
    }
  }
  EXPECT_EQ(windows, 160);
  EXPECT_GE(identifiable, 150);
  EXPECT_GT(faster, 0);  // the exact Hessian is in use
}

TEST(HingeRotation, SignFlipEscapesTheFlippedTibiaMinimum) {
  // Eq. (3) is not invariant to flipping one axis. With weak femur excitation (two femur rotations of 0.2 rad) it
  // has a local minimum with j_F ~80 deg off and j_T flipped; about half of random single starts end there.
  SeededRng rng(62);
  KneeMotionSpec spec;
  spec.noise_rad_s = kNoiseRadS;
  spec.femur_rotations = 2;
  spec.femur_amplitude_rad = 0.2;
  const KneeMotion m = make_knee_motion(rng, spec);
  const HingeResult global = rotation_fit(m);
  expect_signed_pair(global, m, kNoisyAxisTolDeg);
  SeededRng starts(1062);
  int traps = 0;
  for (int candidate = 0; candidate < 20; ++candidate) {
    HingeOptions single;
    single.multi_starts = 0;
    single.data_driven_start = false;
    single.sign_flip = false;
    single.initial_axis_femur = starts.unit_vector();
    single.initial_axis_tibia = starts.unit_vector();
    const HingeResult stuck = rotation_fit(m, single);
    if (stuck.final_cost <= kStuckCostFactor * global.final_cost) continue;
    ++traps;
    single.sign_flip = true;
    const HingeResult flipped = rotation_fit(m, single);
    EXPECT_EQ(flipped.starts, 2);
    EXPECT_NEAR(flipped.final_cost, global.final_cost, kSolverAgreementCostRel * global.final_cost);
    expect_signed_pair(flipped, m, kNoisyAxisTolDeg);
  }
  EXPECT_GT(traps, 0) << "no start ended in the flipped minimum: the test would prove nothing";
}

TEST(HingeNorm, MultiStartFindsTheGlobalMinimumFromABadStart) {
  const KneeMotion m = motion(61, kNoiseRadS);
  const HingeResult global = norm_fit(m);
  // Find a start from which a single Gauss-Newton run ends in a worse local minimum.
  SeededRng rng(62);
  HingeOptions single;
  single.multi_starts = 0;
  std::optional<HingeResult> trap;
  for (int candidate = 0; candidate < 40 && !trap; ++candidate) {
    single.initial_axis_femur = rng.unit_vector();
    single.initial_axis_tibia = rng.unit_vector();
    const HingeResult r = norm_fit(m, single);
    if (r.converged && r.final_cost > kStuckCostFactor * global.final_cost) trap = r;
  }
  ASSERT_TRUE(trap.has_value()) << "Eq. (2) should have local minima for this motion";
  HingeOptions multi;
  multi.initial_axis_femur = single.initial_axis_femur;
  multi.initial_axis_tibia = single.initial_axis_tibia;
  const HingeResult r = norm_fit(m, multi);
  EXPECT_NEAR(r.final_cost, global.final_cost, kSolverAgreementCostRel * global.final_cost);
  EXPECT_THAT(r.axis_femur_in_sensor, AxisNearDeg(m.hinge_in_femur_sensor, kNoisyAxisTolDeg));
  // The trap is one of the runs, so a second distinct minimum exists and is reported.
  EXPECT_GE(r.distinct_minima, 2);
  EXPECT_GT(r.second_minimum_cost, r.final_cost);
  // The runner-up is refined only to the screening tolerance (1e-6 relative decrease).
  EXPECT_LE(r.second_minimum_cost, trap->final_cost * (1.0 + kRunnerUpCostRel));
  EXPECT_GT(std::max(r.second_minimum_angle_deg, r.second_minimum_tibia_angle_deg), multi.distinct_minimum_deg);
}

TEST(Hinge, SingleMinimumReportsNoSecond) {
  HingeOptions one;
  one.multi_starts = 0;
  one.sign_flip = false;
  const HingeResult r = rotation_fit(motion(63), one);
  EXPECT_EQ(r.distinct_minima, 1);
  EXPECT_TRUE(std::isnan(r.second_minimum_cost));
  EXPECT_TRUE(std::isnan(r.second_minimum_angle_deg));
}

TEST(Hinge, AxesAtTheSphericalPoleConverge) {
  // Re-express the sensor frames so that j_F sits 1e-5 rad from +z and j_T 1e-5 rad from -z (phi = +-pi/2).
  const KneeMotion base = motion(71, kNoiseRadS);
  const double eps = 1e-5;
  const KneeMotion m = testing::reexpress(
      base, testing::rotation_taking(base.hinge_in_femur_sensor, Eigen::Vector3d(std::sin(eps), 0.0, std::cos(eps))),
      testing::rotation_taking(base.hinge_in_tibia_sensor, Eigen::Vector3d(0.0, std::sin(eps), -std::cos(eps))));
  HingeOptions at_pole;  // also start exactly at the pole, where theta is undefined
  at_pole.multi_starts = 0;
  at_pole.data_driven_start = false;
  at_pole.initial_axis_femur = Eigen::Vector3d::UnitZ();
  at_pole.initial_axis_tibia = Eigen::Vector3d::UnitZ();
  for (const HingeSolver solver : {HingeSolver::gauss_newton, HingeSolver::nlopt}) {
    for (const bool from_pole : {false, true}) {
      HingeOptions o = from_pole ? at_pole : HingeOptions{};
      o.solver = solver;
      SCOPED_TRACE(::testing::Message() << "solver " << static_cast<int>(solver) << " from pole " << from_pole);
      const HingeResult rn = norm_fit(m, o);
      const HingeResult rn_base = norm_fit(base, o);
      EXPECT_TRUE(rn.converged && rn.identifiable) << rn.termination;
      EXPECT_THAT(rn.axis_femur_in_sensor, AxisNearDeg(m.hinge_in_femur_sensor, kNoisyAxisTolDeg));
      EXPECT_NEAR(rn.final_cost, rn_base.final_cost, kSolverAgreementCostRel * rn_base.final_cost);
      const HingeResult rr = rotation_fit(m, o);
      EXPECT_TRUE(rr.converged && rr.identifiable) << rr.termination;
      expect_signed_pair(rr, m, kNoisyAxisTolDeg);
    }
  }
}

TEST(Hinge, EstimateRotatesWithTheSensorFrames) {
  SeededRng rng(81);
  const KneeMotion m = motion(82, kNoiseRadS);
  const Eigen::Quaterniond qf = rng.rotation(), qt = rng.rotation();
  const KneeMotion mr = testing::reexpress(m, qf, qt);
  for (const bool with_rotation : {false, true}) {
    const HingeResult a = with_rotation ? rotation_fit(m) : norm_fit(m);
    const HingeResult b = with_rotation ? rotation_fit(mr) : norm_fit(mr);
    EXPECT_THAT(b.axis_femur_in_sensor, AxisNearDeg(Eigen::Vector3d(qf * a.axis_femur_in_sensor), kInvarianceTolDeg));
    EXPECT_THAT(b.axis_tibia_in_sensor, AxisNearDeg(Eigen::Vector3d(qt * a.axis_tibia_in_sensor), kInvarianceTolDeg));
    EXPECT_NEAR(b.final_cost, a.final_cost, kSolverAgreementCostRel * a.final_cost);
  }
}

TEST(Hinge, StoppingRuleDoesNotScaleWithTheNumberOfSamples) {
  // The same window repeated 10 times: every cost, gradient and normal matrix scales by 10, so a cost-relative
  // stopping rule takes exactly the same iterations to the same minimum.
  const KneeMotion m = motion(91, kNoiseRadS);
  KneeMotion tiled = m;
  const Eigen::Index n = m.omega_femur_in_sensor.rows();
  tiled.omega_femur_in_sensor = m.omega_femur_in_sensor.replicate(10, 1);
  tiled.omega_tibia_in_sensor = m.omega_tibia_in_sensor.replicate(10, 1);
  tiled.tibia_sensor_from_femur_sensor.clear();
  for (int k = 0; k < 10; ++k) {
    tiled.tibia_sensor_from_femur_sensor.insert(tiled.tibia_sensor_from_femur_sensor.end(),
                                                m.tibia_sensor_from_femur_sensor.begin(),
                                                m.tibia_sensor_from_femur_sensor.end());
  }
  HingeOptions single;  // one start: multi-start screening thins by a stride that depends on N
  single.multi_starts = 0;
  // No sign-flip run either: Eq. (3)'s flip run from this start returns to the same minimum, and which of two runs
  // at one minimum ranks first is decided by rounding, not by the stopping rule.
  single.sign_flip = false;
  single.data_driven_start = false;
  single.initial_axis_femur = Eigen::Vector3d(1.0, 2.0, 3.0);
  single.initial_axis_tibia = Eigen::Vector3d(-1.0, 0.5, 2.0);
  for (const bool with_rotation : {false, true}) {
    const HingeResult a = with_rotation ? rotation_fit(m, single) : norm_fit(m, single);
    const HingeResult b = with_rotation ? rotation_fit(tiled, single) : norm_fit(tiled, single);
    EXPECT_TRUE(a.converged && b.converged) << a.termination << " / " << b.termination;
    EXPECT_EQ(b.iterations, a.iterations);
    EXPECT_EQ(b.samples_used, 10 * n);
    EXPECT_THAT(b.axis_femur_in_sensor, AxisNearDeg(a.axis_femur_in_sensor, kInvarianceTolDeg));
    EXPECT_NEAR(b.final_cost, 10.0 * a.final_cost, kSolverAgreementCostRel * b.final_cost);
    EXPECT_NEAR(b.residual_rms, a.residual_rms, 1e-9);
  }
}

// Degenerate windows: never a confident axis.
void expect_not_confident(const HingeResult& r) {
  EXPECT_TRUE(!r.converged || !r.identifiable) << r.termination;
  EXPECT_THAT(r.termination, HasSubstr("not "));
}

TEST(Hinge, NoMotionIsNotIdentifiable) {
  for (const double noise : {0.0, 0.005}) {
    SeededRng rng(101);
    KneeMotionSpec spec;
    spec.femur_amplitude_rad = 0.0;
    spec.flexion_amplitude_rad = 0.0;
    spec.noise_rad_s = noise;
    const KneeMotion m = make_knee_motion(rng, spec);
    const HingeResult rn = norm_fit(m);
    const HingeResult rr = rotation_fit(m);
    expect_not_confident(rn);
    expect_not_confident(rr);
    EXPECT_THAT(rn.termination, HasSubstr("no motion"));
    EXPECT_THAT(rr.termination, HasSubstr("no motion"));
  }
}

TEST(Hinge, OneBoneHeldStillIsNotIdentifiable) {
  // Relative rotation exists, but the still bone's axis is unconstrained: J^T J loses rank (exactly without noise,
  // up to noise^2 / rate^2 with it), which the condition-ratio rule catches.
  for (const bool tibia_still : {false, true}) {
    for (const double noise : {0.0, 0.005}) {
      SCOPED_TRACE(::testing::Message() << (tibia_still ? "tibia" : "femur") << " still, noise " << noise);
      SeededRng rng(111);
      KneeMotionSpec spec;
      spec.femur_amplitude_rad = tibia_still ? 0.8 : 0.0;
      spec.tibia_still = tibia_still;
      spec.noise_rad_s = noise;
      const KneeMotion m = make_knee_motion(rng, spec);
      const HingeResult rn = norm_fit(m);
      const HingeResult rr = rotation_fit(m);
      expect_not_confident(rn);
      expect_not_confident(rr);
      EXPECT_LT(rn.condition_ratio, HingeOptions{}.min_condition_ratio);
    }
  }
}

TEST(Hinge, PureCommonRotationIsNotIdentifiable) {
  // Both bones rotate together (no flexion): any j_T = R j_F fits Eq. (2) exactly.
  for (const double noise : {0.0, 0.005}) {
    SeededRng rng(121);
    KneeMotionSpec spec;
    spec.flexion_amplitude_rad = 0.0;
    spec.noise_rad_s = noise;
    const KneeMotion m = make_knee_motion(rng, spec);
    const HingeResult rn = norm_fit(m);
    const HingeResult rr = rotation_fit(m);
    expect_not_confident(rn);
    expect_not_confident(rr);
    EXPECT_THAT(rr.termination, HasSubstr("no relative rotation"));
  }
}

TEST(Hinge, BrokenInputsThrow) {
  const KneeMotion m = motion(131);
  const Series3 short_tibia = m.omega_tibia_in_sensor.topRows(10);
  EXPECT_THROW(estimate_hinge_norm(m.omega_femur_in_sensor, short_tibia), InputError);
  RotationSeries short_r(m.tibia_sensor_from_femur_sensor.begin(), m.tibia_sensor_from_femur_sensor.begin() + 10);
  EXPECT_THROW(estimate_hinge_rotation(m.omega_femur_in_sensor, m.omega_tibia_in_sensor, short_r), InputError);
  Series3 nan_femur = m.omega_femur_in_sensor;
  nan_femur(3, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(estimate_hinge_norm(nan_femur, m.omega_tibia_in_sensor), InputError);
  HingeOptions bad;
  bad.max_iterations = 0;
  EXPECT_THROW(bad.validate(), InputError);
  HingeOptions half;
  half.initial_axis_femur = Eigen::Vector3d::UnitX();
  EXPECT_THROW(half.validate(), InputError);
}

}  // namespace
}  // namespace imualign
