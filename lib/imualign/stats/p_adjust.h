#pragma once
// Multiplicity adjustment of a family of p-values, as R's p.adjust.
#include <optional>
#include <string>
#include <vector>

namespace imualign::stats {

enum class PAdjust { none, bonferroni, holm };

std::string to_string(PAdjust method);  ///< "none", "bonferroni", "holm"
std::optional<PAdjust> parse_p_adjust(const std::string& text);

/// Bonferroni: min(1, m p_i). Holm (1979): step-down, p_(i) (m - i + 1) made monotone, capped at 1.
/// Throws InputError when a p-value is outside [0, 1] or NaN.
std::vector<double> p_adjust(const std::vector<double>& p, PAdjust method);

}  // namespace imualign::stats
