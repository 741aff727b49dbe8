#include "imualign/stats/kruskal_wallis.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "imualign/core/error.h"
#include "imualign/stats/mann_whitney.h"
#include "stats/fixtures.h"

namespace imualign::stats {
namespace {

using imualign::testing::near_relative;
using imualign::testing::num;

constexpr double kHRelTol = 1e-9;       // same formula as R; sums of mid-ranks in another order
constexpr double kPRelTol = 1e-6;       // chi-squared tail by Boost vs R's pgamma
constexpr double kIdentityTol = 1e-10;  // H = z^2 algebraically; rounding of the two computations only

TEST(KruskalWallis, MatchesRKruskalTestOnEveryFixture) {
  const auto data = imualign::testing::read_datasets();
  const auto rows = imualign::testing::read_fixture("kruskal_wallis.csv");
  ASSERT_GE(rows.size(), 7u);
  imualign::testing::WorstRelative worst_h("Kruskal-Wallis H"), worst_p("Kruskal-Wallis p");
  for (const auto& row : rows) {
    SCOPED_TRACE(row.at("dataset"));
    const auto& groups = data.at(row.at("dataset"));
    const KruskalWallisResult r = kruskal_wallis(groups);
    EXPECT_TRUE(near_relative(r.h, num(row, "h"), kHRelTol));
    worst_h.add(r.h, num(row, "h"));
    worst_p.add(r.p_value, num(row, "p"));
    EXPECT_EQ(r.df, static_cast<int>(num(row, "df")));
    EXPECT_TRUE(near_relative(r.p_value, num(row, "p"), kPRelTol));
    EXPECT_NEAR(r.epsilon_squared, r.h / (r.n - 1), 1e-15);
  }
}

// With two groups, H equals the square of the Mann-Whitney normal z (tie-corrected, no continuity correction),
// and the chi-squared(1) p equals the two-sided normal p.
TEST(KruskalWallis, TwoGroupsEqualMannWhitneyNormalApproximationWithoutCorrection) {
  const auto data = imualign::testing::read_datasets();
  MannWhitneyOptions o;
  o.exact = ExactMode::never;
  o.continuity_correction = false;
  for (const char* name : {"two_small", "two_mid", "two_ties", "two_large", "two_ties_large"}) {
    SCOPED_TRACE(name);
    const auto& g = data.at(name);
    const KruskalWallisResult kw = kruskal_wallis(g);
    const MannWhitneyResult mw = mann_whitney(g[0], g[1], o);
    EXPECT_TRUE(near_relative(kw.h, mw.z * mw.z, kIdentityTol));
    EXPECT_TRUE(near_relative(kw.p_value, mw.p_value, 1e-9));
  }
}

TEST(KruskalWallis, InvariantUnderMonotoneTransformationAndGroupOrder) {
  const auto data = imualign::testing::read_datasets();
  for (const char* name : {"three_ties", "four_ties", "four_groups"}) {
    SCOPED_TRACE(name);
    auto groups = data.at(name);
    const KruskalWallisResult base = kruskal_wallis(groups);
    auto warped = groups;
    for (auto& g : warped)
      for (double& x : g) x = std::atan(x) * 10.0 + 4.0;
    const KruskalWallisResult w = kruskal_wallis(warped);
    EXPECT_EQ(w.h, base.h);
    EXPECT_EQ(w.p_value, base.p_value);
    std::swap(groups.front(), groups.back());
    const KruskalWallisResult swapped = kruskal_wallis(groups);
    EXPECT_TRUE(near_relative(swapped.h, base.h, 1e-12));
    EXPECT_TRUE(near_relative(swapped.p_value, base.p_value, 1e-12));
  }
}

TEST(KruskalWallis, RejectsBadInput) {
  EXPECT_THROW(kruskal_wallis({{1.0, 2.0, 3.0}}), InputError);
  EXPECT_THROW(kruskal_wallis({{1.0, 2.0}, {}}), InputError);
  EXPECT_THROW(kruskal_wallis({{1.0, 2.0}, {3.0}}), InputError);
  EXPECT_THROW(kruskal_wallis({{1.0, 2.0}, {3.0, std::nan("")}}), InputError);
  EXPECT_THROW(kruskal_wallis({{2.0, 2.0}, {2.0, 2.0}}), InputError);
}

}  // namespace
}  // namespace imualign::stats
