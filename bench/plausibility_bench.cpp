// The study reader's gyroscope-against-accelerometer checks (io/study/plausibility.h) on one recording of the sample
// study (T01's femur IMU, 3000 samples at 100 Hz): the ratio of turn to tilt, the misfit of gravity turned by the
// gyroscope at its declared unit and with its sign reversed (what every read of a study pays per IMU), and the same
// recording 57.3 times too large, where the misfit exceeds its limit and the scan over 161 scales runs (the error
// path).
#include <benchmark/benchmark.h>

#include "imualign/io/study/plausibility.h"
#include "imualign/io/study/study_reader.h"

namespace {

const imualign::ImuRecording& recording() {
  static const imualign::LoadedStudy loaded =
      imualign::read_study(std::string(IMUALIGN_SOURCE_DIR) + "/sample_trials/study.yaml");
  return loaded.study.trials.front().imu_femur;
}

void BM_GyroToTiltRatio(benchmark::State& state) {
  const imualign::ImuRecording& imu = recording();
  for (auto _ : state) benchmark::DoNotOptimize(imualign::gyro_to_tilt_ratio(imu.gyr_rad_s, imu.acc_m_s2, 100.0));
}

void BM_GyroGravityFitDeclaredUnit(benchmark::State& state) {
  const imualign::ImuRecording& imu = recording();
  for (auto _ : state) benchmark::DoNotOptimize(imualign::gyro_gravity_fit(imu.gyr_rad_s, imu.acc_m_s2, 100.0));
}

void BM_GyroGravityFitWrongUnitScan(benchmark::State& state) {
  const imualign::ImuRecording& imu = recording();
  const imualign::Series3 too_large = imu.gyr_rad_s * 57.29577951308232;
  for (auto _ : state) benchmark::DoNotOptimize(imualign::gyro_gravity_fit(too_large, imu.acc_m_s2, 100.0));
}

}  // namespace

BENCHMARK(BM_GyroToTiltRatio);
BENCHMARK(BM_GyroGravityFitDeclaredUnit);
BENCHMARK(BM_GyroGravityFitWrongUnitScan)->Unit(benchmark::kMillisecond);
