#pragma once
// The parameters a sweep may vary: phantom fields (dotted names of PhantomConfig, e.g. noise.marker_noise_m),
// study/protocol factors (rom_deg, plane, excitation, windows.*) and pipeline options (alignment, hinge.*, ...).
// One registry serves the YAML parser (names, kinds), the unit set-up (applying values) and the docs
// (`imualign sweep --list-parameters`).
#include <functional>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "imualign/core/study.h"
#include "imualign/pipeline/pipeline_options.h"
#include "imualign/simulation/phantom.h"
#include "imualign/sweep/sweep_plan.h"

namespace imualign {

enum class SweepValueKind { real, integer, choice, boolean };

/// Everything one cell configures: the phantom, the pipeline and the trial design.
struct SweepUnitSetup {
  PhantomConfig phantom;
  PipelineOptions pipeline;
  std::vector<MovementPlane> planes{MovementPlane::vertical, MovementPlane::horizontal, MovementPlane::mixed};
  std::vector<Excitation> excitations{Excitation::slow, Excitation::fast, Excitation::mixed};
  std::vector<ModelKind> models = paper_models();
};

struct SweepParameterSpec {
  std::string key;  ///< dotted name used in sweep.yaml and as the sweep.csv column
  SweepValueKind kind = SweepValueKind::real;
  std::vector<std::string> choices;                       ///< allowed names of a choice
  double min = -std::numeric_limits<double>::infinity();  ///< inclusive bounds of a number
  double max = std::numeric_limits<double>::infinity();
  std::string unit;   ///< of a number, as in the field name ("m", "deg", "rad/s", "samples", "-")
  std::string group;  ///< phantom | study | pipeline
  std::string description;
  std::function<void(SweepUnitSetup&, const SweepValue&)> apply;
};

/// Every sweepable parameter, in documentation order.
const std::vector<SweepParameterSpec>& sweep_parameters();

/// The spec of `key`, or nullptr.
const SweepParameterSpec* find_sweep_parameter(std::string_view key);

/// Empty when `value` fits the spec (kind, bounds, choices), else what is wrong, e.g. "expected an integer".
std::string check_sweep_value(const SweepParameterSpec& spec, const SweepValue& value);

/// The base preset with the cell's values applied, validated; throws InputError naming the cell and the
/// parameter when the combination is invalid (e.g. windows longer than the trials).
SweepUnitSetup sweep_unit_setup(const SweepPlan& plan, const SweepCell& cell);

}  // namespace imualign
