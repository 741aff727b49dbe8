// Basic VQF 6D orientation of one IMU, and the gyroscope-accelerometer hinge angle of the pair, over a 30 s, 100 Hz
// phantom trial (3000 samples).
#include <benchmark/benchmark.h>

#include "imualign/orientation/hinge_angle_fusion.h"
#include "imualign/orientation/vqf_basic.h"
#include "imualign/simulation/phantom.h"

namespace {

void BM_VqfBasicTrial(benchmark::State& state) {
  const imualign::PhantomStudy study = imualign::simulate_phantom(imualign::phantom_preset("paper"), 1);
  const imualign::Trial& trial = study.study.trials.front();
  for (auto _ : state) {
    auto r = imualign::estimate_orientation_vqf_basic(trial.imu_femur.gyr_rad_s, trial.imu_femur.acc_m_s2, 100.0);
    benchmark::DoNotOptimize(r.earth_from_sensor.data());
  }
  state.SetItemsProcessed(state.iterations() * trial.imu_femur.gyr_rad_s.rows());
}
BENCHMARK(BM_VqfBasicTrial)->Unit(benchmark::kMicrosecond);

// Axes and joint positions fixed (as given by the models): the per-sample cost of the filter alone.
void BM_HingeAngleFusionTrial(benchmark::State& state) {
  const imualign::PhantomStudy study = imualign::simulate_phantom(imualign::phantom_preset("paper"), 1);
  const imualign::Trial& trial = study.study.trials.front();
  const Eigen::Vector3d axis_femur = study.truth.femur.axis_in_sensor;
  const Eigen::Vector3d axis_tibia = study.truth.tibia.axis_in_sensor;
  const Eigen::Vector3d joint(0.0, 0.05, 0.0);
  for (auto _ : state) {
    auto r = imualign::hinge_flexion_angle_fusion(trial.imu_femur.gyr_rad_s, trial.imu_tibia.gyr_rad_s,
                                                  trial.imu_femur.acc_m_s2, trial.imu_tibia.acc_m_s2, 100.0,
                                                  axis_femur, axis_tibia, joint, joint);
    benchmark::DoNotOptimize(r.flexion_rad.data());
  }
  state.SetItemsProcessed(state.iterations() * trial.imu_femur.gyr_rad_s.rows());
}
BENCHMARK(BM_HingeAngleFusionTrial)->Unit(benchmark::kMicrosecond);

}  // namespace
