#include "imualign/stats/spearman.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <boost/math/distributions/normal.hpp>
#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <numeric>

#include "imualign/core/error.h"
#include "imualign/stats/ranks.h"
#include "imualign/stats/sample_checks.h"

namespace imualign::stats {
namespace {

// Up to this n the null distribution of S is enumerated over all n! permutations (9! = 362,880; AS 89 as
// revised in R uses the same limit, beyond which the Edgeworth series is accurate and much faster).
constexpr int kExactEnumerationMaxN = 9;

double pearson(const std::vector<double>& a, const std::vector<double>& b) {
  const double n = static_cast<double>(a.size());
  const double ma = std::accumulate(a.begin(), a.end(), 0.0) / n;
  const double mb = std::accumulate(b.begin(), b.end(), 0.0) / n;
  double sab = 0.0, saa = 0.0, sbb = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  return std::clamp(sab / std::sqrt(saa * sbb), -1.0, 1.0);
}

// Number of permutations p of 1..n with sum (i - p(i))^2 >= s.
long count_s_at_least(int n, double s) {
  std::array<int, kExactEnumerationMaxN> perm{};
  std::iota(perm.begin(), perm.begin() + n, 1);
  long count = 0;
  do {
    int sum = 0;
    for (int i = 0; i < n; ++i)
      sum += (i + 1 - perm[static_cast<std::size_t>(i)]) * (i + 1 - perm[static_cast<std::size_t>(i)]);
    if (static_cast<double>(sum) >= s) ++count;
  } while (std::next_permutation(perm.begin(), perm.begin() + n));
  return count;
}

}  // namespace

double spearman_s_tail(int n, double s, bool lower_tail) {
  require(n >= 2, "Spearman: at least 2 pairs needed");
  if (s <= 0.0) return lower_tail ? 0.0 : 1.0;
  const double nd = static_cast<double>(n);
  const double s_max = nd * (nd * nd - 1.0) / 3.0;  // S of a perfectly reversed ranking
  if (s > s_max) return lower_tail ? 1.0 : 0.0;
  if (n <= kExactEnumerationMaxN) {
    double factorial = 1.0;
    for (int i = 2; i <= n; ++i) factorial *= i;
    const double at_least = static_cast<double>(count_s_at_least(n, s));
    return (lower_tail ? factorial - at_least : at_least) / factorial;
  }
  // Edgeworth series of Best & Roberts (1975): x = (6 (s - 1) / (n^3 - n) - 1) sqrt(n - 1) is the standardised
  // statistic (continuity-corrected by one step of S), corrected by a polynomial in x and 1/n times phi(x).
  constexpr std::array<double, 12> c{0.2274, 0.2531, 0.1745, 0.0758, 0.1033, 0.3932,
                                     0.0879, 0.0151, 0.0072, 0.0831, 0.0131, 4.6e-4};
  const double b = 1.0 / nd;
  const double x = (6.0 * (s - 1.0) * b / (nd * nd - 1.0) - 1.0) * std::sqrt(nd - 1.0);
  const double x2 = x * x;
  const double inner = c[8] - c[9] * b + x2 * b * (c[10] - c[11] * x2);
  const double poly =
      c[0] + b * (c[1] + c[2] * b) + x2 * (-c[3] + b * (c[4] + c[5] * b) - x2 * b * (c[6] + c[7] * b - x2 * inner));
  const double correction = x * b * poly / std::exp(x2 / 2.0);
  const boost::math::normal z;
  const double p =
      lower_tail ? boost::math::cdf(z, x) - correction : boost::math::cdf(boost::math::complement(z, x)) + correction;
  return std::clamp(p, 0.0, 1.0);
}

SpearmanResult spearman(std::span<const double> x, std::span<const double> y, const SpearmanOptions& options) {
  if (x.size() != y.size()) throw InputError(fmt::format("Spearman: x has {} values, y has {}", x.size(), y.size()));
  require_sample(x, 3, "Spearman, x");
  require_sample(y, 3, "Spearman, y");
  const Ranking rx = rank_average(x), ry = rank_average(y);
  const double nd = static_cast<double>(x.size());
  const double all_tied = nd * nd * nd - nd;
  if (rx.tie_sum == all_tied) throw InputError("Spearman: every x value is tied");
  if (ry.tie_sum == all_tied) throw InputError("Spearman: every y value is tied");

  SpearmanResult r;
  r.n = static_cast<int>(x.size());
  r.ties = rx.has_ties || ry.has_ties;
  r.rho = pearson(rx.ranks, ry.ranks);
  r.s = (nd * nd * nd - nd) * (1.0 - r.rho) / 6.0;
  r.exact = options.exact && !r.ties && r.n <= kSpearmanAs89MaxN;

  // One-sided tails: `greater` (positive association) is small S.
  double p_greater = 0.0, p_less = 0.0;
  if (r.exact) {
    // S is an even integer without ties; R passes round(S) + 2 for the lower tail, so P[S < s + 2] = P[S <= s].
    const double s = std::round(r.s);
    p_greater = spearman_s_tail(r.n, s + 2.0, true);
    p_less = spearman_s_tail(r.n, s, false);
  } else {
    const double df = nd - 2.0;
    const boost::math::students_t t_dist(df);
    if (1.0 - r.rho * r.rho <= 0.0) {
      p_greater = r.rho > 0 ? 0.0 : 1.0;
      p_less = r.rho > 0 ? 1.0 : 0.0;
    } else {
      const double t = r.rho / std::sqrt((1.0 - r.rho * r.rho) / df);
      p_greater = boost::math::cdf(boost::math::complement(t_dist, t));
      p_less = boost::math::cdf(t_dist, t);
    }
  }
  switch (options.alternative) {
    case Alternative::greater:
      r.p_value = p_greater;
      break;
    case Alternative::less:
      r.p_value = p_less;
      break;
    case Alternative::two_sided:
      // R: the tail on the side of the observed S, doubled.
      r.p_value = std::min(1.0, 2.0 * (r.s > (nd * nd * nd - nd) / 6.0 ? p_less : p_greater));
      break;
  }
  if (r.exact)
    r.method = r.n <= kExactEnumerationMaxN ? "Spearman rho, exact permutation p (AS 89)"
                                            : "Spearman rho, Edgeworth series p (AS 89)";
  else
    r.method = fmt::format("Spearman rho, t approximation with {} df{}", r.n - 2, r.ties ? " (ties)" : "");
  return r;
}

}  // namespace imualign::stats
