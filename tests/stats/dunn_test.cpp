#include "imualign/stats/dunn.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "imualign/core/error.h"
#include "stats/fixtures.h"

namespace imualign::stats {
namespace {

using imualign::testing::near_relative;
using imualign::testing::num;

constexpr double kZRelTol = 1e-9;  // same closed form as the R reference
constexpr double kPRelTol = 1e-6;  // normal tail by Boost vs R's pnorm

TEST(Dunn, MatchesTheBaseRImplementationOnEveryFixture) {
  const auto data = imualign::testing::read_datasets();
  std::map<std::string, std::vector<imualign::testing::FixtureRow>> by_dataset;
  for (const auto& row : imualign::testing::read_fixture("dunn.csv")) by_dataset[row.at("dataset")].push_back(row);
  ASSERT_GE(by_dataset.size(), 7u);
  imualign::testing::WorstRelative worst_z("Dunn z"), worst_p("Dunn Holm p");
  for (const auto& [name, rows] : by_dataset) {
    SCOPED_TRACE(name);
    const DunnResult r = dunn_test(data.at(name));
    ASSERT_EQ(r.comparisons.size(), rows.size());
    for (std::size_t i = 0; i < rows.size(); ++i) {
      SCOPED_TRACE(rows[i].at("group_a") + " vs " + rows[i].at("group_b"));
      EXPECT_TRUE(near_relative(r.comparisons[i].z, num(rows[i], "z"), kZRelTol));
      worst_z.add(r.comparisons[i].z, num(rows[i], "z"));
      worst_p.add(r.comparisons[i].p_holm, num(rows[i], "p_holm"));
      EXPECT_TRUE(near_relative(r.comparisons[i].p_value, num(rows[i], "p"), kPRelTol));
      EXPECT_TRUE(near_relative(r.comparisons[i].p_holm, num(rows[i], "p_holm"), kPRelTol));
      EXPECT_TRUE(near_relative(r.comparisons[i].p_bonferroni, num(rows[i], "p_bonferroni"), kPRelTol));
    }
  }
}

TEST(Dunn, SwappingGroupsMirrorsZAndMonotoneMapsChangeNothing) {
  const auto data = imualign::testing::read_datasets();
  auto groups = data.at("three_ties");
  const DunnResult base = dunn_test(groups);
  std::swap(groups[0], groups[1]);
  const DunnResult swapped = dunn_test(groups);
  // Pair (0,1) becomes (1,0): z mirrored, p equal.
  EXPECT_NEAR(swapped.comparisons[0].z, -base.comparisons[0].z, 1e-12);
  EXPECT_NEAR(swapped.comparisons[0].p_value, base.comparisons[0].p_value, 1e-12);
  auto warped = data.at("three_ties");
  for (auto& g : warped)
    for (double& x : g) x = std::exp(x);
  const DunnResult w = dunn_test(warped);
  for (std::size_t i = 0; i < w.comparisons.size(); ++i) EXPECT_EQ(w.comparisons[i].z, base.comparisons[i].z);
}

TEST(Dunn, RejectsBadInput) {
  EXPECT_THROW(dunn_test({{1.0, 2.0}}), InputError);
  EXPECT_THROW(dunn_test({{1.0, 2.0}, {}}), InputError);
  EXPECT_THROW(dunn_test({{1.0, 2.0}, {4.0}}), InputError);
  EXPECT_THROW(dunn_test({{1.0, std::nan("")}, {3.0, 4.0}}), InputError);
}

}  // namespace
}  // namespace imualign::stats
