#pragma once
// Kruskal-Wallis rank test of k independent samples, as R's kruskal.test:
//   H = [12 / (N (N + 1)) sum R_i^2 / n_i - 3 (N + 1)] / [1 - sum(t^3 - t) / (N^3 - N)],  df = k - 1,
//   p = P(chi2_{k-1} >= H); effect size epsilon^2 = H / (N - 1) (Tomczak & Tomczak 2014).
#include <string>
#include <vector>

namespace imualign::stats {

struct KruskalWallisResult {
  double h = 0.0;        ///< tie-corrected H
  int df = 0;            ///< k - 1
  double p_value = 1.0;  ///< chi-squared approximation
  int n = 0;             ///< N, all groups
  double epsilon_squared = 0.0;
  std::vector<double> mean_ranks;  ///< per group, in input order
  std::string method;
};

/// Throws InputError with fewer than 2 groups, a group with fewer than 2 values, a non-finite value, or all tied.
KruskalWallisResult kruskal_wallis(const std::vector<std::vector<double>>& groups);

}  // namespace imualign::stats
