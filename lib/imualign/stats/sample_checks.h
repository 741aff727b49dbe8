#pragma once
// Preconditions shared by the tests: finite values, minimum group sizes. Violations throw InputError.
#include <span>
#include <string>
#include <vector>

namespace imualign::stats {

/// Throws InputError naming `what` when `sample` has fewer than `min_size` values or holds a NaN/Inf.
void require_sample(std::span<const double> sample, std::size_t min_size, const std::string& what);

/// Throws InputError when there are fewer than `min_groups` groups or any group fails require_sample.
void require_groups(const std::vector<std::vector<double>>& groups, std::size_t min_groups, std::size_t min_size,
                    const std::string& what);

}  // namespace imualign::stats
