// Kruskal-Wallis and Dunn's test: both rank the pooled groups once.
#include <boost/math/distributions/chi_squared.hpp>
#include <boost/math/distributions/normal.hpp>
#include <cmath>

#include "imualign/core/error.h"
#include "imualign/stats/dunn.h"
#include "imualign/stats/kruskal_wallis.h"
#include "imualign/stats/p_adjust.h"
#include "imualign/stats/ranks.h"
#include "imualign/stats/sample_checks.h"

namespace imualign::stats {
namespace {

struct PooledRanks {
  Ranking ranking;
  std::vector<double> mean_ranks;
  std::vector<int> sizes;
  double n = 0.0;
};

PooledRanks pooled_ranks(const std::vector<std::vector<double>>& groups, const std::string& what) {
  require_groups(groups, 2, 2, what);
  std::vector<double> pooled;
  for (const auto& g : groups) pooled.insert(pooled.end(), g.begin(), g.end());
  PooledRanks out;
  out.n = static_cast<double>(pooled.size());
  out.ranking = rank_average(pooled);
  if (out.ranking.tie_sum == out.n * out.n * out.n - out.n) throw InputError(what + ": all observations are tied");
  std::size_t offset = 0;
  for (const auto& g : groups) {
    double sum = 0.0;
    for (std::size_t i = 0; i < g.size(); ++i) sum += out.ranking.ranks[offset + i];
    out.mean_ranks.push_back(sum / static_cast<double>(g.size()));
    out.sizes.push_back(static_cast<int>(g.size()));
    offset += g.size();
  }
  return out;
}

}  // namespace

KruskalWallisResult kruskal_wallis(const std::vector<std::vector<double>>& groups) {
  const PooledRanks pr = pooled_ranks(groups, "Kruskal-Wallis");
  const double n = pr.n;
  double sum = 0.0;
  for (std::size_t g = 0; g < groups.size(); ++g) sum += pr.mean_ranks[g] * pr.mean_ranks[g] * pr.sizes[g];
  KruskalWallisResult r;
  r.n = static_cast<int>(n);
  r.df = static_cast<int>(groups.size()) - 1;
  r.h = (12.0 * sum / (n * (n + 1.0)) - 3.0 * (n + 1.0)) / (1.0 - pr.ranking.tie_sum / (n * n * n - n));
  r.p_value = boost::math::cdf(boost::math::complement(boost::math::chi_squared(r.df), std::max(r.h, 0.0)));
  r.epsilon_squared = r.h / (n - 1.0);
  r.mean_ranks = pr.mean_ranks;
  r.method = pr.ranking.has_ties ? "Kruskal-Wallis H, tie-corrected, chi-squared p" : "Kruskal-Wallis H, chi-squared p";
  return r;
}

DunnResult dunn_test(const std::vector<std::vector<double>>& groups) {
  const PooledRanks pr = pooled_ranks(groups, "Dunn");
  const double n = pr.n;
  const double variance = n * (n + 1.0) / 12.0 - pr.ranking.tie_sum / (12.0 * (n - 1.0));
  const boost::math::normal standard;
  DunnResult r;
  r.tie_sum = pr.ranking.tie_sum;
  std::vector<double> p;
  const int k = static_cast<int>(groups.size());
  for (int i = 0; i < k - 1; ++i) {
    for (int j = i + 1; j < k; ++j) {
      DunnComparison c;
      c.group_a = i;
      c.group_b = j;
      c.n_a = pr.sizes[i];
      c.n_b = pr.sizes[j];
      c.mean_rank_difference = pr.mean_ranks[i] - pr.mean_ranks[j];
      c.z = c.mean_rank_difference / std::sqrt(variance * (1.0 / c.n_a + 1.0 / c.n_b));
      c.p_value = std::min(1.0, 2.0 * boost::math::cdf(boost::math::complement(standard, std::abs(c.z))));
      p.push_back(c.p_value);
      r.comparisons.push_back(c);
    }
  }
  const std::vector<double> holm = p_adjust(p, PAdjust::holm);
  const std::vector<double> bonferroni = p_adjust(p, PAdjust::bonferroni);
  for (std::size_t i = 0; i < r.comparisons.size(); ++i) {
    r.comparisons[i].p_holm = holm[i];
    r.comparisons[i].p_bonferroni = bonferroni[i];
  }
  return r;
}

}  // namespace imualign::stats
