#pragma once
// Dunn's (1964) all-pairs post hoc test after Kruskal-Wallis, tie-corrected:
//   z_ij = (Rbar_i - Rbar_j) / sqrt([N (N + 1) / 12 - sum(t^3 - t) / (12 (N - 1))] (1/n_i + 1/n_j)),
//   two-sided p = 2 P(Z >= |z_ij|), adjusted over the k (k - 1) / 2 pairs by Holm and by Bonferroni.
// Ranks are those of the pooled sample of all k groups.
#include <vector>

namespace imualign::stats {

struct DunnComparison {
  int group_a = 0;  ///< index into the input groups, group_a < group_b
  int group_b = 0;
  int n_a = 0;
  int n_b = 0;
  double mean_rank_difference = 0.0;  ///< Rbar_a - Rbar_b
  double z = 0.0;
  double p_value = 1.0;  ///< unadjusted, two-sided
  double p_holm = 1.0;
  double p_bonferroni = 1.0;
};

struct DunnResult {
  std::vector<DunnComparison> comparisons;  ///< pairs (0,1), (0,2), ..., (k-2,k-1)
  double tie_sum = 0.0;                     ///< sum(t^3 - t) of the pooled sample
};

/// Same preconditions as kruskal_wallis.
DunnResult dunn_test(const std::vector<std::vector<double>>& groups);

}  // namespace imualign::stats
