#pragma once
// The outputs of `imualign run`: result tables, statistics and report, written whole or not at all.
#include "imualign/io/study_reader.h"
#include "imualign/pipeline/pipeline_result.h"

namespace imualign::cli {

struct RunOutputOptions {
  bool write_report = true;
  bool verbose = false;
  std::filesystem::path analysis_plan;  ///< overrides the study's plan; empty: the study's (default: the paper's)
};

/// Writes windows.csv, alignment.csv, run.json and the statistics as one atomic batch into
/// loaded.output_dir, then the report from those files.
void write_run_outputs(const LoadedStudy& loaded, const PipelineResult& result, const RunOutputOptions& options);

}  // namespace imualign::cli
