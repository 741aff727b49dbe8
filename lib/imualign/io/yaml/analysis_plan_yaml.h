#pragma once
// The `analysis:` node (config/analysis.yaml, or a study's override) <-> stats::AnalysisPlan.
//   analysis:
//     alpha, components: [...], shapiro_wilk: bool
//     mann_whitney: {alternative: two_sided|less|greater, exact: auto|always|never, continuity_correction,
//                    confidence_level, adjust: none|holm|bonferroni,
//                    comparisons: [{name, a: {model, axis, component}, b: {...}}]}   model may be `each`
//     kruskal_wallis: {factors: [plane, excitation, rom_deg], models: [] (empty = all),
//                      post_hoc: {only_if_significant, dunn, brown_forsythe_means, brown_forsythe_variances}}
// Every key is optional (missing keys keep the paper's plan); unknown keys are errors at their line.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "imualign/io/yaml/yaml_util.h"
#include "imualign/stats/analysis_plan.h"

namespace imualign {

/// Parses `node` (null or a mapping) over stats::paper_analysis_plan() and validates it.
stats::AnalysisPlan parse_analysis_plan(const YamlDocument& doc, const YAML::Node& node,
                                        std::string_view what = "analysis");

/// Reads a file whose only top-level key is `analysis:`.
stats::AnalysisPlan read_analysis_plan_file(const std::filesystem::path& path, const std::string& display_name = {});

/// How the built-in plan is named in messages.
inline constexpr const char* kBuiltinAnalysisPlan = "built-in config/analysis.yaml";
/// config/analysis.yaml as compiled into the binary at build time.
std::string_view embedded_analysis_yaml();
/// The paper's plan as config/analysis.yaml spells it, from the copy compiled into the binary (a test holds it
/// equal to stats::paper_analysis_plan()).
stats::AnalysisPlan builtin_analysis_plan();

/// The plan as JSON (recorded in stats.json).
nlohmann::json analysis_plan_to_json(const stats::AnalysisPlan& plan);

}  // namespace imualign
