#include "imualign/stats/mann_whitney.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "imualign/core/error.h"
#include "imualign/stats/wilcoxon_distribution.h"
#include "stats/fixtures.h"

namespace imualign::stats {
namespace {

using imualign::testing::near_relative;
using imualign::testing::num;

// U is a sum of mid-ranks (halves): exact in double.
constexpr double kUTol = 1e-12;
// Same formulas as R; only the normal cdf and the order of floating-point sums differ.
constexpr double kPRelTol = 1e-6;
// The exact distribution is a sum of at most C(98, 49) ~ 2.5e28 counts held in double: relative rounding ~1e-13.
constexpr double kExactRelTol = 1e-9;
// Hodges-Lehmann and exact-CI values are copies of differences of the data: equal to the last bit or nearly.
constexpr double kShiftTol = 1e-12;

MannWhitneyOptions options_for(const imualign::testing::FixtureRow& row) {
  MannWhitneyOptions o;
  o.alternative = *parse_alternative(row.at("alternative"));
  o.continuity_correction = row.at("correct") == "1";
  o.exact = row.at("dataset").find("forced_normal") != std::string::npos ? ExactMode::never : ExactMode::automatic;
  return o;
}

std::string base_dataset(const std::string& name) {
  const auto pos = name.find("_forced_normal");
  return pos == std::string::npos ? name : name.substr(0, pos);
}

TEST(MannWhitney, MatchesRWilcoxTestOnEveryFixture) {
  const auto data = imualign::testing::read_datasets();
  const auto rows = imualign::testing::read_fixture("mann_whitney.csv");
  ASSERT_GE(rows.size(), 30u);
  int exact_rows = 0;
  imualign::testing::WorstRelative worst_exact("Mann-Whitney exact p"), worst_normal("Mann-Whitney normal p");
  for (const auto& row : rows) {
    SCOPED_TRACE(row.at("dataset") + " " + row.at("alternative") + " correct=" + row.at("correct"));
    const auto& groups = data.at(base_dataset(row.at("dataset")));
    const MannWhitneyResult r = mann_whitney(groups.at(0), groups.at(1), options_for(row));
    EXPECT_NEAR(r.u, num(row, "w"), kUTol);
    (r.exact ? worst_exact : worst_normal).add(r.p_value, num(row, "p"));
    EXPECT_EQ(r.exact, row.at("exact") == "1");
    EXPECT_TRUE(near_relative(r.p_value, num(row, "p"), r.exact ? kExactRelTol : kPRelTol));
    if (r.exact) {
      ++exact_rows;
      EXPECT_NEAR(r.hodges_lehmann, num(row, "hl"), kShiftTol);
      EXPECT_TRUE(near_relative(r.ci_low, num(row, "ci_lo"), kShiftTol));
      EXPECT_TRUE(near_relative(r.ci_high, num(row, "ci_hi"), kShiftTol));
      EXPECT_NE(r.method.find("exact"), std::string::npos);
    } else {
      EXPECT_NE(r.method.find("normal approximation"), std::string::npos);
    }
  }
  EXPECT_GE(exact_rows, 12);
}

TEST(WilcoxonRankSumDistribution, MatchesRPwilcox) {
  for (const auto& row : imualign::testing::read_fixture("pwilcox.csv")) {
    SCOPED_TRACE("m=" + row.at("m") + " n=" + row.at("n") + " q=" + row.at("q"));
    const WilcoxonRankSumDistribution d(static_cast<int>(num(row, "m")), static_cast<int>(num(row, "n")));
    EXPECT_TRUE(near_relative(d.cdf(num(row, "q")), num(row, "p"), kExactRelTol));
  }
}

TEST(WilcoxonRankSumDistribution, IsSymmetricAndQuantileInvertsCdf) {
  const WilcoxonRankSumDistribution d(6, 9);
  for (int u = 0; u <= 54; ++u) {
    EXPECT_NEAR(d.cdf(u), d.upper_tail(54 - u), 1e-14) << u;
    EXPECT_NEAR(d.cdf(u) + d.upper_tail(u + 1), 1.0, 1e-14) << u;
  }
  for (double p : {0.01, 0.025, 0.3, 0.5, 0.77, 0.975}) {
    const int q = d.quantile(p);
    EXPECT_GE(d.cdf(q), p - 1e-12);
    if (q > 0) {
      EXPECT_LT(d.cdf(q - 1), p);
    }
  }
}

// Ranks only: any strictly increasing map of the pooled data leaves U, z and p unchanged.
TEST(MannWhitney, InvariantUnderMonotoneTransformation) {
  const auto data = imualign::testing::read_datasets();
  for (const char* name : {"two_small", "two_ties", "two_large"}) {
    SCOPED_TRACE(name);
    const auto& g = data.at(name);
    auto warp = [](std::vector<double> v) {
      for (double& x : v) x = std::exp(0.7 * x) + x * x * x;
      return v;
    };
    const MannWhitneyResult a = mann_whitney(g[0], g[1]);
    const MannWhitneyResult b = mann_whitney(warp(g[0]), warp(g[1]));
    EXPECT_EQ(a.u, b.u);
    EXPECT_EQ(a.z, b.z);
    EXPECT_EQ(a.p_value, b.p_value);
    EXPECT_EQ(a.exact, b.exact);
  }
}

// Swapping the samples mirrors U to n_a n_b - U and z to -z; the two-sided p is unchanged and less <-> greater.
TEST(MannWhitney, SwappingSamplesMirrorsTheStatistic) {
  const auto data = imualign::testing::read_datasets();
  for (const char* name : {"two_small", "two_unbalanced", "two_ties", "two_ties_large"}) {
    SCOPED_TRACE(name);
    const auto& g = data.at(name);
    const MannWhitneyResult ab = mann_whitney(g[0], g[1]);
    const MannWhitneyResult ba = mann_whitney(g[1], g[0]);
    EXPECT_NEAR(ba.u, static_cast<double>(g[0].size() * g[1].size()) - ab.u, kUTol);
    EXPECT_NEAR(ba.z, -ab.z, 1e-12);
    EXPECT_NEAR(ba.p_value, ab.p_value, 1e-12);
    EXPECT_NEAR(ba.hodges_lehmann, -ab.hodges_lehmann, kShiftTol);
    MannWhitneyOptions less, greater;
    less.alternative = Alternative::less;
    greater.alternative = Alternative::greater;
    EXPECT_NEAR(mann_whitney(g[0], g[1], less).p_value, mann_whitney(g[1], g[0], greater).p_value, 1e-12);
  }
}

TEST(MannWhitney, CompletelySeparatedSamplesGiveTheSmallestExactP) {
  // U = 0 of C(9, 4) = 126 arrangements: two-sided p = 2/126.
  const MannWhitneyResult r = mann_whitney(std::vector<double>{1, 2, 3, 4}, std::vector<double>{5, 6, 7, 8, 9});
  EXPECT_EQ(r.u, 0.0);
  EXPECT_NEAR(r.p_value, 2.0 / 126.0, 1e-15);
  EXPECT_NEAR(r.effect_r, std::abs(r.z) / 3.0, 1e-15);
}

TEST(MannWhitney, NormalIntervalCoversTheShift) {
  const auto data = imualign::testing::read_datasets();
  const auto& g = data.at("two_large");
  const MannWhitneyResult r = mann_whitney(g[0], g[1]);
  ASSERT_FALSE(r.exact);
  EXPECT_LT(r.ci_low, r.hodges_lehmann);
  EXPECT_GT(r.ci_high, r.hodges_lehmann);
}

TEST(MannWhitney, RejectsBadInput) {
  const std::vector<double> ok{1.0, 2.0, 3.0};
  EXPECT_THROW(mann_whitney(std::vector<double>{}, ok), InputError);
  EXPECT_THROW(mann_whitney(ok, std::vector<double>{}), InputError);
  EXPECT_THROW(mann_whitney(std::vector<double>{1.0}, ok), InputError);
  EXPECT_THROW(mann_whitney(ok, std::vector<double>{2.0, std::nan("")}), InputError);
  EXPECT_THROW(mann_whitney(std::vector<double>{5.0, 5.0}, std::vector<double>{5.0, 5.0, 5.0}), InputError);
  MannWhitneyOptions bad;
  bad.confidence_level = 1.0;
  EXPECT_THROW(mann_whitney(ok, ok, bad), InputError);
}

}  // namespace
}  // namespace imualign::stats
