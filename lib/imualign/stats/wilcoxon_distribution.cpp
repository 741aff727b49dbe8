#include "imualign/stats/wilcoxon_distribution.h"

#include <cmath>
#include <limits>
#include <numeric>

#include "imualign/core/error.h"

namespace imualign::stats {

WilcoxonRankSumDistribution::WilcoxonRankSumDistribution(int m, int n) : m_(m), n_(n) {
  require(m >= 1 && n >= 1, "Wilcoxon rank-sum distribution: both sample sizes must be at least 1");
  // counts[i] holds c(.; i, j) for the current j; c(.; i, 0) = c(.; 0, j) = [1].
  std::vector<std::vector<double>> counts(m + 1, std::vector<double>{1.0});
  for (int j = 1; j <= n; ++j) {
    for (int i = 1; i <= m; ++i) {
      std::vector<double> next(static_cast<std::size_t>(i) * j + 1, 0.0);
      const std::vector<double>& fewer_second = counts[i];     // c(.; i, j - 1), size i (j - 1) + 1
      const std::vector<double>& fewer_first = counts[i - 1];  // c(.; i - 1, j), size (i - 1) j + 1
      for (std::size_t u = 0; u < fewer_second.size(); ++u) next[u] += fewer_second[u];
      for (std::size_t u = 0; u < fewer_first.size(); ++u) next[u + j] += fewer_first[u];
      counts[i] = std::move(next);
    }
  }
  probability_ = std::move(counts[m]);
  const double total = std::accumulate(probability_.begin(), probability_.end(), 0.0);
  for (double& p : probability_) p /= total;
}

double WilcoxonRankSumDistribution::cdf(double u) const {
  if (u < 0) return 0.0;
  const double top = static_cast<double>(probability_.size() - 1);
  if (u >= top) return 1.0;
  const auto last = static_cast<std::size_t>(std::floor(u + 1e-7));
  double sum = 0.0;
  for (std::size_t k = 0; k <= last; ++k) sum += probability_[k];
  return std::min(sum, 1.0);
}

double WilcoxonRankSumDistribution::upper_tail(double u) const {
  if (u <= 0) return 1.0;
  const double top = static_cast<double>(probability_.size() - 1);
  if (u > top) return 0.0;
  const auto first = static_cast<std::size_t>(std::ceil(u - 1e-7));
  double sum = 0.0;
  for (std::size_t k = first; k < probability_.size(); ++k) sum += probability_[k];
  return std::min(sum, 1.0);
}

int WilcoxonRankSumDistribution::quantile(double p) const {
  require(p >= 0.0 && p <= 1.0, "Wilcoxon rank-sum quantile: p must be in [0, 1]");
  // As R's qwilcox: a fuzz of 10 machine epsilons absorbs rounding in the running sum; above the median the
  // search runs from the upper end, using the symmetry of U about m n / 2.
  constexpr double kFuzz = 10 * std::numeric_limits<double>::epsilon();
  const int top = static_cast<int>(probability_.size()) - 1;
  double sum = 0.0;
  if (p <= 0.5) {
    for (int q = 0; q <= top; ++q) {
      sum += probability_[q];
      if (sum >= p - kFuzz) return q;
    }
    return top;
  }
  const double upper = 1.0 - p + kFuzz;
  for (int q = 0; q <= top; ++q) {
    sum += probability_[q];
    if (sum > upper) return top - q;
  }
  return 0;
}

}  // namespace imualign::stats
