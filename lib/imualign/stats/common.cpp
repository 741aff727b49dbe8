#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "imualign/core/error.h"
#include "imualign/stats/alternative.h"
#include "imualign/stats/ranks.h"
#include "imualign/stats/sample_checks.h"

namespace imualign::stats {

void require_sample(std::span<const double> sample, std::size_t min_size, const std::string& what) {
  if (sample.empty()) throw InputError(fmt::format("{}: empty sample", what));
  if (sample.size() < min_size)
    throw InputError(fmt::format("{}: {} observation{} (at least {} needed)", what, sample.size(),
                                 sample.size() == 1 ? "" : "s", min_size));
  for (std::size_t i = 0; i < sample.size(); ++i)
    if (!std::isfinite(sample[i]))
      throw InputError(fmt::format("{}: value {} is not finite ({})", what, i + 1, sample[i]));
}

void require_groups(const std::vector<std::vector<double>>& groups, std::size_t min_groups, std::size_t min_size,
                    const std::string& what) {
  if (groups.size() < min_groups)
    throw InputError(fmt::format("{}: {} group{} (at least {} needed)", what, groups.size(),
                                 groups.size() == 1 ? "" : "s", min_groups));
  for (std::size_t g = 0; g < groups.size(); ++g)
    require_sample(groups[g], min_size, fmt::format("{}, group {}", what, g + 1));
}

Ranking rank_average(std::span<const double> values) {
  const std::size_t n = values.size();
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return values[a] < values[b]; });
  Ranking out;
  out.ranks.resize(n);
  for (std::size_t i = 0; i < n;) {
    std::size_t j = i + 1;
    while (j < n && values[order[j]] == values[order[i]]) ++j;
    const double mid = 0.5 * static_cast<double>(i + 1 + j);  // mean of ranks i+1 .. j
    for (std::size_t k = i; k < j; ++k) out.ranks[order[k]] = mid;
    const double t = static_cast<double>(j - i);
    if (j - i > 1) {
      out.tie_sum += t * t * t - t;
      out.has_ties = true;
    }
    i = j;
  }
  return out;
}

std::string to_string(Alternative alternative) {
  switch (alternative) {
    case Alternative::two_sided:
      return "two_sided";
    case Alternative::less:
      return "less";
    case Alternative::greater:
      return "greater";
  }
  return "two_sided";
}

std::optional<Alternative> parse_alternative(const std::string& text) {
  if (text == "two_sided" || text == "two.sided") return Alternative::two_sided;
  if (text == "less") return Alternative::less;
  if (text == "greater") return Alternative::greater;
  return std::nullopt;
}

}  // namespace imualign::stats
