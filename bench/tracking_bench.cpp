// Cluster tracking, 3x3 SVD (Kabsch, fit_rigid_svd) against the quaternion solver (Horn 1987 with a warm-started
// Newton step, ClusterRegistration): one rigid fit of a 4-marker cluster, one 3000-frame trial, and the tracking of
// both bones over the 18 trials of the paper phantom (2 x 18 x 3000 = 108,000 fits), single thread.
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <random>

#include "imualign/geometry/cluster_tracking.h"
#include "imualign/geometry/rigid_registration.h"
#include "imualign/geometry/rigid_registration_quat.h"
#include "imualign/simulation/phantom.h"

namespace imualign {
namespace {

constexpr int kFrames = 3000;

/// A 4-marker cluster and kFrames noisy frames of it on a smooth motion, as columns of 3 x 4 targets.
struct Frames {
  Eigen::Matrix3Xd source{3, 4};
  std::vector<Eigen::Matrix3Xd> targets;
};

const Frames& frames() {
  static const Frames f = [] {
    Frames out;
    out.source << 0.10, 0.16, 0.12, 0.07, 0.02, -0.03, 0.05, -0.01, 0.15, 0.18, 0.24, 0.21;
    std::mt19937_64 rng(7);
    std::normal_distribution<double> normal;
    for (int i = 0; i < kFrames; ++i) {
      const double t = i / 100.0;
      const Eigen::Quaterniond q =
          Eigen::Quaterniond(Eigen::AngleAxisd(0.9 * std::sin(2.5 * t), Eigen::Vector3d::UnitZ())) *
          Eigen::Quaterniond(Eigen::AngleAxisd(0.6 * std::sin(4.4 * t), Eigen::Vector3d::UnitX()));
      Eigen::Matrix3Xd target =
          (q.toRotationMatrix() * out.source).colwise() + Eigen::Vector3d(0.3 * std::sin(t), 0.1, 0.8);
      for (int m = 0; m < 4; ++m) target.col(m) += 2e-4 * Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
      out.targets.push_back(target);
    }
    return out;
  }();
  return f;
}

void BM_RigidFitSvd(benchmark::State& state) {
  const Frames& f = frames();
  std::size_t i = 0;
  for (auto _ : state) {
    RigidFit fit = fit_rigid_svd(f.source, f.targets[i++ % kFrames]);
    benchmark::DoNotOptimize(fit);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_RigidFitSvd);

void BM_RigidFitQuatCold(benchmark::State& state) {
  const Frames& f = frames();
  std::size_t i = 0;
  for (auto _ : state) {
    QuatRigidFit fit = fit_rigid_quat(f.source, f.targets[i++ % kFrames]);
    benchmark::DoNotOptimize(fit);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_RigidFitQuatCold);

void BM_RigidFitQuatWarm(benchmark::State& state) {
  const Frames& f = frames();
  ClusterRegistration registration(f.source);
  std::size_t i = 0;
  double newton_steps = 0.0;
  for (auto _ : state) {
    QuatRigidFit fit = registration.fit(f.targets[i++ % kFrames]);
    newton_steps += fit.solver.newton_iterations;
    benchmark::DoNotOptimize(fit);
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["newton_per_fit"] = newton_steps / double(state.iterations());
}
BENCHMARK(BM_RigidFitQuatWarm);

const PhantomStudy& paper_study() {
  static const PhantomStudy study = simulate_phantom(phantom_preset("paper"), 2021);
  return study;
}

/// Both bones of trial state.range(1) (or every trial for -1) with solver state.range(0) (0 svd, 1 quaternion).
void BM_TrackPaper(benchmark::State& state) {
  const PhantomStudy& phantom = paper_study();
  TrackingOptions options;
  options.solver = state.range(0) == 0 ? RigidSolver::svd : RigidSolver::quaternion;
  const std::size_t first = state.range(1) < 0 ? 0 : static_cast<std::size_t>(state.range(1));
  const std::size_t last = state.range(1) < 0 ? phantom.study.trials.size() : first + 1;
  std::int64_t fits = 0;
  for (auto _ : state) {
    // The tracks are kept until every trial is done, as the pipeline keeps them (freeing each at once would make
    // the allocator hand its pages back to the kernel, and fault them in again, on every trial).
    std::vector<ClusterTrack> tracks;
    tracks.reserve(2 * (last - first));
    for (std::size_t k = first; k < last; ++k) {
      const Trial& trial = phantom.study.trials[k];
      tracks.push_back(track_cluster(trial.markers, phantom.study.specimen.femur.cluster, options));
      tracks.push_back(track_cluster(trial.markers, phantom.study.specimen.tibia.cluster, options));
      fits += static_cast<std::int64_t>(tracks[tracks.size() - 2].valid.size() + tracks.back().valid.size());
    }
    benchmark::DoNotOptimize(tracks.data());
  }
  state.SetItemsProcessed(fits);
  state.SetLabel(options.solver == RigidSolver::svd ? "svd" : "quaternion");
}
BENCHMARK(BM_TrackPaper)
    ->ArgNames({"quat", "trial"})
    ->Args({0, 0})
    ->Args({1, 0})
    ->Args({0, -1})
    ->Args({1, -1})
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace imualign
