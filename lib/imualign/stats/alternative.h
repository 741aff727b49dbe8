#pragma once
// Direction of a two-sample alternative hypothesis, with R's spelling.
#include <optional>
#include <string>

namespace imualign::stats {

/// two_sided: locations differ; less: the first sample is stochastically smaller; greater: larger.
enum class Alternative { two_sided, less, greater };

std::string to_string(Alternative alternative);  ///< "two_sided", "less", "greater"
std::optional<Alternative> parse_alternative(const std::string& text);

}  // namespace imualign::stats
