// The IMU-only path (`imualign estimate`, pipeline/imu_only.h) on one 30 s, 100 Hz phantom trial pair (3000
// samples): the target is <= 50 ms. Variants: Eq. (2) alone and with the relative models (Eq. 3, two_axes,
// two_axes_pca with their bootstrap uncertainty), consecutive and active windows, one or two heading passes, with and
// without the gyroscope-accelerometer cross-check.
#include <benchmark/benchmark.h>

#include "imualign/pipeline/imu_only.h"
#include "imualign/simulation/phantom.h"

namespace imualign {
namespace {

const Trial& paper_trial() {
  static const PhantomStudy study = simulate_phantom(phantom_preset("paper"), 1);
  return study.study.trials.front();
}

// Arguments: relative models (0: Eq. 2 only, 1: all three), windows (0: consecutive, 1: active), heading passes,
// the gyroscope-accelerometer flexion cross-check (0: off, 1: on, the default).
void BM_EstimateImuOnlyTrial(benchmark::State& state) {
  const Trial& trial = paper_trial();
  ImuOnlyOptions options;
  if (state.range(0) == 0) options.relative_models.clear();
  options.windows = state.range(1) == 0 ? ImuOnlyWindows::consecutive : ImuOnlyWindows::active;
  options.heading_passes = static_cast<int>(state.range(2));
  options.flexion_fusion = state.range(3) != 0;
  std::size_t windows = 0;
  for (auto _ : state) {
    const ImuOnlyResult r = estimate_imu_only(trial.imu_femur, trial.imu_tibia, 100.0, options);
    windows = r.hinge_norm().windows.size();
    benchmark::DoNotOptimize(r.flexion_deg.data());
  }
  state.counters["windows"] = static_cast<double>(windows);
  state.SetItemsProcessed(state.iterations() * trial.imu_femur.gyr_rad_s.rows());
  state.SetLabel("items = samples");
}
BENCHMARK(BM_EstimateImuOnlyTrial)
    ->ArgNames({"relative", "active", "passes", "fusion"})
    ->Args({0, 0, 1, 0})
    ->Args({1, 0, 1, 0})
    ->Args({1, 1, 1, 0})
    ->Args({1, 1, 2, 0})
    ->Args({1, 1, 1, 1})
    ->Args({1, 0, 1, 1})
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace imualign
