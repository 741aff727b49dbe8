#include "imualign/sweep/sweep_unit.h"

#include <algorithm>

#include "imualign/pipeline/pipeline.h"
#include "imualign/simulation/phantom.h"

namespace imualign {

Study sweep_unit_study(const SweepUnitSetup& setup, const SweepUnit& unit) {
  PhantomStudy phantom = simulate_phantom(setup.phantom, unit.seed);
  std::vector<Trial>& trials = phantom.study.trials;
  auto wanted = [&](const Trial& t) {
    return std::find(setup.planes.begin(), setup.planes.end(), t.info.plane) != setup.planes.end() &&
           std::find(setup.excitations.begin(), setup.excitations.end(), t.info.excitation) != setup.excitations.end();
  };
  trials.erase(std::remove_if(trials.begin(), trials.end(), [&](const Trial& t) { return !wanted(t); }), trials.end());
  phantom.study.models = setup.models;
  return std::move(phantom.study);
}

SweepUnitOutput run_sweep_unit(const SweepUnitSetup& setup, const SweepUnit& unit) {
  const Study study = sweep_unit_study(setup, unit);
  SweepUnitOutput out;
  out.unit = unit;
  out.trials = static_cast<int>(study.trials.size());
  out.result = run_pipeline(study, setup.pipeline, PipelineRunOptions{1});
  return out;
}

}  // namespace imualign
