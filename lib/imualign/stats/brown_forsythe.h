#pragma once
// The two tests called "Brown-Forsythe". Weygers et al. (2021) name a "Brown-Forsythe post hoc test" run in SPSS;
// SPSS's ONEWAY offers the first as a robust test of equal means, and the second is SPSS's and R's (car::leveneTest
// default) median-centred Levene test. docs/statistics.md says which one the report reads.
#include <string>
#include <vector>

namespace imualign::stats {

struct FTestResult {
  double f = 0.0;
  double df1 = 0.0;
  double df2 = 0.0;
  double p_value = 1.0;  ///< P(F_{df1, df2} >= f)
  int n = 0;
  std::string method;
};

/// Brown & Forsythe (1974, Technometrics 16:129) test of equal MEANS without assuming equal variances:
///   F* = sum n_i (xbar_i - xbar)^2 / sum (1 - n_i/N) s_i^2,  df1 = k - 1,
///   df2 = 1 / sum c_i^2 / (n_i - 1),  c_i = (1 - n_i/N) s_i^2 / sum_j (1 - n_j/N) s_j^2  (Satterthwaite).
/// Throws InputError with < 2 groups, a group with < 2 values, a non-finite value, or zero variance in every group.
FTestResult brown_forsythe_means(const std::vector<std::vector<double>>& groups);

/// Brown & Forsythe (1974, JASA 69:364) test of equal VARIANCES: one-way ANOVA F on z_ij = |x_ij - median_i|,
/// df1 = k - 1, df2 = N - k. Same preconditions; throws when every z_ij is equal.
FTestResult brown_forsythe_variances(const std::vector<std::vector<double>>& groups);

}  // namespace imualign::stats
