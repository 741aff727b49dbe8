#pragma once
// The validation pipeline of Weygers et al. 2021 (Sections 2.3-2.6) on a study in memory:
// cluster tracking -> anatomical frames -> sensor-to-cluster alignment -> relative orientation ->
// windows -> alignment models -> axis errors in anatomical planes.
#include "imualign/core/study.h"
#include "imualign/pipeline/pipeline_options.h"
#include "imualign/pipeline/pipeline_result.h"

namespace imualign {

struct PipelineRunOptions {
  int jobs = 1;  ///< worker threads for the model stage; results are identical for every value
};

/// Runs every stage. Throws InputError for a study that cannot be processed (a trial too short for its
/// windows, an unusable specimen); numerical failures of single windows are reported in the result.
PipelineResult run_pipeline(const Study& study, const PipelineOptions& options,
                            const PipelineRunOptions& run_options = {});

}  // namespace imualign
