// The quaternion (Horn 1987 / q-method) rigid fit against the 3x3 SVD (Kabsch) reference.
#include "imualign/geometry/rigid_registration_quat.h"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

#include "imualign/geometry/cluster_tracking.h"
#include "imualign/geometry/rotation.h"
#include "imualign/simulation/phantom.h"
#include "support/matchers.h"

namespace imualign {
namespace {

using testing::SeededRng;

// Both solvers are backward stable: each returns the optimal rotation of a B perturbed by ~1e-16 |B|, whose error
// is ~ 1e-16 lambda_1 / (lambda_1 - lambda_2) ~ 1e-16 s1 / (s2 + s3) rad. For these clusters s1 / s2 < 50, so the
// two agree to ~1e-14 rad; 1e-12 rad (the bound) leaves two orders of margin.
constexpr double kSolverAgreementRad = 1e-12;
// Translation t = t_bar - R s_bar carries the rotation difference times |s_bar| < 1 m, plus rounding of ~1 m values.
constexpr double kSolverAgreementM = 1e-12;
// Noise-free recovery of a known transform: rounding of the fit only (same argument as above).
constexpr double kExactRad = 1e-12;
constexpr double kExactM = 1e-12;

double angle_rad(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return rotation_vector_from_quaternion(a.conjugate() * b).norm();
}

Eigen::Matrix3Xd random_cluster(SeededRng& rng, int n, double half_size_m = 0.08) {
  Eigen::Matrix3Xd p(3, n);
  for (int i = 0; i < n; ++i)
    p.col(i) = Eigen::Vector3d(rng.uniform(-half_size_m, half_size_m), rng.uniform(-half_size_m, half_size_m),
                               rng.uniform(-half_size_m, half_size_m)) +
               Eigen::Vector3d(0.1, 0.3, -0.2);
  return p;
}

/// Random rotations, a quarter of them within `near_pi` of 180 deg (including exactly 180 deg).
Eigen::Quaterniond random_rotation(SeededRng& rng, int trial) {
  if (trial % 4 != 0) return rng.rotation();
  const double offsets[] = {0.0, 1e-12, 1e-9, 1e-6, 1e-3, 0.1};
  const double angle = kPi - offsets[(trial / 4) % 6];
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, rng.unit_vector()));
}

Eigen::Isometry3d make_transform(const Eigen::Quaterniond& q, const Eigen::Vector3d& t) {
  Eigen::Isometry3d x = Eigen::Isometry3d::Identity();
  x.linear() = q.toRotationMatrix();
  x.translation() = t;
  return x;
}

void add_noise(SeededRng& rng, Eigen::Matrix3Xd& points, double sigma_m) {
  for (Eigen::Index i = 0; i < points.cols(); ++i)
    points.col(i) += sigma_m * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal());
}

/// Expects the quaternion fit to equal the SVD reference within the agreement bounds.
void expect_same_fit(const QuatRigidFit& quat, const RigidFit& svd) {
  ASSERT_EQ(quat.ok, svd.ok);
  if (!svd.ok) {
    EXPECT_TRUE(std::isnan(quat.rms_m));
    return;
  }
  EXPECT_LE(angle_rad(quat.target_from_source_rotation, Eigen::Quaterniond(svd.target_from_source.linear())),
            kSolverAgreementRad);
  EXPECT_LE((quat.target_from_source_translation_m - svd.target_from_source.translation()).norm(), kSolverAgreementM);
  EXPECT_NEAR(quat.rms_m, svd.rms_m, kSolverAgreementM);
  EXPECT_NEAR(quat.target_from_source_rotation.norm(), 1.0, 1e-15);
  EXPECT_GE(quat.target_from_source_rotation.w(), 0.0);
}

TEST(HornMatrix, CharacteristicQuarticCoefficientsMatchTheEigenvalues) {
  // Eigenvalues of K are s1 + s2 + s3 d, s1 - s2 - s3 d, -s1 + s2 - s3 d, -s1 - s2 + s3 d (d = sign det B), the
  // roots of lambda^4 - 2 |B|_F^2 lambda^2 - 8 det(B) lambda + det K.
  SeededRng rng(101);
  for (int trial = 0; trial < 50; ++trial) {
    Eigen::Matrix3d b;
    for (int i = 0; i < 9; ++i) b(i) = rng.normal();
    const Eigen::Matrix4d k = horn_matrix(b);
    EXPECT_NEAR(k.trace(), 0.0, 1e-14);
    EXPECT_LT((k - k.transpose()).norm(), 1e-15);
    const Eigen::Vector4d lambda = Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d>(k).eigenvalues();
    const double c2 = -2.0 * b.squaredNorm(), c1 = -8.0 * b.determinant(), c0 = k.determinant();
    const double scale = std::pow(lambda.cwiseAbs().maxCoeff(), 4);
    for (int i = 0; i < 4; ++i) {
      const double l = lambda[i];
      EXPECT_LT(std::abs(((l * l + c2) * l + c1) * l + c0), 1e-12 * scale) << "eigenvalue " << i;
    }
    const Eigen::Vector3d s = Eigen::JacobiSVD<Eigen::Matrix3d>(b).singularValues();
    const double d = b.determinant() < 0.0 ? -1.0 : 1.0;
    EXPECT_NEAR(lambda[3], s[0] + s[1] + d * s[2], 1e-12 * s[0]);
  }
}

TEST(QuaternionRotation, NewtonAgreesWithTheEigenSolverAndUsesFewStepsWhenWarm) {
  SeededRng rng(102);
  int cold_fallbacks = 0;
  constexpr int kTrials = 200;
  for (int trial = 0; trial < kTrials; ++trial) {
    const Eigen::Matrix3Xd source = random_cluster(rng, 3 + trial % 4);
    Eigen::Matrix3Xd target = make_transform(random_rotation(rng, trial), Eigen::Vector3d(1, 2, 0.5)) * source;
    add_noise(rng, target, 5e-4);
    const Eigen::Matrix3Xd sc = source.colwise() - source.rowwise().mean();
    const Eigen::Matrix3Xd tc = target.colwise() - target.rowwise().mean();
    const Eigen::Matrix3d b = sc * tc.transpose();
    const QuatRotation exact = rotation_from_cross_covariance_eigen(b);
    const QuatRotation cold = rotation_from_cross_covariance(b);
    // From sqrt(3) |B|_F (up to 1.5 lambda_max for elongated clusters) Newton may use up all its steps on the
    // worst-conditioned draws and hand over to the eigen-solver; either way the answer agrees.
    cold_fallbacks += cold.used_eigensolver ? 1 : 0;
    EXPECT_NEAR(cold.lambda_max, exact.lambda_max, 1e-14 * exact.lambda_max);
    EXPECT_LE(angle_rad(cold.target_from_source, exact.target_from_source), kSolverAgreementRad);
    // A start 1e-6 relative off lambda_max, on either side (a frame-to-frame warm start is closer than that).
    for (double rel : {-1e-6, 1e-6}) {
      const QuatRotation warm = rotation_from_cross_covariance(b, exact.lambda_max * (1.0 + rel));
      EXPECT_FALSE(warm.used_eigensolver);
      EXPECT_LE(warm.newton_iterations, 2);
      EXPECT_LE(angle_rad(warm.target_from_source, exact.target_from_source), kSolverAgreementRad);
    }
    // A start below the second eigenvalue is not used (it would converge to the wrong root).
    const QuatRotation bad_start = rotation_from_cross_covariance(b, -exact.lambda_max);
    EXPECT_LE(angle_rad(bad_start.target_from_source, exact.target_from_source), kSolverAgreementRad);
  }
  EXPECT_LE(cold_fallbacks, kTrials / 20);
}

TEST(QuaternionRigidFit, AgreesWithSvdOnRandomClustersIncludingNear180Deg) {
  SeededRng rng(103);
  for (double noise_m : {0.0, 2e-4, 2e-3}) {
    for (int trial = 0; trial < 300; ++trial) {
      const int n = 3 + trial % 4;
      const Eigen::Isometry3d truth = make_transform(
          random_rotation(rng, trial), Eigen::Vector3d(rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(0, 2)));
      const Eigen::Matrix3Xd source = random_cluster(rng, n);
      if (point_spread_ratio(source) < 0.02) continue;  // a near-collinear draw; covered by its own test below
      Eigen::Matrix3Xd target = truth * source;
      add_noise(rng, target, noise_m);
      SCOPED_TRACE("noise " + std::to_string(noise_m) + " trial " + std::to_string(trial));
      expect_same_fit(fit_rigid_quat(source, target), fit_rigid_svd(source, target));
      // fit_rigid is the quaternion solver.
      const RigidFit via_fit_rigid = fit_rigid(source, target);
      EXPECT_LE(angle_rad(Eigen::Quaterniond(via_fit_rigid.target_from_source.linear()),
                          fit_rigid_quat(source, target).target_from_source_rotation),
                kSolverAgreementRad);
    }
  }
}

TEST(QuaternionRigidFit, RecoversANoiselessTransformExactly) {
  SeededRng rng(104);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Quaterniond q = random_rotation(rng, trial);
    const Eigen::Isometry3d truth = make_transform(q, Eigen::Vector3d(rng.uniform(-2, 2), 0.4, rng.uniform(0, 2)));
    const Eigen::Matrix3Xd source = random_cluster(rng, 4 + trial % 3);
    if (point_spread_ratio(source) < 0.02) continue;
    const QuatRigidFit fit = fit_rigid_quat(source, truth * source);
    ASSERT_TRUE(fit.ok);
    EXPECT_LE(angle_rad(fit.target_from_source_rotation, q), kExactRad);
    EXPECT_LE((fit.target_from_source_translation_m - truth.translation()).norm(), kExactM);
    EXPECT_LT(fit.rms_m, kExactM);
  }
}

TEST(QuaternionRigidFit, DegenerateClustersMatchTheSvdPath) {
  SeededRng rng(105);
  const Eigen::Isometry3d truth = make_transform(rng.rotation(), Eigen::Vector3d(0.5, -1.0, 1.2));
  auto both = [&](const Eigen::Matrix3Xd& source, double noise_m) {
    Eigen::Matrix3Xd target = truth * source;
    add_noise(rng, target, noise_m);
    expect_same_fit(fit_rigid_quat(source, target), fit_rigid_svd(source, target));
    ClusterRegistration registration(source);
    expect_same_fit(registration.fit(target), fit_rigid_svd(source, target));
  };
  for (double noise_m : {0.0, 3e-4}) {
    SCOPED_TRACE("noise " + std::to_string(noise_m));
    // Collinear and near-collinear sources: ok = false from both.
    Eigen::Matrix3Xd line(3, 4);
    for (int i = 0; i < 4; ++i) line.col(i) = Eigen::Vector3d(0.1, 0.2, 0.3) + 0.03 * i * Eigen::Vector3d(1, -2, 0.5);
    both(line, noise_m);
    line(2, 1) += 1e-6;
    both(line, noise_m);
    EXPECT_FALSE(fit_rigid_quat(line, truth * line).ok);
    // Two coincident markers among 4.
    Eigen::Matrix3Xd coincident = random_cluster(rng, 4);
    coincident.col(3) = coincident.col(1);
    both(coincident, noise_m);
    // Exactly 3 markers (always planar: B has rank 2 without noise).
    both(random_cluster(rng, 3), noise_m);
    // A planar cluster of 5 markers.
    Eigen::Matrix3Xd planar = random_cluster(rng, 5);
    planar.row(2).setConstant(0.05);
    both(planar, noise_m);
    // Too few points, and NaN columns leaving too few.
    both(random_cluster(rng, 2), noise_m);
    Eigen::Matrix3Xd gappy = random_cluster(rng, 4);
    Eigen::Matrix3Xd gappy_target = truth * gappy;
    gappy_target.col(0).setConstant(std::nan(""));
    expect_same_fit(fit_rigid_quat(gappy, gappy_target), fit_rigid_svd(gappy, gappy_target));
    gappy_target.col(2).setConstant(std::nan(""));
    EXPECT_FALSE(fit_rigid_quat(gappy, gappy_target).ok);
    EXPECT_FALSE(ClusterRegistration(gappy).fit(gappy_target).ok);
  }
}

TEST(QuaternionRigidFit, ReflectedTargetGivesTheSvdPathsProperRotation) {
  // A mirror image has det B < 0: Kabsch flips the last singular vector; the quaternion method can only return a
  // proper rotation, and it is the same one (lambda_max = s1 + s2 - s3).
  SeededRng rng(106);
  for (int trial = 0; trial < 100; ++trial) {
    const Eigen::Matrix3Xd source = random_cluster(rng, 4 + trial % 3);
    if (point_spread_ratio(source) < 0.02) continue;
    Eigen::Matrix3Xd target = make_transform(rng.rotation(), Eigen::Vector3d(0.2, 0.1, 1.0)) * source;
    target.row(trial % 3) *= -1.0;
    const QuatRigidFit quat = fit_rigid_quat(source, target);
    const RigidFit svd = fit_rigid_svd(source, target);
    SCOPED_TRACE("trial " + std::to_string(trial));
    expect_same_fit(quat, svd);
    EXPECT_NEAR(quat.as_rigid_fit().target_from_source.linear().determinant(), 1.0, 1e-14);
    EXPECT_GT(quat.rms_m, 1e-5);  // a mirror image of a non-planar set is no rigid motion
  }
}

TEST(QuaternionRigidFit, CoincidentTopEigenvaluesFallBackToTheEigenSolver) {
  // Source +-a e_x, +-b e_y, +-b e_z mirrored in y: B = diag(2a^2, -2b^2, 2b^2), so lambda_1 = lambda_2 = 2a^2 and
  // trace(R_x(theta) B) = 2a^2 for every theta: any rotation about x is optimal. Newton meets a double root and the gap
  // test fails: the eigen-solver answers, with the optimal cost of the SVD path.
  const double a = 0.08, b = 0.05;
  Eigen::Matrix3Xd source(3, 6);
  source << a, -a, 0, 0, 0, 0,  //
      0, 0, b, -b, 0, 0,        //
      0, 0, 0, 0, b, -b;
  Eigen::Matrix3Xd target = source;
  target.row(1) *= -1.0;
  const QuatRigidFit quat = fit_rigid_quat(source, target);
  const RigidFit svd = fit_rigid_svd(source, target);
  ASSERT_TRUE(quat.ok);
  ASSERT_TRUE(svd.ok);
  EXPECT_TRUE(quat.solver.used_eigensolver);
  EXPECT_NEAR(quat.solver.lambda_max, 2 * a * a, 1e-15);
  EXPECT_NEAR(quat.rms_m, svd.rms_m, kSolverAgreementM);
  EXPECT_NEAR(quat.as_rigid_fit().target_from_source.linear().determinant(), 1.0, 1e-14);
}

TEST(ClusterRegistration, WarmStartedSequenceEqualsColdFits) {
  SeededRng rng(107);
  const Eigen::Matrix3Xd source = random_cluster(rng, 4);
  ClusterRegistration registration(source);
  int newton_steps = 0;
  constexpr int kFrames = 500;
  for (int t = 0; t < kFrames; ++t) {
    const double s = t / 100.0;
    const Eigen::Quaterniond q(
        Eigen::AngleAxisd(3.0 * std::sin(1.3 * s), Eigen::Vector3d(0.3, 0.9, -0.2).normalized()));
    Eigen::Matrix3Xd target = make_transform(q, Eigen::Vector3d(std::sin(s), 0.2, 1.0)) * source;
    add_noise(rng, target, 3e-4);
    if (t == 250) target.col(1).setConstant(std::nan(""));  // one frame through the subset path
    const QuatRigidFit warm = registration.fit(target);
    expect_same_fit(warm, fit_rigid_svd(source, target));
    EXPECT_LE(angle_rad(warm.target_from_source_rotation, fit_rigid_quat(source, target).target_from_source_rotation),
              kSolverAgreementRad);
    EXPECT_FALSE(warm.solver.used_eigensolver);
    newton_steps += warm.solver.newton_iterations;
  }
  // The warm start is within ~1e-8 relative of lambda_max: one or two Newton steps per frame.
  EXPECT_LE(newton_steps, 2 * kFrames);
}

TEST(ClusterTracking, QuaternionTrackOfAPhantomTrialEqualsTheSvdTrack) {
  PhantomConfig config = phantom_preset("paper");
  config.trial_duration_s = 10.0;
  const PhantomStudy phantom = simulate_phantom(config, 11);
  ASSERT_FALSE(phantom.study.trials.empty());
  TrackingOptions quat_options, svd_options;
  svd_options.solver = RigidSolver::svd;
  int compared = 0;
  for (std::size_t k = 0; k < std::min<std::size_t>(3, phantom.study.trials.size()); ++k) {
    const Trial& trial = phantom.study.trials[k];
    for (const BoneSpecimen* bone : {&phantom.study.specimen.femur, &phantom.study.specimen.tibia}) {
      const ClusterTrack quat = track_cluster(trial.markers, bone->cluster, quat_options);
      const ClusterTrack svd = track_cluster(trial.markers, bone->cluster, svd_options);
      ASSERT_EQ(quat.valid, svd.valid);
      EXPECT_EQ(quat.interpolated_samples, svd.interpolated_samples);
      double worst_rad = 0.0, worst_m = 0.0;
      for (std::size_t t = 0; t < quat.valid.size(); ++t) {
        if (!svd.valid[t]) {
          EXPECT_TRUE(std::isnan(quat.fit_rms_m[static_cast<Eigen::Index>(t)]));
          continue;
        }
        const auto i = static_cast<Eigen::Index>(t);
        worst_rad = std::max(worst_rad, angle_rad(quat.lab_from_ct_rotation[t], svd.lab_from_ct_rotation[t]));
        worst_m = std::max(worst_m, (quat.lab_from_ct_translation.row(i) - svd.lab_from_ct_translation.row(i)).norm());
        EXPECT_NEAR(quat.fit_rms_m[i], svd.fit_rms_m[i], kSolverAgreementM);
        ++compared;
      }
      EXPECT_LE(worst_rad, kSolverAgreementRad) << "trial " << trial.info.id;
      EXPECT_LE(worst_m, kSolverAgreementM) << "trial " << trial.info.id;
    }
  }
  EXPECT_GT(compared, 5000);
}

}  // namespace
}  // namespace imualign
