#pragma once
// One tidy row of results/stats.csv: one test (or one pair of a post hoc test) on one selection of the table.
#include <string>

namespace imualign::stats {

/// Columns of stats.csv in order. Fields that do not apply are empty strings / NaN (written as empty cells).
struct StatRow {
  std::string test;       ///< shapiro_wilk | mann_whitney | kruskal_wallis | dunn_holm | dunn_bonferroni |
                          ///< brown_forsythe_means | brown_forsythe_variances
  std::string model;      ///< shared by the compared groups, else empty
  std::string axis;       ///< shared by the compared groups, else empty
  std::string component;  ///< total | transverse | frontal | sagittal, when shared
  std::string factor;     ///< what differs between the groups: model | axis | component | plane | excitation | rom_deg
  std::string group_a;    ///< level of `factor` for the first group (empty for omnibus tests)
  std::string group_b;
  int n_a = 0;             ///< omnibus tests: N of all groups
  int n_b = 0;             ///< 0 when there is no second group
  double statistic = 0.0;  ///< W (Shapiro-Wilk), U, H, z (Dunn), F
  double df = 0.0;         ///< NaN when none
  double df2 = 0.0;        ///< second df of F tests, else NaN (CSV: "df1;df2" in the df column)
  double p = 0.0;
  double p_adjusted = 0.0;   ///< NaN when not adjusted
  double effect = 0.0;       ///< r = |z|/sqrt(N) (Mann-Whitney, Dunn), epsilon^2 (Kruskal-Wallis), else NaN
  std::string method;        ///< algorithm, branch, and any reason the test was not computed
  bool significant = false;  ///< (p_adjusted if present else p) < alpha
  bool computed = true;      ///< false when the data did not allow the test (statistic and p are NaN)
};

}  // namespace imualign::stats
