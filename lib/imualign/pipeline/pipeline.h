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
  /// The marker study's input checks that need the tracked clusters (pipeline.cpp): each trial's IMU must turn as far
  /// as its cluster (within 3x either way, "imu_to_cluster_rate_ratio"), else InputError: a gyroscope in another
  /// unit than declared; and with `alignment: pooled`, each trial's own sensor-to-cluster rotation must lie within
  /// max_trial_alignment_spread_deg of the pooled one (the sensors stay mounted), else InputError: IMU files of
  /// another bone or trial, or out of step with the markers. A
  /// sweep of simulated studies, right by construction, turns them off so that extreme swept noise does not stop it.
  bool check_plausibility = true;
  /// The mounting check's bound, degrees (study.yaml `limits.alignment_spread_deg`).
  double max_trial_alignment_spread_deg = 10.0;
};

/// Runs every stage. Throws InputError for a study that cannot be processed (a trial too short for its
/// windows, an unusable specimen); numerical failures of single windows are reported in the result.
PipelineResult run_pipeline(const Study& study, const PipelineOptions& options,
                            const PipelineRunOptions& run_options = {});

/// The same, releasing each trial's marker trajectories (study.trials[i].markers, emptied) as soon as both its
/// clusters are tracked: no later stage reads them, and in a large study they are the largest input (19 doubles
/// per sample for six markers). The result is the one run_pipeline gives; the rest of the study is untouched.
/// For a caller that needs nothing of the markers afterwards (`imualign run`, a sweep unit).
PipelineResult run_pipeline_releasing_markers(Study& study, const PipelineOptions& options,
                                              const PipelineRunOptions& run_options = {});

}  // namespace imualign
