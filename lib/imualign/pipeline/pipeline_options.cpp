#include "imualign/pipeline/pipeline_options.h"

#include <fmt/format.h>

#include <cmath>

#include "imualign/core/error.h"

namespace imualign {

void AnglesOptions::validate() const {
  if (tibia_sign < -1 || tibia_sign > 1)
    throw InputError(fmt::format("pipeline.angles.tibia_sign: expected -1, 0 (from the data) or +1, got {}", tibia_sign));
  if (flexion_sign < -1 || flexion_sign > 1)
    throw InputError(
        fmt::format("pipeline.angles.flexion_sign: expected -1, 0 (from the data) or +1, got {}", flexion_sign));
}

void ModelSignalOptions::validate() const {
  if (!(std::isfinite(lowpass_hz) && lowpass_hz >= 0.0))
    throw InputError(fmt::format("pipeline.models.lowpass_hz: expected 0 (off) or a cut-off in Hz, got {}", lowpass_hz));
  if (lowpass_order < 1 || lowpass_order > 8)
    throw InputError(fmt::format("pipeline.models.lowpass_order: expected 1 to 8, got {}", lowpass_order));
}

void PipelineOptions::validate() const {
  tracking.validate();
  alignment.validate();
  hinge.validate();
  two_axes.validate();
  knee_2dof.validate();
  trust.validate();
  models.validate();
  angles.validate();
}

}  // namespace imualign
