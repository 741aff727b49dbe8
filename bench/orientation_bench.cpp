// Basic VQF 6D orientation of one IMU over a 30 s, 100 Hz phantom trial (3000 samples).
#include <benchmark/benchmark.h>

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

}  // namespace
