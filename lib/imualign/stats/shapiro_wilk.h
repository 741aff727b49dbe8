#pragma once
// Shapiro-Wilk test of normality, Royston (1995) algorithm AS R94 (Appl. Statist. 44(4):547-551), the algorithm of
// R's shapiro.test: approximate coefficients a_i from normal scores m_i = Phi^-1((i - 3/8)/(n + 1/4)),
// W = (sum a_i x_(i))^2 / sum (x_i - xbar)^2, p-value exact for n = 3, from Royston's normalising transformation of
// log(1 - W) otherwise (separate fits for 4 <= n <= 11 and n >= 12).
#include <span>
#include <string>

namespace imualign::stats {

struct ShapiroWilkResult {
  double w = 0.0;        ///< W statistic, in (0, 1]
  double p_value = 1.0;  ///< probability of a W this small under normality
  int n = 0;
  std::string method;  ///< which p-value branch was used
};

/// Throws InputError when n < 3 or n > 5000, a value is not finite, or all values are identical.
ShapiroWilkResult shapiro_wilk(std::span<const double> sample);

}  // namespace imualign::stats
