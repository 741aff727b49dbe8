#pragma once
// Text of the pipeline's result tables: results/windows.csv, results/alignment.csv, results/run.json.
#include <string>

#include <nlohmann/json.hpp>

#include "imualign/pipeline/pipeline_result.h"

namespace imualign {

/// The windows.csv column order (issue 3); more columns follow these.
extern const char* const kWindowsCsvHeader;
extern const char* const kAlignmentCsvHeader;

std::string windows_csv(const PipelineResult& result);
/// One windows.csv data row (kWindowsCsvHeader columns), without the line end: reused by sweep.csv.
std::string windows_csv_row(const WindowRecord& record);
std::string alignment_csv(const PipelineResult& result);

/// run.json: `configuration` (given by the caller), versions, timing per stage, tracking summary, flagged windows.
nlohmann::json run_json(const PipelineResult& result, const nlohmann::json& configuration);

}  // namespace imualign
