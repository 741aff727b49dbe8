// End-to-end pipeline on the 18-trial paper phantom, in memory, and one sweep unit (simulate + pipeline).
#include <benchmark/benchmark.h>

#include "imualign/pipeline/pipeline.h"
#include "imualign/simulation/phantom.h"
#include "imualign/sweep/sweep_parameters.h"
#include "imualign/sweep/sweep_unit.h"

namespace imualign {
namespace {

const Study& paper_study() {
  static const Study study = simulate_phantom(phantom_preset("paper"), 1).study;
  return study;
}

// Tracking, alignment, 72 windows x the study's models, evaluation: what `imualign run` computes.
void BM_PipelinePaperStudy(benchmark::State& state) {
  const Study& study = paper_study();
  const PipelineOptions options;
  const PipelineRunOptions run{static_cast<int>(state.range(0))};
  std::size_t windows = 0;
  for (auto _ : state) {
    const PipelineResult result = run_pipeline(study, options, run);
    windows = result.windows.size();
    benchmark::DoNotOptimize(result.windows.data());
  }
  state.counters["rows"] = static_cast<double>(windows);
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(study.trials.size()));
  state.SetLabel("items = trials");
}
BENCHMARK(BM_PipelinePaperStudy)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// One sweep unit of the default plan: simulate the paper phantom (18 trials, 30 s) and run the pipeline
// single-threaded with all four models, as `imualign sweep` does on each worker.
void BM_SweepUnitPaper(benchmark::State& state) {
  SweepPlan plan;
  plan.models = {ModelKind::hinge_norm, ModelKind::hinge_rotation, ModelKind::two_axes, ModelKind::two_axes_pca};
  const SweepUnitSetup setup = sweep_unit_setup(plan, sweep_cell(plan, 0));
  std::uint64_t replicate = 0;
  int trials = 0;
  for (auto _ : state) {
    SweepUnit unit;
    unit.seed = unit_seed(plan.seed, 0, replicate++);
    const SweepUnitOutput out = run_sweep_unit(setup, unit);
    trials = out.trials;
    benchmark::DoNotOptimize(out.result.windows.data());
  }
  state.SetItemsProcessed(state.iterations() * trials);
  state.SetLabel("items = phantom trials");
}
BENCHMARK(BM_SweepUnitPaper)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace imualign
