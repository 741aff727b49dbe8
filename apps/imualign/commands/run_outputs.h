#pragma once
// The outputs of `imualign run`: result tables, statistics and report, built whole in a staging folder and
// swapped in at the end, so that a failure anywhere leaves the previous results as they were.
#include <filesystem>
#include <future>
#include <memory>
#include <string>

#include "imualign/io/tables/atomic_output.h"
#include "imualign/io/study/study_reader.h"
#include "imualign/pipeline/pipeline_result.h"
#include "imualign/report/paper_values.h"

namespace imualign::cli {

struct RunOutputOptions {
  bool write_report = true;
  bool verbose = false;
  std::filesystem::path analysis_plan;  ///< overrides the study's plan; empty: the study's (default: the paper's)
  std::filesystem::path paper_values;   ///< overrides the built-in published values; empty: built in
};

/// Checks everything that can be checked before the pipeline runs (the output location and what it holds, the
/// plan file, the published values) and creates the staging folder; write() then fills it and swaps it in.
class RunOutputs {
 public:
  /// Throws InputError for an output that is a file, the study folder itself (or a folder holding it), a
  /// non-empty folder that is not an imualign results folder, or a missing/broken plan or values file;
  /// RuntimeFailure when the location is not writable.
  RunOutputs(const LoadedStudy& loaded, const RunOutputOptions& options);

  /// Writes windows.csv, alignment.csv, run.json, the statistics and (unless disabled) the report, then
  /// replaces the results folder with them in one rename. A marker-free study (no truth) gets windows.csv,
  /// consensus.csv, run.json, a stats.json that says why there are no statistics, and its report.
  void write(const PipelineResult& result);

  /// The results folder as named in run.json and the report: relative to the study folder when inside it.
  const std::string& output_label() const { return output_label_; }

 private:
  void write_marker_free(const PipelineResult& result);
  std::future<void> start_angles_csv(const PipelineResult& result);
  void finish(std::future<void>& angles);
  const LoadedStudy& loaded_;
  RunOutputOptions options_;
  stats::AnalysisPlan plan_;
  std::string output_label_;
  std::unique_ptr<StagedFolder> staged_;
};

}  // namespace imualign::cli
