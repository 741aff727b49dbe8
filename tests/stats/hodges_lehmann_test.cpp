#include "imualign/stats/hodges_lehmann.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <boost/math/distributions/normal.hpp>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "imualign/core/error.h"
#include "imualign/stats/mann_whitney.h"
#include "imualign/stats/ranks.h"
#include "imualign/stats/wilcoxon_distribution.h"
#include "stats/fixtures.h"
#include "support/matchers.h"

namespace imualign::stats {
namespace {

using imualign::testing::SeededRng;
using Values = std::vector<double>;

constexpr double kInf = std::numeric_limits<double>::infinity();

// Bitwise equality: the selection must return the very element sorting gives, not a value near it.
::testing::AssertionResult same_bits(double actual, double expected) {
  if (std::bit_cast<std::uint64_t>(actual) == std::bit_cast<std::uint64_t>(expected))
    return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << std::hexfloat << "actual " << actual << ", expected " << expected;
}

// The one deliberate difference from sorting all pairs: data holding -0 (two_ties does) give zero differences of
// both signs, which sort as equals in an arrangement of the sort's choosing; the selection always gives +0.
double positive_zero(double x) {
  return x == 0.0 ? 0.0 : x;
}

// The brute force: all n_a n_b differences, sorted (every order statistic at once, as nth_element for each k).
std::vector<double> sorted_differences(const std::vector<double>& a, const std::vector<double>& b) {
  std::vector<double> d;
  d.reserve(a.size() * b.size());
  for (double x : a)
    for (double y : b) d.push_back(x - y);
  std::sort(d.begin(), d.end());
  return d;
}

double median_sorted(const std::vector<double>& v) {
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Every order statistic, the median and both counts against the brute force, bitwise.
void expect_matches_brute_force(const std::vector<double>& a, const std::vector<double>& b) {
  const std::vector<double> sorted = sorted_differences(a, b);
  const PairwiseDifferences diffs(a, b);
  ASSERT_EQ(diffs.size(), sorted.size());
  for (std::uint64_t k = 1; k <= sorted.size(); ++k) {
    const double v = diffs.kth_smallest(k);
    ASSERT_TRUE(same_bits(v, sorted[k - 1])) << "k = " << k << " of " << sorted.size();
  }
  EXPECT_TRUE(same_bits(diffs.median(), median_sorted(sorted)));
  EXPECT_TRUE(same_bits(hodges_lehmann_shift(a, b), median_sorted(sorted)));
  auto expect_counts = [&](double t) {
    const auto at_most = std::upper_bound(sorted.begin(), sorted.end(), t) - sorted.begin();
    const auto less = std::lower_bound(sorted.begin(), sorted.end(), t) - sorted.begin();
    EXPECT_EQ(diffs.count_at_most(t), static_cast<std::uint64_t>(at_most)) << "t = " << t;
    EXPECT_EQ(diffs.count_less(t), static_cast<std::uint64_t>(less)) << "t = " << t;
  };
  expect_counts(-kInf);
  expect_counts(kInf);
  for (std::size_t i = 0; i < sorted.size(); ++i) {
    expect_counts(sorted[i]);
    const double between = i + 1 < sorted.size() ? 0.5 * (sorted[i] + sorted[i + 1]) : kInf;
    if (!std::isnan(between)) expect_counts(between);  // -inf + inf; a NaN threshold orders nothing
  }
}

enum class SampleKind { normal, integer_ties, decimal_grid, negative, huge };

std::vector<double> draw(SeededRng& rng, SampleKind kind, int n) {
  std::vector<double> v(static_cast<std::size_t>(n));
  for (double& x : v) {
    switch (kind) {
      case SampleKind::normal:
        x = 3.0 + rng.normal(2.5);
        break;
      case SampleKind::integer_ties:  // five values: most differences are tied
        x = static_cast<double>(static_cast<int>(std::floor(rng.uniform(-2.0, 3.0))));
        break;
      case SampleKind::decimal_grid:  // 0.1 k - 0.1 j: differences that are equal in exact arithmetic but not in fl
        x = static_cast<int>(std::floor(rng.uniform(-30.0, 30.0))) * 0.1;
        break;
      case SampleKind::negative:
        x = -std::exp(rng.normal(1.0));
        break;
      case SampleKind::huge:  // differences of +-1e308 overflow to +-inf, which must still be ordered
        x = (rng.uniform(0.0, 1.0) < 0.5 ? -1.0 : 1.0) * rng.uniform(0.5, 1.0) * 1.7e308;
        break;
    }
  }
  return v;
}

TEST(PairwiseDifferences, EveryRankMatchesSortingAllPairsOnRandomSamples) {
  const SampleKind kinds[] = {SampleKind::normal, SampleKind::integer_ties, SampleKind::decimal_grid,
                              SampleKind::negative, SampleKind::huge};
  for (std::uint64_t seed = 1; seed <= 60; ++seed) {
    SeededRng rng(seed);
    for (SampleKind kind_a : kinds) {
      const SampleKind kind_b = kind_a == SampleKind::normal ? SampleKind::negative : kind_a;
      const int na = 1 + static_cast<int>(rng.uniform(0.0, 30.0));
      const int nb = 1 + static_cast<int>(rng.uniform(0.0, 30.0));
      SCOPED_TRACE("kind " + std::to_string(static_cast<int>(kind_a)) + ", " + std::to_string(na) + " x " +
                   std::to_string(nb));
      expect_matches_brute_force(draw(rng, kind_a, na), draw(rng, kind_b, nb));
      if (::testing::Test::HasFatalFailure()) return;
    }
  }
}

TEST(PairwiseDifferences, TinySamples) {
  expect_matches_brute_force({2.5}, {-1.0});
  expect_matches_brute_force({2.5}, {4.0, -1.0, 2.5, 2.5, 7.0});
  expect_matches_brute_force({4.0, -1.0, 2.5, 2.5, 7.0}, {2.5});
  const PairwiseDifferences one(Values{2.5}, Values{-1.0});
  EXPECT_EQ(one.size(), 1u);
  EXPECT_TRUE(same_bits(one.median(), 3.5));
}

// Equal samples: a symmetric set of differences, median exactly +0 (not the -0 a bisection on bits would reach).
TEST(PairwiseDifferences, EqualSamplesHaveZeroShift) {
  SeededRng rng(7);
  const std::vector<double> a = draw(rng, SampleKind::normal, 25);
  expect_matches_brute_force(a, a);
  EXPECT_TRUE(same_bits(hodges_lehmann_shift(a, a), 0.0));
  const std::vector<double> tied(6, 3.0);
  expect_matches_brute_force(tied, {3.0, 3.0, 3.0});
  EXPECT_TRUE(same_bits(hodges_lehmann_shift(tied, Values{3.0, 3.0, 3.0}), 0.0));
}

TEST(PairwiseDifferences, ZeroDifferencesArePositiveZeroAlsoFromNegativeZeroData) {
  const Values a{-0.0, -0.0, 1.0}, b{0.0, -0.0, 0.0, 2.0};
  const std::vector<double> sorted = sorted_differences(a, b);
  const PairwiseDifferences diffs(a, b);
  for (std::uint64_t k = 1; k <= sorted.size(); ++k)
    EXPECT_TRUE(same_bits(diffs.kth_smallest(k), positive_zero(sorted[k - 1]))) << "k = " << k;
  EXPECT_TRUE(same_bits(diffs.median(), 0.0));
}

TEST(PairwiseDifferences, RejectsBadRanksAndNaN) {
  const PairwiseDifferences d(Values{1.0, 2.0}, Values{0.5, 0.25, 3.0});
  EXPECT_THROW(d.kth_smallest(0), InputError);
  EXPECT_THROW(d.kth_smallest(7), InputError);
  EXPECT_NO_THROW(d.kth_smallest(6));
  const PairwiseDifferences empty(Values{}, Values{1.0});
  EXPECT_EQ(empty.size(), 0u);
  EXPECT_THROW(empty.median(), InputError);
  EXPECT_THROW(PairwiseDifferences(Values{1.0, std::nan("")}, Values{1.0}), InputError);
}

// Independent count for the large case: a binary search per row instead of the staircase walk.
std::uint64_t count_by_row_search(const std::vector<double>& a_sorted, const std::vector<double>& b_sorted, double t,
                                  bool strict) {
  std::uint64_t count = 0;
  for (double x : a_sorted) {
    const auto first = std::partition_point(b_sorted.begin(), b_sorted.end(),
                                            [&](double y) { return strict ? x - y >= t : x - y > t; });
    count += static_cast<std::uint64_t>(b_sorted.end() - first);
  }
  return count;
}

bool is_a_difference(const std::vector<double>& a_sorted, const std::vector<double>& b_sorted, double t) {
  for (double x : a_sorted) {
    const auto first = std::partition_point(b_sorted.begin(), b_sorted.end(), [&](double y) { return x - y > t; });
    if (first != b_sorted.end() && x - *first == t) return true;
  }
  return false;
}

// 50,000 x 90,000 = 4.5e9 differences: past 2^31 and 2^32, 36 GB if formed.
// Speed is measured in bench/stats_bench.cpp, not asserted here.
TEST(PairwiseDifferences, BeyondTwoToTheThirtyTwoPairs) {
  constexpr int kNa = 50000;
  constexpr int kNb = 90000;
  for (const bool rounded : {false, true}) {
    SCOPED_TRACE(rounded ? "values rounded to 0.01 (heavy ties)" : "continuous values");
    SeededRng rng(rounded ? 4242 : 2424);
    std::vector<double> a(kNa), b(kNb);
    for (double& x : a) x = 1.0 + rng.normal(2.0);
    for (double& y : b) y = rng.normal(3.0);
    if (rounded) {
      for (double& x : a) x = std::round(100.0 * x) / 100.0;
      for (double& y : b) y = std::round(100.0 * y) / 100.0;
    }
    const PairwiseDifferences diffs(a, b);
    const std::uint64_t n = diffs.size();
    const double median = diffs.median();
    const double low = diffs.kth_smallest(n / 40);  // the order statistics an interval needs
    const double high = diffs.kth_smallest(n - n / 40 + 1);
    ASSERT_EQ(n, std::uint64_t{4'500'000'000});
    EXPECT_LE(low, median);
    EXPECT_LE(median, high);

    std::vector<double> as = a, bs = b;
    std::sort(as.begin(), as.end());
    std::sort(bs.begin(), bs.end());
    const std::uint64_t two_31 = std::uint64_t{1} << 31, two_32 = std::uint64_t{1} << 32;
    for (const std::uint64_t k :
         {std::uint64_t{1}, n / 40, n / 2, n / 2 + 1, two_31 - 1, two_31, two_31 + 1, two_32, two_32 + 1, n - 1, n}) {
      const double v = diffs.kth_smallest(k);
      SCOPED_TRACE("k = " + std::to_string(k));
      EXPECT_GE(count_by_row_search(as, bs, v, false), k);
      EXPECT_LT(count_by_row_search(as, bs, v, true), k);
      EXPECT_TRUE(is_a_difference(as, bs, v));
    }
    EXPECT_TRUE(same_bits(diffs.kth_smallest(1), as.front() - bs.back()));
    EXPECT_TRUE(same_bits(diffs.kth_smallest(n), as.back() - bs.front()));
    // The two middle order statistics behind the even-count median.
    EXPECT_TRUE(same_bits(median, 0.5 * (diffs.kth_smallest(n / 2) + diffs.kth_smallest(n / 2 + 1))));
  }
}

// The quadratic implementation that PairwiseDifferences replaced in mann_whitney.cpp, kept verbatim (sorted vector,
// same interval ranks) as the oracle that the statistics are unchanged.
struct LegacyShift {
  double hodges_lehmann, ci_low, ci_high;
};

LegacyShift legacy_shift(const std::vector<double>& a, const std::vector<double>& b, const std::vector<double>& diffs,
                         const MannWhitneyOptions& options) {
  const int na = static_cast<int>(a.size());
  const int nb = static_cast<int>(b.size());
  const double n_total = na + nb;
  std::vector<double> pooled(a.begin(), a.end());
  pooled.insert(pooled.end(), b.begin(), b.end());
  const Ranking ranking = rank_average(pooled);
  const double mn = static_cast<double>(na) * nb;
  const double sigma = std::sqrt(mn / 12.0 * ((n_total + 1.0) - ranking.tie_sum / (n_total * (n_total - 1.0))));
  const bool small = na < 50 && nb < 50;
  const bool want_exact = options.exact == ExactMode::always || (options.exact == ExactMode::automatic && small);
  const double alpha = 1.0 - options.confidence_level;
  const int count = static_cast<int>(diffs.size());
  LegacyShift r{median_sorted(diffs), 0.0, 0.0};
  int q = 0;
  if (want_exact && !ranking.has_ties) {
    const WilcoxonRankSumDistribution dist(na, nb);
    q = std::max(1, dist.quantile(options.alternative == Alternative::two_sided ? alpha / 2.0 : alpha));
  } else {
    const boost::math::normal standard;
    const double zq = boost::math::quantile(
        boost::math::complement(standard, options.alternative == Alternative::two_sided ? alpha / 2.0 : alpha));
    q = std::clamp(static_cast<int>(std::floor(mn / 2.0 - zq * sigma)), 1, count);
  }
  r.ci_low = options.alternative == Alternative::less ? -kInf : diffs[q - 1];
  r.ci_high = options.alternative == Alternative::greater ? kInf : diffs[count - q];
  return r;
}

// Every pair of groups of the R fixture data (both orders), every option: shift and limits bitwise unchanged.
TEST(MannWhitneyShift, BitwiseEqualToTheSortedPairsImplementationOnEveryFixture) {
  const auto data = imualign::testing::read_datasets();
  std::vector<std::pair<std::vector<double>, std::vector<double>>> cases;
  std::vector<std::string> names;
  const std::vector<double>* previous_single = nullptr;
  for (const auto& [name, groups] : data) {
    for (std::size_t i = 0; i < groups.size(); ++i)
      for (std::size_t j = 0; j < groups.size(); ++j)
        if (i != j) {
          cases.emplace_back(groups[i], groups[j]);
          names.push_back(name + " " + std::to_string(i) + "-" + std::to_string(j));
        }
    if (groups.size() == 1) {  // the one-sample sets, paired in turn (up to 5000 x 500 differences)
      if (previous_single != nullptr) {
        cases.emplace_back(groups[0], *previous_single);
        names.push_back(name + " vs previous one-sample set");
      }
      previous_single = &groups[0];
    }
  }
  ASSERT_GE(cases.size(), 60u);
  int compared = 0;
  for (std::size_t c = 0; c < cases.size(); ++c) {
    SCOPED_TRACE(names[c]);
    const auto& [a, b] = cases[c];
    const std::vector<double> diffs = sorted_differences(a, b);
    for (const Alternative alternative : {Alternative::two_sided, Alternative::less, Alternative::greater})
      for (const ExactMode exact : {ExactMode::automatic, ExactMode::never})
        for (const bool correct : {true, false})
          for (const double level : {0.5, 0.8, 0.9, 0.95, 0.99, 0.999}) {
            MannWhitneyOptions o;
            o.alternative = alternative;
            o.exact = exact;
            o.continuity_correction = correct;
            o.confidence_level = level;
            SCOPED_TRACE(to_string(alternative) + " level " + std::to_string(level) +
                         (exact == ExactMode::never ? " normal" : " automatic"));
            const MannWhitneyResult r = mann_whitney(a, b, o);
            const LegacyShift expected = legacy_shift(a, b, diffs, o);
            ASSERT_TRUE(same_bits(r.hodges_lehmann, positive_zero(expected.hodges_lehmann)));
            ASSERT_TRUE(same_bits(r.ci_low, positive_zero(expected.ci_low)));
            ASSERT_TRUE(same_bits(r.ci_high, positive_zero(expected.ci_high)));
            ++compared;
          }
  }
  EXPECT_GE(compared, 60 * 72);
}

// The whole test at a size the sorted-pairs code could not hold (4.5e9 differences).
TEST(MannWhitneyShift, LargeSamplesGiveAnOrderedInterval) {
  SeededRng rng(99);
  std::vector<double> a(50000), b(90000);
  for (double& x : a) x = 0.5 + rng.normal();
  for (double& y : b) y = rng.normal();
  const MannWhitneyResult r = mann_whitney(a, b);
  EXPECT_FALSE(r.exact);
  EXPECT_TRUE(same_bits(r.hodges_lehmann, hodges_lehmann_shift(a, b)));
  EXPECT_LT(r.ci_low, r.hodges_lehmann);
  EXPECT_LT(r.hodges_lehmann, r.ci_high);
  // Shift 0.5 with sd 1: the estimate is within a few standard errors (~0.006) of it.
  EXPECT_NEAR(r.hodges_lehmann, 0.5, 0.05);
}

}  // namespace
}  // namespace imualign::stats
