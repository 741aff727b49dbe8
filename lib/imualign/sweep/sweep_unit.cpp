#include "imualign/sweep/sweep_unit.h"

#include <algorithm>

#include "imualign/pipeline/pipeline.h"
#include "imualign/simulation/phantom.h"

namespace imualign {

Study sweep_unit_study(const SweepUnitSetup& setup, const SweepUnit& unit, TrueAxes* truth) {
  // Only the trials of the unit's planes and excitations are simulated; each has its own random stream, so they
  // are the same trials a whole study would hold.
  const auto wanted = [&](const TrialInfo& t) {
    return std::find(setup.planes.begin(), setup.planes.end(), t.plane) != setup.planes.end() &&
           std::find(setup.excitations.begin(), setup.excitations.end(), t.excitation) != setup.excitations.end();
  };
  PhantomStudy phantom = simulate_phantom(setup.phantom, unit.seed, wanted);
  phantom.study.models = setup.models;
  if (truth) *truth = {phantom.truth.femur.axis_in_sensor, phantom.truth.tibia.axis_in_sensor};
  return std::move(phantom.study);
}

SweepUnitOutput run_sweep_unit(const SweepUnitSetup& setup, const SweepUnit& unit) {
  SweepUnitOutput out;
  Study study = sweep_unit_study(setup, unit, &out.truth);
  out.unit = unit;
  out.trials = static_cast<int>(study.trials.size());
  // A sweep reads only the axes: the knee-angle stage would cost a VQF and heading pass per trial per unit.
  PipelineOptions pipeline = setup.pipeline;
  pipeline.angles.enabled = false;
  out.result =
      run_pipeline_releasing_markers(study, pipeline, PipelineRunOptions{.jobs = 1, .check_plausibility = false});
  return out;
}

}  // namespace imualign
