#include "imualign/stats/brown_forsythe.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "imualign/core/error.h"
#include "stats/fixtures.h"

namespace imualign::stats {
namespace {

using imualign::testing::near_relative;
using imualign::testing::num;

constexpr double kFRelTol = 1e-9;  // same closed forms as the R reference (means, variances, medians)
constexpr double kPRelTol = 1e-6;  // F tail by Boost vs R's pf (incomplete beta)

TEST(BrownForsythe, MatchesRReferenceForMeansAndVariances) {
  const auto data = imualign::testing::read_datasets();
  const auto rows = imualign::testing::read_fixture("brown_forsythe.csv");
  ASSERT_GE(rows.size(), 7u);
  imualign::testing::WorstRelative worst_f("Brown-Forsythe F"), worst_p("Brown-Forsythe p");
  for (const auto& row : rows) {
    SCOPED_TRACE(row.at("dataset"));
    const auto& groups = data.at(row.at("dataset"));
    const FTestResult means = brown_forsythe_means(groups);
    EXPECT_TRUE(near_relative(means.f, num(row, "f_means"), kFRelTol));
    worst_f.add(means.f, num(row, "f_means"));
    worst_p.add(means.p_value, num(row, "p_means"));
    EXPECT_EQ(means.df1, num(row, "df1_means"));
    EXPECT_TRUE(near_relative(means.df2, num(row, "df2_means"), kFRelTol));
    EXPECT_TRUE(near_relative(means.p_value, num(row, "p_means"), kPRelTol));
    const FTestResult var = brown_forsythe_variances(groups);
    EXPECT_TRUE(near_relative(var.f, num(row, "f_var"), kFRelTol));
    worst_f.add(var.f, num(row, "f_var"));
    worst_p.add(var.p_value, num(row, "p_var"));
    EXPECT_EQ(var.df1, num(row, "df1_var"));
    EXPECT_EQ(var.df2, num(row, "df2_var"));
    EXPECT_TRUE(near_relative(var.p_value, num(row, "p_var"), kPRelTol));
  }
}

// With two groups F* is the square of Welch's t and df2 the Welch-Satterthwaite df.
TEST(BrownForsythe, TwoGroupMeansTestIsWelchT) {
  const std::vector<double> a{1.1, 2.3, 1.9, 3.4, 2.2, 2.8};
  const std::vector<double> b{3.9, 5.1, 2.7, 6.6, 4.4, 3.1, 5.5, 4.0};
  auto mean_var = [](const std::vector<double>& v) {
    double m = 0.0, s = 0.0;
    for (double x : v) m += x;
    m /= v.size();
    for (double x : v) s += (x - m) * (x - m);
    return std::pair{m, s / (v.size() - 1)};
  };
  const auto [ma, va] = mean_var(a);
  const auto [mb, vb] = mean_var(b);
  const double se2 = va / a.size() + vb / b.size();
  const double welch_t2 = (ma - mb) * (ma - mb) / se2;
  const double welch_df =
      se2 * se2 / (std::pow(va / a.size(), 2) / (a.size() - 1) + std::pow(vb / b.size(), 2) / (b.size() - 1));
  const FTestResult r = brown_forsythe_means({a, b});
  EXPECT_TRUE(near_relative(r.f, welch_t2, 1e-12));
  EXPECT_TRUE(near_relative(r.df2, welch_df, 1e-12));
}

TEST(BrownForsythe, InvariantUnderPositiveAffineMaps) {
  const auto data = imualign::testing::read_datasets();
  auto groups = data.at("four_groups");
  const FTestResult m0 = brown_forsythe_means(groups), v0 = brown_forsythe_variances(groups);
  for (auto& g : groups)
    for (double& x : g) x = 2.5 * x + 7.0;
  EXPECT_TRUE(near_relative(brown_forsythe_means(groups).f, m0.f, 1e-10));
  EXPECT_TRUE(near_relative(brown_forsythe_variances(groups).f, v0.f, 1e-10));
}

TEST(BrownForsythe, RejectsBadInput) {
  EXPECT_THROW(brown_forsythe_means({{1.0, 2.0}}), InputError);
  EXPECT_THROW(brown_forsythe_means({{1.0, 2.0}, {}}), InputError);
  EXPECT_THROW(brown_forsythe_means({{1.0, 2.0}, {3.0}}), InputError);
  EXPECT_THROW(brown_forsythe_variances({{1.0, std::nan("")}, {3.0, 4.0}}), InputError);
  EXPECT_THROW(brown_forsythe_means({{2.0, 2.0}, {3.0, 3.0}}), InputError);
  EXPECT_THROW(brown_forsythe_variances({{2.0, 2.0}, {3.0, 3.0}}), InputError);
}

}  // namespace
}  // namespace imualign::stats
