#pragma once
// Spearman's rank correlation test, as R's cor.test(x, y, method = "spearman"):
//   rho = Pearson correlation of the mid-ranks of x and of y;  S = (n^3 - n)(1 - rho) / 6.
// p without ties and n <= 1290 (R's default, exact = TRUE): Best & Roberts (1975), Algorithm AS 89 — the exact
// permutation distribution of S for n <= 9, an Edgeworth series for larger n. With ties or n > 1290:
//   t = rho / sqrt((1 - rho^2) / (n - 2)) with n - 2 df (R's exact = FALSE, continuity = FALSE).
// Two-sided p = min(1, 2 min(P[S >= s], P[S <= s])); `greater` is a positive association.
#include <span>
#include <string>

#include "imualign/stats/alternative.h"

namespace imualign::stats {

struct SpearmanOptions {
  Alternative alternative = Alternative::two_sided;  ///< greater: positive association; default two-sided
  bool exact = true;  ///< AS 89 when there are no ties and n <= 1290 (R's default); false: t approximation
};

struct SpearmanResult {
  double rho = 0.0;      ///< Spearman's rho in [-1, 1]
  double s = 0.0;        ///< S = (n^3 - n)(1 - rho) / 6, R's statistic
  double p_value = 1.0;  ///< per options.alternative
  int n = 0;             ///< pairs
  bool exact = false;    ///< p from AS 89 (exact enumeration or Edgeworth series), else the t approximation
  bool ties = false;     ///< x or y has tied values
  std::string method;
};

/// Largest n for which the AS 89 p-value is used (R: n(n^2 - 1) must not overflow its integer arithmetic).
inline constexpr int kSpearmanAs89MaxN = 1290;

/// Throws InputError when x and y differ in length, have fewer than 3 pairs, hold a non-finite value, or when
/// either is constant (rho undefined).
SpearmanResult spearman(std::span<const double> x, std::span<const double> y, const SpearmanOptions& options = {});

/// AS 89 tail probability of S for n pairs without ties: P[S >= s] (upper) or P[S < s] (lower), n >= 2.
double spearman_s_tail(int n, double s, bool lower_tail);

}  // namespace imualign::stats
