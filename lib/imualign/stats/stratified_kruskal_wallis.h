#pragma once
// Kruskal-Wallis within strata, combined: the groups (levels of one factor) are ranked within each stratum (one
// combination of the other factors' levels), and the strata's tie-corrected H are summed,
//   H = sum_s H_s,  df = sum_s (k_s - 1),  p = P(chi2_df >= H),
// which under the null of no effect in any stratum is chi-squared (independent strata, each H_s asymptotically
// chi2_{k_s - 1}). Effect size epsilon^2 = H / (N - S_used), the strata's N - 1 summed. A stratum that cannot be
// tested (fewer than 2 groups, a group with fewer than 2 values, every value tied) is left out and counted.
#include <string>
#include <vector>

namespace imualign::stats {

struct StratifiedKruskalWallisResult {
  double h = 0.0;  ///< sum of the strata's H
  int df = 0;      ///< sum of the strata's k - 1
  double p_value = 1.0;
  int n = 0;                     ///< observations in the strata used
  int strata_used = 0;           ///< strata that entered the sum
  int strata_skipped = 0;        ///< strata left out (see above)
  double epsilon_squared = 0.0;  ///< H / sum_s (N_s - 1)
  std::string method;
};

/// strata[s][g] = values of group g in stratum s. Throws InputError when no stratum can be tested or a value is
/// not finite.
StratifiedKruskalWallisResult stratified_kruskal_wallis(const std::vector<std::vector<std::vector<double>>>& strata);

}  // namespace imualign::stats
