// The clock-offset estimate (calibration/clock_offset.h) as the pipeline runs it on every tracked trial to find the
// offset the data still show after the declared sync: two bones, lags within +-0.2 s, 3000 samples at 100 Hz (T01
// of the sample study: its gyroscopes' rate norms against the same norms a sample later, so that the peak is
// clear), on one common grid; and the general estimator, which interpolates the optical series, on the same inputs.
#include <benchmark/benchmark.h>

#include "imualign/calibration/clock_offset.h"
#include "imualign/io/study/study_reader.h"

namespace {

struct Inputs {
  std::vector<imualign::RateNorm> inertial, optical;
  std::vector<Eigen::VectorXd> inertial_rate, optical_rate;
  imualign::ClockOffsetOptions options;
};

const Inputs& inputs() {
  static const Inputs in = [] {
    const imualign::LoadedStudy loaded =
        imualign::read_study(std::string(IMUALIGN_SOURCE_DIR) + "/sample_trials/study.yaml");
    const imualign::Trial& trial = loaded.study.trials.front();
    Inputs out;
    out.options.max_offset_s = 0.2;
    const Eigen::Index n = trial.imu_femur.gyr_rad_s.rows();
    const Eigen::VectorXd time_s = Eigen::VectorXd::LinSpaced(n, 0.0, static_cast<double>(n - 1)) / 100.0;
    for (const imualign::ImuRecording* imu : {&trial.imu_femur, &trial.imu_tibia}) {
      const imualign::RateNorm g = imualign::rate_norm_from_gyroscope(imu->gyr_rad_s, time_s, out.options.baseline_s);
      imualign::RateNorm o = g;
      o.rate_rad_s.tail(n - 1) = g.rate_rad_s.head(n - 1).eval();
      out.inertial.push_back(g);
      out.optical.push_back(o);
      out.inertial_rate.push_back(g.rate_rad_s);
      out.optical_rate.push_back(o.rate_rad_s);
    }
    return out;
  }();
  return in;
}

void BM_ClockOffsetOnGrid(benchmark::State& state) {
  const Inputs& in = inputs();
  for (auto _ : state)
    benchmark::DoNotOptimize(
        imualign::estimate_clock_offset_on_grid(in.inertial_rate, in.optical_rate, 0.01, in.options));
}

void BM_ClockOffsetGeneral(benchmark::State& state) {
  const Inputs& in = inputs();
  for (auto _ : state) benchmark::DoNotOptimize(imualign::estimate_clock_offset(in.inertial, in.optical, in.options));
}

}  // namespace

BENCHMARK(BM_ClockOffsetOnGrid)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ClockOffsetGeneral)->Unit(benchmark::kMicrosecond);
