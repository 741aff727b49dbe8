// CSV reader throughput (MB/s) on trial-sized files: 30 s x 100 Hz of IMU data (7 columns) and of markers for
// two 4-marker clusters (25 columns), numbers printed like the phantom's (7 significant digits), plus a
// file of 100 such trials' IMU rows to measure the steady state. Target: >= 100 MB/s.
#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include <cmath>
#include <random>
#include <string>

#include "imualign/io/csv.h"

namespace {

std::string make_csv(int rows, int value_columns, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::string text = "time_s";
  for (int c = 0; c < value_columns; ++c) text += fmt::format(",c{}", c);
  text += '\n';
  for (int r = 0; r < rows; ++r) {
    text += fmt::format("{:.7g}", r / 100.0);
    for (int c = 0; c < value_columns; ++c) text += fmt::format(",{:.7g}", 0.5 * std::sin(0.01 * r + c) + 0.01 * normal(rng));
    text += '\n';
  }
  return text;
}

void run(benchmark::State& state, const std::string& text) {
  const imualign::CsvHeaderPlan plan = [](const std::vector<std::string>& header) {
    return std::vector<imualign::CsvColumn>(header.size(), imualign::CsvColumn::number_or_gap);
  };
  for (auto _ : state) {
    imualign::CsvTable table = imualign::parse_csv(text, "bench.csv", plan);
    benchmark::DoNotOptimize(table.values.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(text.size()));
}

void BM_ImuTrial(benchmark::State& state) {
  static const std::string text = make_csv(3000, 6, 1);
  run(state, text);
}
void BM_MarkerTrial(benchmark::State& state) {
  static const std::string text = make_csv(3000, 24, 2);
  run(state, text);
}
void BM_ImuHundredTrials(benchmark::State& state) {
  static const std::string text = make_csv(300000, 6, 3);
  run(state, text);
}

BENCHMARK(BM_ImuTrial);
BENCHMARK(BM_MarkerTrial);
BENCHMARK(BM_ImuHundredTrials);

}  // namespace
