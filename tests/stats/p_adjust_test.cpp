#include "imualign/stats/p_adjust.h"

#include <gtest/gtest.h>

#include "imualign/core/error.h"
#include "imualign/stats/descriptives.h"
#include "stats/fixtures.h"

namespace imualign::stats {
namespace {

using imualign::testing::near_relative;
using imualign::testing::num;

constexpr double kRelTol = 1e-12;  // products and maxima of the same doubles as R

TEST(PAdjust, MatchesRPAdjust) {
  const auto rows = imualign::testing::read_fixture("p_adjust.csv");
  std::vector<double> p;
  for (const auto& row : rows) p.push_back(num(row, "p"));
  const auto holm = p_adjust(p, PAdjust::holm);
  const auto bonferroni = p_adjust(p, PAdjust::bonferroni);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    EXPECT_TRUE(near_relative(holm[i], num(rows[i], "holm"), kRelTol)) << i;
    EXPECT_TRUE(near_relative(bonferroni[i], num(rows[i], "bonferroni"), kRelTol)) << i;
  }
  EXPECT_EQ(p_adjust(p, PAdjust::none), p);
  EXPECT_THROW(p_adjust({0.5, 1.5}, PAdjust::holm), InputError);
}

TEST(Descriptives, MatchRMeanSdAndType7Quantiles) {
  const auto data = imualign::testing::read_datasets();
  for (const auto& row : imualign::testing::read_fixture("descriptives.csv")) {
    SCOPED_TRACE(row.at("dataset"));
    const Descriptives d = describe(data.at(row.at("dataset")).at(0));
    EXPECT_EQ(d.n, static_cast<int>(num(row, "n")));
    for (const auto& [value, column] : {std::pair{d.mean, "mean"},
                                        {d.sd, "sd"},
                                        {d.median, "median"},
                                        {d.q1, "q1"},
                                        {d.q3, "q3"},
                                        {d.min, "min"},
                                        {d.max, "max"}})
      EXPECT_TRUE(near_relative(value, num(row, column), kRelTol)) << column;
  }
  EXPECT_THROW(describe(std::vector<double>{}), InputError);
  EXPECT_TRUE(std::isnan(describe(std::vector<double>{3.0}).sd));
}

}  // namespace
}  // namespace imualign::stats
