#include "imualign/stats/mann_whitney.h"

#include <algorithm>
#include <boost/math/distributions/normal.hpp>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "imualign/core/error.h"
#include "imualign/stats/hodges_lehmann.h"
#include "imualign/stats/ranks.h"
#include "imualign/stats/sample_checks.h"
#include "imualign/stats/wilcoxon_distribution.h"

namespace imualign::stats {
namespace {

constexpr int kExactLimit = 50;  // R: exact when both samples are smaller than this

}  // namespace

void MannWhitneyOptions::validate() const {
  require(confidence_level > 0.0 && confidence_level < 1.0, "Mann-Whitney: confidence_level must be in (0, 1)");
}

MannWhitneyResult mann_whitney(std::span<const double> a, std::span<const double> b,
                               const MannWhitneyOptions& options) {
  options.validate();
  require_sample(a, 2, "Mann-Whitney, sample a");
  require_sample(b, 2, "Mann-Whitney, sample b");
  const int na = static_cast<int>(a.size());
  const int nb = static_cast<int>(b.size());
  const double n_total = na + nb;
  std::vector<double> pooled(a.begin(), a.end());
  pooled.insert(pooled.end(), b.begin(), b.end());
  const Ranking ranking = rank_average(pooled);
  if (ranking.tie_sum == n_total * n_total * n_total - n_total)
    throw InputError("Mann-Whitney: all observations are tied");

  MannWhitneyResult r;
  r.n_a = na;
  r.n_b = nb;
  r.ties = ranking.has_ties;
  double rank_sum_a = 0.0;
  for (int i = 0; i < na; ++i) rank_sum_a += ranking.ranks[i];
  r.u = rank_sum_a - na * (na + 1.0) / 2.0;

  const double mn = static_cast<double>(na) * nb;
  const double centred = r.u - mn / 2.0;
  const double sigma = std::sqrt(mn / 12.0 * ((n_total + 1.0) - ranking.tie_sum / (n_total * (n_total - 1.0))));
  double correction = 0.0;
  if (options.continuity_correction) {
    switch (options.alternative) {
      case Alternative::two_sided:
        correction = centred > 0 ? 0.5 : (centred < 0 ? -0.5 : 0.0);
        break;
      case Alternative::greater:
        correction = 0.5;
        break;
      case Alternative::less:
        correction = -0.5;
        break;
    }
  }
  r.z = (centred - correction) / sigma;
  r.effect_r = std::abs(r.z) / std::sqrt(n_total);

  const bool small = na < kExactLimit && nb < kExactLimit;
  const bool want_exact = options.exact == ExactMode::always || (options.exact == ExactMode::automatic && small);
  r.exact = want_exact && !ranking.has_ties;

  // The n_a n_b differences a_i - b_j stay implicit; the interval limits are their q-th smallest and q-th largest.
  const PairwiseDifferences diffs(a, b);
  r.hodges_lehmann = diffs.median();
  const double alpha = 1.0 - options.confidence_level;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const std::uint64_t count = diffs.size();

  if (r.exact) {
    const WilcoxonRankSumDistribution dist(na, nb);
    switch (options.alternative) {
      case Alternative::two_sided: {
        const double tail = r.u > mn / 2.0 ? dist.upper_tail(r.u) : dist.cdf(r.u);
        r.p_value = std::min(1.0, 2.0 * tail);
        break;
      }
      case Alternative::greater:
        r.p_value = dist.upper_tail(r.u);
        break;
      case Alternative::less:
        r.p_value = dist.cdf(r.u);
        break;
    }
    // Distribution-free interval from order statistics of the differences (as R's exact conf.int).
    const auto q = static_cast<std::uint64_t>(
        std::max(1, dist.quantile(options.alternative == Alternative::two_sided ? alpha / 2.0 : alpha)));
    r.ci_low = options.alternative == Alternative::less ? -kInf : diffs.kth_smallest(q);
    r.ci_high = options.alternative == Alternative::greater ? kInf : diffs.kth_smallest(count - q + 1);
    r.method = "Mann-Whitney U, exact";
  } else {
    const boost::math::normal standard;
    switch (options.alternative) {
      case Alternative::two_sided:
        r.p_value = std::min(1.0, 2.0 * boost::math::cdf(boost::math::complement(standard, std::abs(r.z))));
        break;
      case Alternative::greater:
        r.p_value = boost::math::cdf(boost::math::complement(standard, r.z));
        break;
      case Alternative::less:
        r.p_value = boost::math::cdf(standard, r.z);
        break;
    }
    // Order-statistic interval with the normal approximation of the U quantile (Lehmann 1975, Eq. 2.6).
    const double zq = boost::math::quantile(
        boost::math::complement(standard, options.alternative == Alternative::two_sided ? alpha / 2.0 : alpha));
    // Clamped while still a double, so that the conversion cannot overflow.
    const auto q =
        static_cast<std::uint64_t>(std::clamp(std::floor(mn / 2.0 - zq * sigma), 1.0, static_cast<double>(count)));
    r.ci_low = options.alternative == Alternative::less ? -kInf : diffs.kth_smallest(q);
    r.ci_high = options.alternative == Alternative::greater ? kInf : diffs.kth_smallest(count - q + 1);
    r.method = "Mann-Whitney U, normal approximation, tie-corrected";
    if (options.continuity_correction) r.method += ", continuity correction";
    if (want_exact && ranking.has_ties) r.method += " (exact not possible with ties)";
  }
  if (options.alternative != Alternative::two_sided) r.method += ", one-sided (" + to_string(options.alternative) + ")";
  return r;
}

}  // namespace imualign::stats
