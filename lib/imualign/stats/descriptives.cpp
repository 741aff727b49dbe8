#include "imualign/stats/descriptives.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "imualign/stats/sample_checks.h"

namespace imualign::stats {

double quantile_sorted(std::span<const double> sorted, double p) {
  const double h = (static_cast<double>(sorted.size()) - 1.0) * p;
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  const double fraction = h - static_cast<double>(lo);
  if (fraction == 0.0 || sorted[hi] == sorted[lo]) return sorted[lo];
  return (1.0 - fraction) * sorted[lo] + fraction * sorted[hi];  // R's form, to the last bit
}

Descriptives describe(std::span<const double> sample) {
  require_sample(sample, 1, "descriptives");
  std::vector<double> x(sample.begin(), sample.end());
  std::sort(x.begin(), x.end());
  Descriptives d;
  d.n = static_cast<int>(x.size());
  for (double v : x) d.mean += v;
  d.mean /= d.n;
  if (d.n > 1) {
    double ss = 0.0;
    for (double v : x) ss += (v - d.mean) * (v - d.mean);
    d.sd = std::sqrt(ss / (d.n - 1));
  } else {
    d.sd = std::numeric_limits<double>::quiet_NaN();
  }
  d.median = quantile_sorted(x, 0.5);
  d.q1 = quantile_sorted(x, 0.25);
  d.q3 = quantile_sorted(x, 0.75);
  d.min = x.front();
  d.max = x.back();
  return d;
}

}  // namespace imualign::stats
