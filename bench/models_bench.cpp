// Single-thread timings of the alignment models on one 500-sample window (paper: 4 x 500-sample windows per trial).
// Targets: hinge models < 100 us, two-axes models < 20 us, knee_2dof <= 150 us per window.
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "imualign/geometry/rotation.h"
#include "imualign/models/hinge.h"
#include "imualign/models/knee_2dof.h"
#include "imualign/models/two_axes.h"
#include "imualign/models/two_axes_uncertainty.h"
#include "imualign/simulation/phantom.h"

namespace imualign {
namespace {

struct Window {
  Series3 omega_femur, omega_tibia;
  RotationSeries tibia_from_femur;
};

// A hinge knee with the femur rotating in 3D and flexion about the hinge, white gyroscope noise 0.01 rad/s; with
// axial_rad > 0, also an axial rotation r(t) = axial_rad sin(2.9 t + 0.7) about a tibia-fixed axis k orthogonal to
// the hinge (a 2-DoF knee, the knee_2dof model's case).
Window make_window(double axial_rad = 0.0) {
  constexpr int kSamples = 500;
  constexpr double kRateHz = 100.0;
  std::mt19937_64 rng(2021);
  std::normal_distribution<double> normal;
  auto unit = [&] { return Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized(); };
  auto rotation = [&] { return Eigen::Quaterniond(normal(rng), normal(rng), normal(rng), normal(rng)).normalized(); };
  const Eigen::Quaterniond femur_bone_from_sensor = rotation(), tibia_bone_from_sensor = rotation(), q0 = rotation();
  const Eigen::Vector3d hinge = unit();
  const Eigen::Vector3d axes[3] = {unit(), unit(), unit()};
  const double freq[3] = {2.3, 3.7, 5.1}, phase[3] = {0.3, 1.9, 4.0};
  Window w;
  w.omega_femur.resize(kSamples, 3);
  w.omega_tibia.resize(kSamples, 3);
  for (int s = 0; s < kSamples; ++s) {
    const double t = s / kRateHz;
    Eigen::Quaterniond world_from_femur = Eigen::Quaterniond::Identity();
    Eigen::Vector3d omega_femur = Eigen::Vector3d::Zero();
    for (int i = 0; i < 3; ++i) {
      const Eigen::Quaterniond r(Eigen::AngleAxisd(0.8 * std::sin(freq[i] * t + phase[i]), axes[i]));
      omega_femur = r.conjugate() * omega_femur + 0.8 * freq[i] * std::cos(freq[i] * t + phase[i]) * axes[i];
      world_from_femur = world_from_femur * r;
    }
    const double flex = 0.6 + 0.5 * std::sin(4.4 * t), flex_rate = 0.5 * 4.4 * std::cos(4.4 * t);
    const Eigen::Vector3d k = q0.conjugate() * any_orthogonal(hinge);
    const double axial = axial_rad * std::sin(2.9 * t + 0.7), axial_rate = axial_rad * 2.9 * std::cos(2.9 * t + 0.7);
    const Eigen::Quaterniond femur_from_tibia =
        Eigen::Quaterniond(Eigen::AngleAxisd(flex, hinge)) * q0 * Eigen::Quaterniond(Eigen::AngleAxisd(axial, k));
    const Eigen::Vector3d omega_tibia =
        femur_from_tibia.conjugate() * (omega_femur + flex_rate * hinge) + axial_rate * k;
    w.omega_femur.row(s) = (femur_bone_from_sensor.conjugate() * omega_femur).transpose();
    w.omega_tibia.row(s) = (tibia_bone_from_sensor.conjugate() * omega_tibia).transpose();
    w.tibia_from_femur.push_back(
        ((femur_from_tibia * tibia_bone_from_sensor).conjugate() * femur_bone_from_sensor).normalized());
    for (int c = 0; c < 3; ++c) {
      w.omega_femur(s, c) += 0.01 * normal(rng);
      w.omega_tibia(s, c) += 0.01 * normal(rng);
    }
  }
  return w;
}

const Window& window() {
  static const Window w = make_window();
  return w;
}

// Axial rotation of the 2-DoF window: 0.2 rad (+-11.5 deg, the knee_2dof preset's +-12 deg).
const Window& window_2dof() {
  static const Window w = make_window(0.2);
  return w;
}

void BM_HingeNorm(benchmark::State& state) {
  const Window& w = window();
  for (auto _ : state) benchmark::DoNotOptimize(estimate_hinge_norm(w.omega_femur, w.omega_tibia));
}
void BM_HingeRotation(benchmark::State& state) {
  const Window& w = window();
  for (auto _ : state) {
    benchmark::DoNotOptimize(estimate_hinge_rotation(w.omega_femur, w.omega_tibia, w.tibia_from_femur));
  }
}
void BM_TwoAxes(benchmark::State& state) {
  const Window& w = window();
  for (auto _ : state) benchmark::DoNotOptimize(estimate_two_axes(w.omega_femur, w.omega_tibia, w.tibia_from_femur));
}
void BM_TwoAxesPca(benchmark::State& state) {
  const Window& w = window();
  for (auto _ : state) {
    benchmark::DoNotOptimize(estimate_two_axes_pca(w.omega_femur, w.omega_tibia, w.tibia_from_femur));
  }
}

// axis_sd_deg of the two-axes models: the seeded moving-block bootstrap (50 replicates of the estimator) that every
// two-axes window of a study runs; state.range(0) = 1 for the batch (PCA) estimator.
void BM_TwoAxesBootstrapSpread(benchmark::State& state) {
  const Window& w = window_2dof();
  const bool batch = state.range(0) == 1;
  const TwoAxesResult estimate = batch ? estimate_two_axes_pca(w.omega_femur, w.omega_tibia, w.tibia_from_femur)
                                       : estimate_two_axes(w.omega_femur, w.omega_tibia, w.tibia_from_femur);
  for (auto _ : state)
    benchmark::DoNotOptimize(
        two_axes_bootstrap_spread(w.omega_femur, w.omega_tibia, w.tibia_from_femur, estimate, batch, {}, {}));
}

void BM_Knee2Dof(benchmark::State& state) {
  const Window& w = window_2dof();
  for (auto _ : state) {
    benchmark::DoNotOptimize(estimate_knee_2dof(w.omega_femur, w.omega_tibia, w.tibia_from_femur));
  }
}
void BM_Knee2DofHingeWindow(benchmark::State& state) {
  const Window& w = window();
  for (auto _ : state) {
    benchmark::DoNotOptimize(estimate_knee_2dof(w.omega_femur, w.omega_tibia, w.tibia_from_femur));
  }
}

// First 500-sample window of the first slow, mixed-plane trial of the paper phantom (seed 1): gyroscopes,
// accelerometers and the central-difference angular accelerations, for the hinge models' accelerometer term.
struct AccWindow {
  Series3 omega_femur, omega_tibia;
  HingeAccelerometers acc;
};
const AccWindow& acc_window() {
  static const AccWindow w = [] {
    bool taken = false;
    const PhantomStudy p = simulate_phantom(phantom_preset("paper"), 1, [&](const TrialInfo& info) {
      const bool want = !taken && info.excitation == Excitation::slow && info.plane == MovementPlane::mixed;
      taken = taken || want;
      return want;
    });
    const Trial& t = p.study.trials.front();
    const int n = p.study.windows.length;
    AccWindow a;
    a.omega_femur = t.imu_femur.gyr_rad_s.topRows(n);
    a.omega_tibia = t.imu_tibia.gyr_rad_s.topRows(n);
    a.acc = {t.imu_femur.acc_m_s2.topRows(n), t.imu_tibia.acc_m_s2.topRows(n),
             angular_acceleration(t.imu_femur.gyr_rad_s, p.study.sample_rate_hz).topRows(n),
             angular_acceleration(t.imu_tibia.gyr_rad_s, p.study.sample_rate_hz).topRows(n)};
    return a;
  }();
  return w;
}
void BM_HingeNormPhantomSlow(benchmark::State& state) {
  const AccWindow& w = acc_window();
  for (auto _ : state) benchmark::DoNotOptimize(estimate_hinge_norm(w.omega_femur, w.omega_tibia));
}
void BM_HingeNormAccelerometerPhantomSlow(benchmark::State& state) {
  const AccWindow& w = acc_window();
  HingeOptions o;
  o.accelerometer_weight = 0.3;
  for (auto _ : state) benchmark::DoNotOptimize(estimate_hinge_norm(w.omega_femur, w.omega_tibia, w.acc, o));
}

BENCHMARK(BM_HingeNorm)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_HingeRotation)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_TwoAxes)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_TwoAxesPca)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_TwoAxesBootstrapSpread)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Knee2Dof)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Knee2DofHingeWindow)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_HingeNormPhantomSlow)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_HingeNormAccelerometerPhantomSlow)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace imualign
