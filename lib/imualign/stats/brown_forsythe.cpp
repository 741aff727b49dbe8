#include "imualign/stats/brown_forsythe.h"

#include <algorithm>
#include <boost/math/distributions/fisher_f.hpp>
#include <cmath>

#include "imualign/core/error.h"
#include "imualign/stats/descriptives.h"
#include "imualign/stats/sample_checks.h"

namespace imualign::stats {
namespace {

struct GroupMoments {
  double n = 0.0;
  double mean = 0.0;
  double variance = 0.0;  ///< n - 1 denominator
};

GroupMoments moments(const std::vector<double>& g) {
  GroupMoments m;
  m.n = static_cast<double>(g.size());
  for (double x : g) m.mean += x;
  m.mean /= m.n;
  for (double x : g) m.variance += (x - m.mean) * (x - m.mean);
  m.variance /= (m.n - 1.0);
  return m;
}

double f_upper_tail(double f, double df1, double df2) {
  return boost::math::cdf(boost::math::complement(boost::math::fisher_f(df1, df2), std::max(f, 0.0)));
}

// Moments of every group, the total count and the grand mean.
struct PooledMoments {
  std::vector<GroupMoments> groups;
  double n = 0.0;
  double grand_mean = 0.0;
};

PooledMoments pooled_moments(const std::vector<std::vector<double>>& groups) {
  PooledMoments p;
  for (const auto& g : groups) {
    p.groups.push_back(moments(g));
    p.n += p.groups.back().n;
    p.grand_mean += p.groups.back().mean * p.groups.back().n;
  }
  p.grand_mean /= p.n;
  return p;
}

// Classical one-way ANOVA F (equal variances assumed).
FTestResult anova_f(const std::vector<std::vector<double>>& groups, const std::string& what) {
  const PooledMoments pooled = pooled_moments(groups);
  const std::vector<GroupMoments>& m = pooled.groups;
  const double n = pooled.n, grand = pooled.grand_mean;
  double between = 0.0, within = 0.0;
  for (const auto& gm : m) {
    between += gm.n * (gm.mean - grand) * (gm.mean - grand);
    within += (gm.n - 1.0) * gm.variance;
  }
  if (within == 0.0) throw InputError(what + ": no variation within any group");
  FTestResult r;
  r.n = static_cast<int>(n);
  r.df1 = static_cast<double>(groups.size()) - 1.0;
  r.df2 = n - static_cast<double>(groups.size());
  r.f = (between / r.df1) / (within / r.df2);
  r.p_value = f_upper_tail(r.f, r.df1, r.df2);
  return r;
}

}  // namespace

FTestResult brown_forsythe_means(const std::vector<std::vector<double>>& groups) {
  const std::string what = "Brown-Forsythe test of equal means";
  require_groups(groups, 2, 2, what);
  const PooledMoments pooled = pooled_moments(groups);
  const std::vector<GroupMoments>& m = pooled.groups;
  const double n = pooled.n, grand = pooled.grand_mean;
  double numerator = 0.0, denominator = 0.0;
  for (const auto& gm : m) {
    numerator += gm.n * (gm.mean - grand) * (gm.mean - grand);
    denominator += (1.0 - gm.n / n) * gm.variance;
  }
  if (denominator == 0.0) throw InputError(what + ": no variation within any group");
  double inverse_df2 = 0.0;
  for (const auto& gm : m) {
    const double c = (1.0 - gm.n / n) * gm.variance / denominator;
    inverse_df2 += c * c / (gm.n - 1.0);
  }
  FTestResult r;
  r.n = static_cast<int>(n);
  r.f = numerator / denominator;
  r.df1 = static_cast<double>(groups.size()) - 1.0;
  r.df2 = 1.0 / inverse_df2;
  r.p_value = f_upper_tail(r.f, r.df1, r.df2);
  r.method = "Brown-Forsythe F* test of equal means (Satterthwaite df2)";
  return r;
}

FTestResult brown_forsythe_variances(const std::vector<std::vector<double>>& groups) {
  const std::string what = "Brown-Forsythe test of equal variances";
  require_groups(groups, 2, 2, what);
  std::vector<std::vector<double>> deviations;
  for (const auto& g : groups) {
    std::vector<double> sorted = g;
    std::sort(sorted.begin(), sorted.end());
    const double median = quantile_sorted(sorted, 0.5);
    std::vector<double> z;
    for (double x : g) z.push_back(std::abs(x - median));
    deviations.push_back(std::move(z));
  }
  FTestResult r = anova_f(deviations, what);
  r.method = "Brown-Forsythe (median-centred Levene) test of equal variances";
  return r;
}

}  // namespace imualign::stats
