#pragma once
// sweep.yaml (format imualign-sweep/1) -> SweepPlan. Every problem is an InputError naming the file and line:
// unknown keys (with a suggestion), values of the wrong kind, out-of-range values, a key swept twice.
#include <filesystem>
#include <string>

#include "imualign/sweep/sweep_plan.h"

namespace imualign {

/// The format string a sweep file must declare.
inline constexpr const char* kSweepFormat = "imualign-sweep/1";

/// Parses sweep YAML text; `file` names it in messages and is stored in SweepPlan::file.
SweepPlan parse_sweep_yaml(const std::string& text, const std::string& file);

/// Reads and parses a sweep file.
SweepPlan read_sweep_yaml(const std::filesystem::path& path);

}  // namespace imualign
