#pragma once
// Mid-ranks of pooled samples, as R's rank(ties.method = "average"), and the tie term sum(t^3 - t).
#include <span>
#include <vector>

namespace imualign::stats {

struct Ranking {
  std::vector<double> ranks;  ///< 1-based mid-ranks, in input order
  double tie_sum = 0.0;       ///< sum over tie groups of t^3 - t (0 without ties)
  bool has_ties = false;
};

/// Mid-ranks of `values` (ties share the mean of the ranks they span).
Ranking rank_average(std::span<const double> values);

}  // namespace imualign::stats
