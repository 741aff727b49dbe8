#pragma once
// One unit of a sweep, fully in memory: simulate the cell's phantom study with the unit's seed, then run the
// validation pipeline on it (single-threaded: sweeps parallelise across units).
#include "imualign/pipeline/pipeline_result.h"
#include "imualign/sweep/sweep_parameters.h"
#include "imualign/sweep/sweep_plan.h"

namespace imualign {

struct SweepUnitOutput {
  SweepUnit unit;
  PipelineResult result;
  int trials = 0;  ///< phantom trials simulated and analysed
};

/// The unit's phantom study: the setup's phantom config simulated with unit.seed, restricted to the setup's
/// planes and excitations.
Study sweep_unit_study(const SweepUnitSetup& setup, const SweepUnit& unit);

/// simulate -> run_pipeline (jobs = 1). Throws InputError for a study the pipeline cannot process.
SweepUnitOutput run_sweep_unit(const SweepUnitSetup& setup, const SweepUnit& unit);

}  // namespace imualign
