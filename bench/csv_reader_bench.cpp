// CSV reader throughput (MB/s) on trial-sized files: 30 s x 100 Hz of IMU data (7 columns) and of markers for
// two 4-marker clusters (25 columns), numbers printed like the phantom's (7 significant digits), plus a
// file of 100 such trials' IMU rows to measure the steady state. Target: >= 100 MB/s. Plus the rejection of a
// 100,000-column header.
#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include <cmath>
#include <random>
#include <string>

#include "imualign/core/error.h"
#include "imualign/io/tables/csv.h"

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

// A marker file whose header has 100,000 extra columns (0.7 MB): rejected by the header-width cap in
// microseconds and without memory per column (it used to take 2.4 GB and 6 s before failing).
void BM_WideHeaderRejected(benchmark::State& state) {
  static const std::string text = [] {
    std::string t = "time_s";
    for (int c = 0; c < 100000; ++c) t += fmt::format(",c{}", c);
    t += '\n';
    for (int r = 0; r < 100; ++r) t += "0" + std::string(100000, ',') + "\n";
    return t;
  }();
  const imualign::CsvHeaderPlan plan = [](const std::vector<std::string>& header) {
    return std::vector<imualign::CsvColumn>(header.size(), imualign::CsvColumn::ignore);
  };
  for (auto _ : state) {
    try {
      imualign::parse_csv(text, "wide.csv", plan);
      state.SkipWithError("the wide header was accepted");
      break;
    } catch (const imualign::InputError& e) {
      benchmark::DoNotOptimize(e.what());
    }
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(text.size()));
}

BENCHMARK(BM_ImuTrial);
BENCHMARK(BM_MarkerTrial);
BENCHMARK(BM_ImuHundredTrials);
BENCHMARK(BM_WideHeaderRejected);

}  // namespace
