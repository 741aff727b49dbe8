#pragma once
// Descriptive statistics of one sample. Quantiles are R's default (type 7): linear interpolation between order
// statistics at h = (n - 1) p.
#include <span>

namespace imualign::stats {

struct Descriptives {
  int n = 0;
  double mean = 0.0;
  double sd = 0.0;  ///< sample standard deviation (n - 1); NaN when n = 1
  double median = 0.0;
  double q1 = 0.0;  ///< 25th percentile
  double q3 = 0.0;  ///< 75th percentile
  double iqr() const { return q3 - q1; }
  double min = 0.0;
  double max = 0.0;
};

/// Throws InputError for an empty sample or a non-finite value.
Descriptives describe(std::span<const double> sample);

/// Type-7 quantile of an ascending-sorted, non-empty sample, p in [0, 1].
double quantile_sorted(std::span<const double> sorted, double p);

}  // namespace imualign::stats
