#pragma once
// Writes the results of the analysis plan: stats.csv (one tidy row per test), descriptives.csv, and stats.json
// (the same rows, the descriptives, the input summary and the plan used). Files appear whole or not at all.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "imualign/stats/analysis_plan.h"

namespace imualign {

/// Header of stats.csv, exactly.
inline constexpr const char* kStatsCsvHeader =
    "test,model,axis,component,factor,group_a,group_b,n_a,n_b,statistic,df,p,p_adjusted,effect,method,significant";
/// Header of descriptives.csv, exactly.
inline constexpr const char* kDescriptivesCsvHeader =
    "model,axis,component,factor,level,n,mean,sd,median,q1,q3,min,max";

/// stats.csv text. Empty cells for NaN; df of F tests as "df1;df2"; fields with commas are double-quoted.
std::string stats_to_csv(const stats::AnalysisResults& results);
/// descriptives.csv text.
std::string descriptives_to_csv(const stats::AnalysisResults& results);
/// stats.json content: {input, alpha, plan, tests: [...], descriptives: [...]}; NaN as null.
nlohmann::json stats_to_json(const stats::AnalysisResults& results, const stats::AnalysisPlan& plan,
                             const std::string& input_name);

/// Writes folder/stats.csv, folder/stats.json and folder/descriptives.csv as one atomic batch
/// (temporary names, renamed after all three were written). Throws RuntimeFailure on an I/O error.
void write_stats(const std::filesystem::path& folder, const stats::AnalysisResults& results,
                 const stats::AnalysisPlan& plan, const std::string& input_name);

}  // namespace imualign
