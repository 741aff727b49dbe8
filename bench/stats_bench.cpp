// Hodges-Lehmann shift and interval of the Mann-Whitney comparison: the sorted-pairs code it replaced against the
// selection on the implicit difference matrix (stats/hodges_lehmann.h), at the window-table sizes of the
// reliability issue. A comparison of two of the four models sees a quarter of the window rows per sample, so
// 2,880 rows -> 720 x 720 and 28,800 rows -> 7,200 x 7,200 differences.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "imualign/stats/hodges_lehmann.h"
#include "imualign/stats/mann_whitney.h"

namespace imualign {
namespace {

struct Samples {
  std::vector<double> a, b;
};

// Angular errors in degrees, rounded to 1e-3 deg as windows.csv holds them (so there are ties).
Samples window_errors(std::int64_t rows) {
  std::mt19937_64 engine(20211);
  std::gamma_distribution<double> error_deg(2.0, 1.5);
  Samples s;
  s.a.resize(static_cast<std::size_t>(rows / 4));
  s.b.resize(static_cast<std::size_t>(rows / 4));
  for (double& x : s.a) x = std::round(1000.0 * (0.4 + error_deg(engine))) / 1000.0;
  for (double& y : s.b) y = std::round(1000.0 * error_deg(engine)) / 1000.0;
  return s;
}

// Rank q of a 95% two-sided normal-approximation interval (the q-th smallest and largest differences), as
// mann_whitney picks it, with the untied sigma (ties move q by a little, not the cost).
std::uint64_t interval_rank(const Samples& s) {
  const double mn = static_cast<double>(s.a.size()) * static_cast<double>(s.b.size());
  const double sigma = std::sqrt(mn * static_cast<double>(s.a.size() + s.b.size() + 1) / 12.0);
  return static_cast<std::uint64_t>(std::max(1.0, std::floor(mn / 2.0 - 1.959963984540054 * sigma)));
}

// The replaced code: all n_a n_b differences, sorted, three order statistics read off.
void BM_ShiftSortedPairs(benchmark::State& state) {
  const Samples s = window_errors(state.range(0));
  for (auto _ : state) {
    std::vector<double> diffs;
    diffs.reserve(s.a.size() * s.b.size());
    for (double x : s.a)
      for (double y : s.b) diffs.push_back(x - y);
    std::sort(diffs.begin(), diffs.end());
    const std::size_t n = diffs.size();
    const std::size_t q = interval_rank(s);
    const double median = n % 2 == 1 ? diffs[n / 2] : 0.5 * (diffs[n / 2 - 1] + diffs[n / 2]);
    benchmark::DoNotOptimize(median);
    benchmark::DoNotOptimize(diffs[q - 1]);
    benchmark::DoNotOptimize(diffs[n - q]);
  }
  state.SetLabel(std::to_string(s.a.size()) + " x " + std::to_string(s.b.size()));
}
BENCHMARK(BM_ShiftSortedPairs)->Arg(2880)->Arg(28800)->Unit(benchmark::kMillisecond)->UseRealTime();

// The selection: sort each sample, then the median and the two interval limits on the implicit matrix.
void BM_ShiftSelection(benchmark::State& state) {
  const Samples s = window_errors(state.range(0));
  for (auto _ : state) {
    const stats::PairwiseDifferences diffs(s.a, s.b);
    const std::uint64_t n = diffs.size();
    const std::uint64_t q = interval_rank(s);
    benchmark::DoNotOptimize(diffs.median());
    benchmark::DoNotOptimize(diffs.kth_smallest(q));
    benchmark::DoNotOptimize(diffs.kth_smallest(n - q + 1));
  }
  state.SetLabel(std::to_string(s.a.size()) + " x " + std::to_string(s.b.size()));
}
BENCHMARK(BM_ShiftSelection)->Arg(2880)->Arg(28800)->Arg(288000)->Unit(benchmark::kMillisecond)->UseRealTime();

// The whole Mann-Whitney comparison (ranks, p, shift and interval) as the analysis plan runs it.
void BM_MannWhitney(benchmark::State& state) {
  const Samples s = window_errors(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(stats::mann_whitney(s.a, s.b).ci_high);
  state.SetLabel(std::to_string(s.a.size()) + " x " + std::to_string(s.b.size()));
}
BENCHMARK(BM_MannWhitney)->Arg(2880)->Arg(28800)->Arg(288000)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace imualign
