// End-to-end pipeline on the 18-trial paper phantom, in memory, and one sweep unit (simulate + pipeline).
#include <benchmark/benchmark.h>

#include "imualign/geometry/cluster_tracking.h"
#include "imualign/pipeline/knee_angles.h"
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

// The same without the knee-angle stage (pipeline.angles.enabled: false), as sweeps run it.
void BM_PipelinePaperStudyNoAngles(benchmark::State& state) {
  const Study& study = paper_study();
  PipelineOptions options;
  options.angles.enabled = false;
  const PipelineRunOptions run{static_cast<int>(state.range(0))};
  for (auto _ : state) {
    const PipelineResult result = run_pipeline(study, options, run);
    benchmark::DoNotOptimize(result.windows.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(study.trials.size()));
  state.SetLabel("items = trials");
}
BENCHMARK(BM_PipelinePaperStudyNoAngles)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// The knee-angle stage of one 30 s trial (optical Grood & Suntay angles + the IMU-only path + comparison), given the
// tracked clusters.
void BM_KneeAnglesOneTrial(benchmark::State& state) {
  const Study& study = paper_study();
  const Trial& trial = study.trials.front();
  const ClusterTrack femur = track_cluster(trial.markers, study.specimen.femur.cluster);
  const ClusterTrack tibia = track_cluster(trial.markers, study.specimen.tibia.cluster);
  const AnatomicalFrames frames = anatomical_frames(study.specimen);
  KneeAngleOptions options;
  options.window_length = study.windows.length;
  for (auto _ : state) {
    const TrialKneeAngles a = trial_knee_angles(trial, femur.lab_from_ct_rotation, femur.valid,
                                                tibia.lab_from_ct_rotation, tibia.valid, frames, study.specimen.side,
                                                study.sample_rate_hz, options);
    benchmark::DoNotOptimize(a.imu_flexion_deg.data());
  }
  state.SetItemsProcessed(state.iterations());
  state.SetLabel("items = trials");
}
BENCHMARK(BM_KneeAnglesOneTrial)->Unit(benchmark::kMillisecond)->UseRealTime();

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
