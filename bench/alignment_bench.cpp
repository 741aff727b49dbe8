// Single-thread timings of the sensor-to-cluster stages at the paper's scale: the pooled alignment of one bone
// over 18 trials x 3000 samples (100 Hz, 30 s each), and tracking one 4-marker cluster over a 3000-frame trial.
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "imualign/calibration/sensor_alignment.h"
#include "imualign/geometry/cluster_tracking.h"

namespace imualign {
namespace {

constexpr double kRateHz = 100.0;
constexpr int kSamples = 3000;
constexpr int kTrials = 18;

Eigen::Quaterniond orientation(double t, double phase) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(0.9 * std::sin(2.5 * t + phase), Eigen::Vector3d::UnitZ())) *
         Eigen::Quaterniond(Eigen::AngleAxisd(0.6 * std::sin(4.4 * t + 2 * phase), Eigen::Vector3d::UnitX())) *
         Eigen::Quaterniond(Eigen::AngleAxisd(0.4 * std::sin(6.9 * t + 3 * phase), Eigen::Vector3d::UnitY()));
}

// Paired rates with gyroscope noise 0.01 rad/s, optical noise 0.03 rad/s and a bias per trial.
std::vector<AlignmentSegment> make_segments() {
  std::mt19937_64 rng(2021);
  std::normal_distribution<double> normal;
  const Eigen::Quaterniond ct_from_sensor =
      Eigen::Quaterniond(normal(rng), normal(rng), normal(rng), normal(rng)).normalized();
  std::vector<AlignmentSegment> segments;
  for (int k = 0; k < kTrials; ++k) {
    AlignmentSegment s;
    s.omega_in_ct.resize(kSamples, 3);
    s.omega_in_sensor.resize(kSamples, 3);
    s.valid.assign(kSamples, 1);
    const Eigen::Vector3d bias = 0.02 * Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
    const double h = 1e-5;
    for (int i = 0; i < kSamples; ++i) {
      const double t = i / kRateHz;
      const Eigen::Quaterniond d = orientation(t - h, k).conjugate() * orientation(t + h, k);
      const Eigen::Vector3d w = Eigen::AngleAxisd(d).angle() * Eigen::AngleAxisd(d).axis() / (2 * h);
      s.omega_in_ct.row(i) = (w + 0.03 * Eigen::Vector3d(normal(rng), normal(rng), normal(rng))).transpose();
      s.omega_in_sensor.row(i) =
          (ct_from_sensor.conjugate() * w + bias + 0.01 * Eigen::Vector3d(normal(rng), normal(rng), normal(rng)))
              .transpose();
    }
    segments.push_back(std::move(s));
  }
  return segments;
}

void BM_PooledAlignment18Trials(benchmark::State& state) {
  const std::vector<AlignmentSegment> segments = make_segments();
  for (auto _ : state) {
    AlignmentResult r = estimate_sensor_alignment(segments, kRateHz);
    benchmark::DoNotOptimize(r);
  }
  state.SetItemsProcessed(state.iterations() * kTrials * kSamples);
}
BENCHMARK(BM_PooledAlignment18Trials)->Unit(benchmark::kMillisecond);

void BM_TrackCluster3000Frames(benchmark::State& state) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal;
  const std::vector<NamedPoint> cluster = {
      {"A", {0.10, 0.02, 0.15}}, {"B", {0.16, -0.03, 0.18}}, {"C", {0.12, 0.05, 0.24}}, {"D", {0.07, -0.01, 0.21}}};
  MarkerRecording rec;
  for (const auto& p : cluster) {
    Series3 traj(kSamples, 3);
    for (int i = 0; i < kSamples; ++i) {
      const double t = i / kRateHz;
      traj.row(i) = (orientation(t, 0.0) * p.position_in_ct + Eigen::Vector3d(0.3 * std::sin(t), 0.1, 0.8) +
                     2e-4 * Eigen::Vector3d(normal(rng), normal(rng), normal(rng)))
                        .transpose();
    }
    traj.middleRows(1000, 6).setConstant(std::nan(""));  // one bridged gap per marker
    rec.names.push_back(p.name);
    rec.positions_in_lab.push_back(traj);
  }
  for (auto _ : state) {
    ClusterTrack track = track_cluster(rec, cluster);
    benchmark::DoNotOptimize(track);
  }
  state.SetItemsProcessed(state.iterations() * kSamples);
}
BENCHMARK(BM_TrackCluster3000Frames)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace imualign
