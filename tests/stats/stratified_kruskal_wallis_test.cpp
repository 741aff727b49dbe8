#include "imualign/stats/stratified_kruskal_wallis.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <vector>

#include "imualign/core/error.h"
#include "imualign/stats/kruskal_wallis.h"
#include "stats/fixtures.h"

namespace imualign::stats {
namespace {

using imualign::testing::near_relative;
using imualign::testing::num;

constexpr double kHRelTol = 1e-9;  // sums of R's kruskal.test statistics, rank sums in another order
constexpr double kPRelTol = 1e-6;  // chi-squared tail by Boost vs R's pchisq

using Strata = std::vector<std::vector<std::vector<double>>>;

std::map<std::string, Strata> read_strata() {
  std::map<std::string, Strata> out;
  std::map<std::string, std::vector<std::string>> group_names;
  for (const auto& row : imualign::testing::read_fixture("stratified_data.csv")) {
    Strata& s = out[row.at("dataset")];
    const auto stratum = static_cast<std::size_t>(num(row, "stratum")) - 1;
    if (s.size() <= stratum) s.resize(stratum + 1);
    auto& names = group_names[row.at("dataset") + "/" + row.at("stratum")];
    std::size_t g = 0;
    while (g < names.size() && names[g] != row.at("group")) ++g;
    if (g == names.size()) {
      names.push_back(row.at("group"));
      s[stratum].emplace_back();
    }
    s[stratum][g].push_back(num(row, "value"));
  }
  return out;
}

TEST(StratifiedKruskalWallis, MatchesSumOfRKruskalTests) {
  const auto data = read_strata();
  const auto rows = imualign::testing::read_fixture("stratified_kw.csv");
  ASSERT_EQ(rows.size(), 3u);
  for (const auto& row : rows) {
    SCOPED_TRACE(row.at("dataset"));
    const auto r = stratified_kruskal_wallis(data.at(row.at("dataset")));
    EXPECT_TRUE(near_relative(r.h, num(row, "h"), kHRelTol));
    EXPECT_EQ(r.df, static_cast<int>(num(row, "df")));
    EXPECT_EQ(r.n, static_cast<int>(num(row, "n")));
    EXPECT_TRUE(near_relative(r.p_value, num(row, "p"), kPRelTol));
    EXPECT_TRUE(near_relative(r.epsilon_squared, num(row, "epsilon_squared"), kHRelTol));
    EXPECT_EQ(r.strata_skipped, 0);
  }
}

TEST(StratifiedKruskalWallis, OneStratumIsThePlainTest) {
  const Strata one{{{1.0, 2.5, 3.0}, {4.0, 5.5, 0.5, 7.0}}};
  const auto s = stratified_kruskal_wallis(one);
  const auto k = kruskal_wallis(one[0]);
  EXPECT_DOUBLE_EQ(s.h, k.h);
  EXPECT_DOUBLE_EQ(s.p_value, k.p_value);
  EXPECT_DOUBLE_EQ(s.epsilon_squared, k.epsilon_squared);
}

TEST(StratifiedKruskalWallis, UntestableStrataAreLeftOutAndCounted) {
  const Strata strata{{{1.0, 2.0}, {3.0, 4.0}},   // testable
                      {{1.0}, {2.0, 3.0}},        // a group of one value
                      {{5.0, 5.0}, {5.0, 5.0}}};  // all tied
  const auto r = stratified_kruskal_wallis(strata);
  EXPECT_EQ(r.strata_used, 1);
  EXPECT_EQ(r.strata_skipped, 2);
  EXPECT_THROW(stratified_kruskal_wallis({{{1.0}, {2.0}}}), InputError);
  EXPECT_THROW(stratified_kruskal_wallis({{{1.0, NAN}, {2.0, 3.0}}}), InputError);
}

}  // namespace
}  // namespace imualign::stats
