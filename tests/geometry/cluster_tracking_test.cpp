#include "imualign/geometry/cluster_tracking.h"

#include <cmath>
#include <cstdio>

#include "imualign/core/error.h"
#include "imualign/geometry/rotation.h"
#include "support/matchers.h"

namespace imualign {
namespace {

using testing::RotationNearDeg;
using testing::SeededRng;

constexpr double kFs = 100.0;
// Noise-free tracking: Kabsch on ~0.1 m clusters loses only rounding.
constexpr double kExactRotDeg = 1e-9;
constexpr double kExactTransM = 1e-12;
// Polynomial reproduction by the interpolants: rounding on metre-sized values.
constexpr double kInterpTolM = 1e-12;

/// A smooth analytic orientation lab_from_body(t) = Rz(alpha(t)) Rx(beta(t)) with body rate
/// omega = alpha' Rx(beta)^T e_z + beta' e_x.
struct Trajectory {
  static double alpha(double t) { return 0.8 * std::sin(2 * M_PI * 0.7 * t); }
  static double alpha_dot(double t) { return 0.8 * 2 * M_PI * 0.7 * std::cos(2 * M_PI * 0.7 * t); }
  static double beta(double t) { return 0.5 * std::sin(2 * M_PI * 1.1 * t + 0.4) + 0.3 * t; }
  static double beta_dot(double t) { return 0.5 * 2 * M_PI * 1.1 * std::cos(2 * M_PI * 1.1 * t + 0.4) + 0.3; }
  static Eigen::Quaterniond rotation(double t) {
    return Eigen::Quaterniond(Eigen::AngleAxisd(alpha(t), Eigen::Vector3d::UnitZ())) *
           Eigen::Quaterniond(Eigen::AngleAxisd(beta(t), Eigen::Vector3d::UnitX()));
  }
  static Eigen::Vector3d body_rate(double t) {
    const Eigen::Matrix3d b = Eigen::AngleAxisd(beta(t), Eigen::Vector3d::UnitX()).toRotationMatrix();
    return alpha_dot(t) * b.transpose() * Eigen::Vector3d::UnitZ() + beta_dot(t) * Eigen::Vector3d::UnitX();
  }
  static Eigen::Vector3d translation(double t) { return {0.5 + 0.1 * t, -0.2 * std::sin(t), 0.9}; }
};

std::vector<NamedPoint> cluster_in_ct() {
  return {
      {"P1", {0.10, 0.02, 0.15}}, {"P2", {0.16, -0.03, 0.18}}, {"P3", {0.12, 0.05, 0.24}}, {"P4", {0.07, -0.01, 0.21}}};
}

MarkerRecording record(const std::vector<NamedPoint>& cluster, int n, const Eigen::Isometry3d& lab2_from_lab) {
  MarkerRecording rec;
  rec.time_s = Eigen::VectorXd::LinSpaced(n, 0.0, (n - 1) / kFs);
  rec.names = {"other"};
  rec.positions_in_lab = {Series3::Zero(n, 3)};
  for (const auto& p : cluster) {
    Series3 traj(n, 3);
    for (int t = 0; t < n; ++t) {
      Eigen::Isometry3d lab_from_ct = Eigen::Isometry3d::Identity();
      lab_from_ct.linear() = Trajectory::rotation(t / kFs).toRotationMatrix();
      lab_from_ct.translation() = Trajectory::translation(t / kFs);
      traj.row(t) = (lab2_from_lab * lab_from_ct * p.position_in_ct).transpose();
    }
    rec.names.push_back(p.name);
    rec.positions_in_lab.push_back(traj);
  }
  return rec;
}

TEST(ClusterTracking, RecoversPoseOfEveryFrame) {
  constexpr int kN = 400;
  const auto cluster = cluster_in_ct();
  const MarkerRecording rec = record(cluster, kN, Eigen::Isometry3d::Identity());
  const ClusterTrack track = track_cluster(rec, cluster);
  ASSERT_EQ(track.valid.size(), std::size_t(kN));
  for (int t = 0; t < kN; ++t) {
    ASSERT_TRUE(track.valid[t]);
    EXPECT_THAT(track.lab_from_ct_rotation[t], RotationNearDeg(Trajectory::rotation(t / kFs), kExactRotDeg));
    EXPECT_LT((track.lab_from_ct_translation.row(t).transpose() - Trajectory::translation(t / kFs)).norm(),
              kExactTransM);
    EXPECT_LT(track.fit_rms_m[t], kExactTransM);
  }
  for (int filled : track.interpolated_samples) EXPECT_EQ(filled, 0);
}

TEST(ClusterTracking, GapsAreBridgedUpToMaxLengthAndFramesWithTooFewMarkersAreInvalid) {
  constexpr int kN = 200;
  const auto cluster = cluster_in_ct();
  MarkerRecording rec = record(cluster, kN, Eigen::Isometry3d::Identity());
  const double nan = std::nan("");
  // P1 and P2 both vanish for 6 frames (bridged) and for 12 frames (not bridged: 2 markers left).
  for (int m : {1, 2}) {
    rec.positions_in_lab[m].middleRows(40, 6).setConstant(nan);
    rec.positions_in_lab[m].middleRows(100, 12).setConstant(nan);
  }
  // P3 vanishes alone for 20 frames: 3 markers remain, frames stay valid.
  rec.positions_in_lab[3].middleRows(150, 20).setConstant(nan);
  const ClusterTrack track = track_cluster(rec, cluster, TrackingOptions{});
  for (int t = 0; t < kN; ++t) EXPECT_EQ(track.valid[t] != 0, t < 100 || t >= 112) << "frame " << t;
  EXPECT_EQ(track.interpolated_samples, (std::vector<int>{6, 6, 0, 0}));
  // Cubic bridging of a smooth 6-frame gap of a 0.7-1.1 Hz motion: error far below marker noise.
  constexpr double kBridgedRotDeg = 0.05;
  for (int t = 40; t < 46; ++t)
    EXPECT_THAT(track.lab_from_ct_rotation[t], RotationNearDeg(Trajectory::rotation(t / kFs), kBridgedRotDeg));
  for (int t = 100; t < 112; ++t) {
    EXPECT_TRUE(std::isnan(track.fit_rms_m[t]));
    EXPECT_TRUE(std::isnan(track.lab_from_ct_translation(t, 0)));
  }
  // Without interpolation the 6-frame gap also invalidates its frames.
  const ClusterTrack raw = track_cluster(rec, cluster, TrackingOptions{0, GapInterpolation::cubic});
  for (int t = 40; t < 46; ++t) EXPECT_FALSE(raw.valid[t]);
}

// Frames that are not a rigid pose of the cluster (tracking.max_fit_rms_mm): a marker 200 mm off in frames 60-64.
constexpr double kOutlierM = 0.2;

TEST(ClusterTracking, AFrameBeyondTheFitLimitIsFittedWithoutItsWorstMarkerOrLeftOut) {
  constexpr int kN = 120;
  const auto cluster = cluster_in_ct();
  MarkerRecording rec = record(cluster, kN, Eigen::Isometry3d::Identity());
  rec.positions_in_lab[2].middleRows(60, 5).col(0).array() += kOutlierM;  // P2
  for (const RigidSolver solver : {RigidSolver::quaternion, RigidSolver::svd}) {
    TrackingOptions options;
    options.solver = solver;
    // Four markers: the frames are fitted on the other three, exactly.
    const ClusterTrack track = track_cluster(rec, cluster, options);
    EXPECT_EQ(track.rejected_frames, 0);
    EXPECT_EQ(track.outlier_samples, (std::vector<int>{0, 5, 0, 0}));
    for (int t = 0; t < kN; ++t) {
      ASSERT_TRUE(track.valid[t]) << t;
      EXPECT_THAT(track.lab_from_ct_rotation[t], RotationNearDeg(Trajectory::rotation(t / kFs), kExactRotDeg)) << t;
      EXPECT_LT(track.fit_rms_m[t], kExactTransM) << t;
    }
    // Three markers (P4 gone for the whole trial): nothing to leave out, the frames are invalid.
    MarkerRecording three = rec;
    three.positions_in_lab[4].setConstant(std::nan(""));
    const ClusterTrack track3 = track_cluster(three, cluster, options);
    EXPECT_EQ(track3.rejected_frames, 5);
    for (int t = 0; t < kN; ++t) {
      EXPECT_EQ(track3.valid[t] != 0, t < 60 || t >= 65) << t;
      if (track3.valid[t]) {
        EXPECT_THAT(track3.lab_from_ct_rotation[t], RotationNearDeg(Trajectory::rotation(t / kFs), kExactRotDeg));
      }
    }
    // Disabled (0): the distorted poses are kept, with their residual.
    options.max_fit_rms_mm = 0.0;
    const ClusterTrack kept = track_cluster(three, cluster, options);
    EXPECT_EQ(kept.rejected_frames, 0);
    for (int t = 60; t < 65; ++t) {
      EXPECT_TRUE(kept.valid[t]);
      EXPECT_GT(kept.fit_rms_m[t], TrackingOptions{}.max_fit_rms_mm * 1e-3) << t;
    }
  }
}

TEST(ClusterTracking, TheFitLimitIsTheFrameRms) {
  // One marker of three moved by d: the fit RMS grows with d (printed for the options' documentation), and a frame
  // is left out exactly when it exceeds the limit.
  constexpr int kN = 10;
  auto cluster = cluster_in_ct();
  cluster.pop_back();
  for (const double d_mm : {5.0, 10.0, 20.0, 30.0, 50.0}) {
    MarkerRecording rec = record(cluster, kN, Eigen::Isometry3d::Identity());
    rec.positions_in_lab[1].row(4) += Eigen::RowVector3d(0.0, 0.0, d_mm * 1e-3);
    TrackingOptions off;
    off.max_fit_rms_mm = 0.0;
    const double rms_mm = track_cluster(rec, cluster, off).fit_rms_m[4] * 1e3;
    std::printf("one of 3 markers %.0f mm off along z: fit RMS %.2f mm\n", d_mm, rms_mm);
    const ClusterTrack gated = track_cluster(rec, cluster, TrackingOptions{});
    EXPECT_EQ(gated.valid[4] == 0, rms_mm > TrackingOptions{}.max_fit_rms_mm) << d_mm;
    EXPECT_EQ(gated.rejected_frames, gated.valid[4] == 0 ? 1 : 0);
  }
  TrackingOptions bad;
  bad.max_fit_rms_mm = -1.0;
  EXPECT_THROW(track_cluster(record(cluster, kN, Eigen::Isometry3d::Identity()), cluster, bad), InputError);
}

TEST(ClusterTracking, MissingMarkerThrows) {
  const auto cluster = cluster_in_ct();
  MarkerRecording rec = record(cluster, 10, Eigen::Isometry3d::Identity());
  rec.names[2] = "renamed";
  EXPECT_THROW(track_cluster(rec, cluster), InputError);
}

Series3 polynomial(int n, int degree) {
  Series3 p(n, 3);
  for (int t = 0; t < n; ++t) {
    const double s = t * 0.1;
    p(t, 0) = 1.0 + 0.3 * s + (degree >= 2 ? -0.2 * s * s : 0.0) + (degree >= 3 ? 0.05 * s * s * s : 0.0);
    p(t, 1) = -0.5 + 0.1 * s;
    p(t, 2) = 2.0 - (degree >= 3 ? 0.01 * s * s * s : 0.0);
  }
  return p;
}

TEST(GapInterpolation, CubicReproducesCubicsAndLinearReproducesLines) {
  for (auto [mode, degree] : {std::pair{GapInterpolation::cubic, 3}, std::pair{GapInterpolation::linear, 1}}) {
    const Series3 truth = polynomial(60, degree);
    Series3 gappy = truth;
    gappy.middleRows(20, 10).setConstant(std::nan(""));  // = max_gap_samples
    EXPECT_EQ(interpolate_gaps(gappy, TrackingOptions{10, mode}), 10);
    EXPECT_LT((gappy - truth).cwiseAbs().maxCoeff(), kInterpTolM);
  }
}

TEST(GapInterpolation, LeavesLongGapsAndNeverExtrapolates) {
  const Series3 truth = polynomial(60, 3);
  Series3 gappy = truth;
  gappy.topRows(3).setConstant(std::nan(""));          // touches the start
  gappy.middleRows(20, 11).setConstant(std::nan(""));  // longer than max
  gappy.bottomRows(2).setConstant(std::nan(""));       // touches the end
  EXPECT_EQ(interpolate_gaps(gappy, TrackingOptions{10, GapInterpolation::cubic}), 0);
  for (int t : {0, 1, 2, 20, 30, 58, 59}) EXPECT_TRUE(std::isnan(gappy(t, 0))) << t;
  EXPECT_EQ(interpolate_gaps(gappy, TrackingOptions{10, GapInterpolation::none}), 0);
}

TEST(GapInterpolation, CubicFallsBackToLinearWithOneSampleOnASide) {
  // Seen samples: ..., 18, 19 | gap 20..24 | 25 | gap 26..27 | 28, ...: the first gap has one sample after it.
  const Series3 line = polynomial(60, 1);
  Series3 gappy = line;
  gappy.middleRows(20, 5).setConstant(std::nan(""));
  gappy.middleRows(26, 2).setConstant(std::nan(""));
  EXPECT_EQ(interpolate_gaps(gappy, TrackingOptions{10, GapInterpolation::cubic}), 7);
  EXPECT_LT((gappy - line).cwiseAbs().maxCoeff(), kInterpTolM);
  // On a cubic the linear fallback is not exact, which shows it was used.
  const Series3 cubic = polynomial(60, 3);
  Series3 gappy3 = cubic;
  gappy3.middleRows(20, 5).setConstant(std::nan(""));
  gappy3.middleRows(26, 2).setConstant(std::nan(""));
  interpolate_gaps(gappy3, TrackingOptions{10, GapInterpolation::cubic});
  EXPECT_LT((gappy3.row(22) - 0.5 * (cubic.row(19) + cubic.row(25))).norm(), kInterpTolM);
  EXPECT_GT((gappy3.row(22) - cubic.row(22)).norm(), 1e-6);
}

/// Largest |omega - analytic| over interior samples for step dt.
double max_central_error(double dt, double duration) {
  const int n = static_cast<int>(duration / dt) + 1;
  RotationSeries q(n);
  for (int t = 0; t < n; ++t) q[t] = Trajectory::rotation(t * dt);
  ValidMask rate_valid;
  const Series3 omega = body_rate_from_orientations(q, {}, 1.0 / dt, &rate_valid);
  double worst = 0.0;
  for (int t = 1; t + 1 < n; ++t) {
    EXPECT_TRUE(rate_valid[t]);
    worst = std::max(worst, (omega.row(t).transpose() - Trajectory::body_rate(t * dt)).norm());
  }
  return worst;
}

TEST(BodyRate, CentralDifferenceMatchesAnalyticRateToSecondOrder) {
  // Leading truncation error of the central difference: dt^2 (|omega''| / 6 + |omega x omega'| / 12). For this
  // trajectory |omega''| <= |a'''| + 2|a''||b'| + |a'|(b'^2 + |b''|) + |b'''| <= 485 rad/s^3 and
  // |omega||omega'| <= 7.3 * 39 rad^2/s^3, so C = 485/6 + 285/12 ~ 105 rad/s^3 bounds error / dt^2.
  constexpr double kCentralCoefficient = 105.0;
  const double e1 = max_central_error(0.01, 5.0);
  const double e2 = max_central_error(0.005, 5.0);
  EXPECT_LT(e1, kCentralCoefficient * 0.01 * 0.01);
  EXPECT_LT(e2, kCentralCoefficient * 0.005 * 0.005);
  // Halving dt divides a second-order error by 4.
  EXPECT_NEAR(e1 / e2, 4.0, 0.2);
}

TEST(BodyRate, OneSidedAtEndsAndNextToInvalidFramesInvalidWhereNoNeighbour) {
  constexpr int kN = 50;
  RotationSeries q(kN);
  for (int t = 0; t < kN; ++t) q[t] = Trajectory::rotation(t / kFs);
  ValidMask valid(kN, 1);
  valid[20] = 0;
  valid[30] = 0;
  valid[32] = 0;  // frame 31 is isolated
  ValidMask rate_valid;
  const Series3 omega = body_rate_from_orientations(q, valid, kFs, &rate_valid);
  auto one_sided = [&](int a, int b) {
    return Eigen::RowVector3d((rotation_vector_from_quaternion(q[a].conjugate() * q[b]) * kFs / (b - a)).transpose());
  };
  EXPECT_LT((omega.row(0) - one_sided(0, 1)).norm(), 1e-12);
  EXPECT_LT((omega.row(kN - 1) - one_sided(kN - 2, kN - 1)).norm(), 1e-12);
  EXPECT_LT((omega.row(19) - one_sided(18, 19)).norm(), 1e-12);
  EXPECT_LT((omega.row(21) - one_sided(21, 22)).norm(), 1e-12);
  EXPECT_LT((omega.row(10) - one_sided(9, 11)).norm(), 1e-12);
  for (int t : {20, 30, 31, 32}) {
    EXPECT_FALSE(rate_valid[t]) << t;
    EXPECT_TRUE(std::isnan(omega(t, 0))) << t;
  }
  EXPECT_TRUE(rate_valid[19] && rate_valid[21] && rate_valid[29] && rate_valid[33]);
  // One-sided differences are first order: still within 0.1 rad/s of the truth at 100 Hz here.
  constexpr double kOneSidedBoundRadS = 0.1;
  EXPECT_LT((omega.row(0).transpose() - Trajectory::body_rate(0.0)).norm(), kOneSidedBoundRadS);
}

TEST(BodyRate, TrackingAndRateAreInvariantToReexpressingTheLab) {
  constexpr int kN = 300;
  const auto cluster = cluster_in_ct();
  SeededRng rng(41);
  Eigen::Isometry3d lab2_from_lab = Eigen::Isometry3d::Identity();
  lab2_from_lab.linear() = rng.rotation().toRotationMatrix();
  lab2_from_lab.translation() = Eigen::Vector3d(3.0, -1.0, 0.5);
  MarkerRecording a = record(cluster, kN, Eigen::Isometry3d::Identity());
  MarkerRecording b = record(cluster, kN, lab2_from_lab);
  for (auto* rec : {&a, &b}) rec->positions_in_lab[2].middleRows(100, 4).setConstant(std::nan(""));
  const ClusterTrack ta = track_cluster(a, cluster);
  const ClusterTrack tb = track_cluster(b, cluster);
  ASSERT_EQ(ta.valid, tb.valid);
  const Eigen::Quaterniond m(lab2_from_lab.linear());
  for (int t = 0; t < kN; ++t)
    EXPECT_THAT(tb.lab_from_ct_rotation[t], RotationNearDeg(m * ta.lab_from_ct_rotation[t], 1e-9));
  ValidMask va, vb;
  const Series3 wa = body_rate_from_orientations(ta.lab_from_ct_rotation, ta.valid, kFs, &va);
  const Series3 wb = body_rate_from_orientations(tb.lab_from_ct_rotation, tb.valid, kFs, &vb);
  EXPECT_EQ(va, vb);
  // Body rates are lab-free; only rounding of the two registrations differs (1e-9 deg over 0.02 s).
  constexpr double kInvarianceTolRadS = 1e-8;
  EXPECT_LT((wa - wb).cwiseAbs().maxCoeff(), kInvarianceTolRadS);
}

}  // namespace
}  // namespace imualign
