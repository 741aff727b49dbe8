#pragma once
// The `pipeline:` node of study.yaml <-> PipelineOptions. One table of keys drives parsing, the YAML dump
// (config/pipeline-defaults.yaml) and the JSON dump (run.json), so the three cannot drift apart.
//   pipeline:
//     tracking: {max_gap_samples, interpolation: none|linear|cubic, max_fit_rms_mm}
//     alignment: pooled | per_trial
//     alignment_options: {cutoff_hz, order, estimate_bias, max_iterations, tolerance_rad, min_rate_rad_s}
//     remove_bias: true | false
//     hinge: {solver: gauss_newton|nlopt, max_iterations, relative_tolerance, armijo_c1, max_backtracks,
//             cross_guard, multi_starts, min_rate_rad_s, distinct_minimum_deg}
//     two_axes: {block_size, low_pass_gain, min_rate_rad_s, min_remainder_rate_rad_s}
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "imualign/io/yaml/yaml_util.h"
#include "imualign/pipeline/pipeline_options.h"

namespace imualign {

/// Parses `node` (null or a mapping; every key optional, unknown keys are errors) over the defaults and checks
/// the values with each options struct's validate(), reporting at the offending section's line. The low-pass
/// cut-off is checked against sample_rate_hz when given.
PipelineOptions parse_pipeline_options(const YamlDocument& doc, const YAML::Node& node,
                                       std::optional<double> sample_rate_hz = std::nullopt,
                                       std::string_view what = "pipeline");

/// Reads a file whose only top-level key is `pipeline:` (the layout of config/pipeline-defaults.yaml).
PipelineOptions read_pipeline_options_file(const std::filesystem::path& path, const std::string& display_name = {});

/// YAML text `pipeline:` with every option, one per line; with_comments adds each option's meaning, unit and
/// default. Parsing the text gives back exactly `options`.
std::string pipeline_options_to_yaml(const PipelineOptions& options, bool with_comments = true);

/// The same options as a JSON object (sections as nested objects), for run.json.
nlohmann::json pipeline_options_to_json(const PipelineOptions& options);

}  // namespace imualign
