#pragma once
// Exact null distribution of the Mann-Whitney U (Wilcoxon rank-sum W minus its minimum) for sample sizes m, n
// without ties, by the counting recurrence c(u; m, n) = c(u - n; m - 1, n) + c(u; m, n - 1) (Mann & Whitney 1947),
// the distribution of R's pwilcox/qwilcox.
#include <vector>

namespace imualign::stats {

class WilcoxonRankSumDistribution {
 public:
  /// Throws InputError unless m >= 1 and n >= 1; counts grow as C(m + n, m), kept in double (m, n < ~500).
  WilcoxonRankSumDistribution(int m, int n);

  int m() const { return m_; }
  int n() const { return n_; }
  double cdf(double u) const;         ///< P(U <= u)
  double upper_tail(double u) const;  ///< P(U >= u), summed directly (no cancellation for small p)
  /// Smallest integer q with P(U <= q) >= p (R's qwilcox).
  int quantile(double p) const;

 private:
  int m_;
  int n_;
  std::vector<double> probability_;  ///< P(U = u), u = 0 .. m n
};

}  // namespace imualign::stats
