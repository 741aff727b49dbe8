#pragma once
// Text of the pipeline's result tables: results/windows.csv, results/alignment.csv, results/consensus.csv (marker-free
// studies), results/run.json.
#include <ostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "imualign/pipeline/pipeline_result.h"

namespace imualign {

/// The windows.csv column order (issue 3); more columns follow these.
extern const char* const kWindowsCsvHeader;
extern const char* const kAlignmentCsvHeader;
/// The angles.csv columns (issue 12): IMU-only flexion, rotation, adduction (a hinge gives no rotation or adduction:
/// always empty), then the optical Grood & Suntay angles (internal rotation, adduction = varus positive).
extern const char* const kAnglesCsvHeader;

std::string windows_csv(const PipelineResult& result);
/// One windows.csv data row (kWindowsCsvHeader columns), without the line end: reused by sweep.csv.
std::string windows_csv_row(const WindowRecord& record);
/// How one trial's optical and inertial clocks were matched (study.yaml `sync:`), for alignment.csv.
struct TrialSyncRecord {
  std::string trial;
  std::string mode;               ///< hardware, offset or estimate
  double offset_s = 0.0;          ///< marker time = IMU time + offset_s
  double peak_correlation = 0.0;  ///< estimate only; NaN (written empty) otherwise
};

/// alignment.csv; a per-trial row carries its trial's sync columns (sync, sync_offset_s, sync_peak) when `sync`
/// names the trial, the pooled rows leave them empty.
std::string alignment_csv(const PipelineResult& result, const std::vector<TrialSyncRecord>& sync = {});

/// Marker-free studies: results/consensus.csv, one row per trial, model and axis (pipeline_result.h ConsensusRecord).
extern const char* const kConsensusCsvHeader;
std::string consensus_csv(const PipelineResult& result);

/// angles.csv: one row per trial and sample of result.knee_angles; empty cells where an angle is unknown.
std::string angles_csv(const PipelineResult& result);
/// The same table written to `out` one trial at a time (what `run` does: a large study's table is tens of MB).
void write_angles_csv(std::ostream& out, const PipelineResult& result);

/// run.json: `configuration` (given by the caller), versions, timing per stage, tracking summary, flagged windows, and
/// `knee_angles` (one comparison row per trial) when the knee-angle stage ran.
nlohmann::json run_json(const PipelineResult& result, const nlohmann::json& configuration);

}  // namespace imualign
