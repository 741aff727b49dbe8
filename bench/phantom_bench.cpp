// The digital cadaver phantom: the 18-trial paper study and its cost per trial.
#include <benchmark/benchmark.h>

#include "imualign/simulation/phantom.h"

namespace imualign {
namespace {

// The whole paper design (3 planes x 3 excitations x 2 RoM, 30 s at 100 Hz); items = trials, so the
// reported items/s is the simulation rate per trial.
void BM_SimulatePaperStudy(benchmark::State& state) {
  const PhantomConfig config = phantom_preset("paper");
  std::uint64_t seed = 1;
  std::size_t trials = 0;
  for (auto _ : state) {
    const PhantomStudy s = simulate_phantom(config, seed++);
    trials = s.study.trials.size();
    benchmark::DoNotOptimize(s.study.trials.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(trials));
  state.SetLabel("items = trials");
}
BENCHMARK(BM_SimulatePaperStudy)->Unit(benchmark::kMillisecond)->UseRealTime();

// One RoM level (9 trials): the public API simulates whole designs, so one trial is measured per item.
void BM_SimulateTrialsOfOneRom(benchmark::State& state) {
  PhantomConfig config = phantom_preset("paper");
  config.rom_deg = {static_cast<double>(state.range(0))};
  std::uint64_t seed = 1;
  std::size_t trials = 0;
  for (auto _ : state) {
    const PhantomStudy s = simulate_phantom(config, seed++);
    trials = s.study.trials.size();
    benchmark::DoNotOptimize(s.study.trials.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(trials));
  state.SetLabel("items = trials");
}
BENCHMARK(BM_SimulateTrialsOfOneRom)->Arg(60)->Arg(110)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace imualign
