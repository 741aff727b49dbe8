#pragma once
// Mann-Whitney U test (Wilcoxon rank-sum), with the semantics of R's wilcox.test(a, b):
//   U = R_a - n_a (n_a + 1) / 2   (R's W: the rank sum of the first sample minus its minimum)
//   exact p from the null distribution of U when there are no ties (and, in `automatic` mode, n_a, n_b < 50);
//   else z = (U - n_a n_b / 2 - c) / sigma, sigma^2 = n_a n_b / 12 [(N + 1) - sum(t^3 - t) / (N (N - 1))],
//   c the continuity correction (sign(U - n_a n_b / 2) / 2 two-sided, 1/2 greater, -1/2 less) when enabled.
// Effect size r = |z| / sqrt(N). Hodges-Lehmann shift: median of all a_i - b_j, with an order-statistic confidence
// interval (PairwiseDifferences in hodges_lehmann.h: the n_a n_b differences are never formed).
#include <span>
#include <string>

#include "imualign/stats/alternative.h"

namespace imualign::stats {

enum class ExactMode { automatic, always, never };

struct MannWhitneyOptions {
  Alternative alternative = Alternative::two_sided;  ///< H1 about sample a relative to b; default two-sided
  ExactMode exact = ExactMode::automatic;  ///< automatic: exact when n_a < 50, n_b < 50 and no ties (R's default)
  bool continuity_correction = true;       ///< R's `correct`, default true; unused by the exact test
  double confidence_level = 0.95;          ///< of the Hodges-Lehmann interval, in (0, 1); default 0.95
  void validate() const;
};

struct MannWhitneyResult {
  double u = 0.0;  ///< U of sample a (R's W)
  double z = 0.0;  ///< normal-approximation z (tie-corrected, continuity-corrected if enabled), also when exact
  double p_value = 1.0;
  int n_a = 0;
  int n_b = 0;
  bool exact = false;  ///< p from the exact distribution
  bool ties = false;
  double effect_r = 0.0;        ///< |z| / sqrt(n_a + n_b)
  double hodges_lehmann = 0.0;  ///< median of a_i - b_j (shift of a relative to b)
  double ci_low = 0.0;          ///< -inf for `less`
  double ci_high = 0.0;         ///< +inf for `greater`
  std::string method;
};

/// Throws InputError when a sample has fewer than 2 values or a non-finite value, or when every value is tied.
MannWhitneyResult mann_whitney(std::span<const double> a, std::span<const double> b,
                               const MannWhitneyOptions& options = {});

}  // namespace imualign::stats
