#include "imualign/stats/shapiro_wilk.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "imualign/core/error.h"
#include "stats/fixtures.h"

namespace imualign::stats {
namespace {

using imualign::testing::near_relative;
using imualign::testing::num;

// Same algorithm as R (AS R94); differences come only from the normal quantile/cdf implementations (~1e-15).
constexpr double kWRelTol = 1e-9;
// p passes through Phi^-1 of the coefficients and a normal tail; 1e-6 relative is the bar.
constexpr double kPRelTol = 1e-6;
// Affine maps change the data by rounding only.
constexpr double kAffineTol = 1e-12;

TEST(ShapiroWilk, MatchesRShapiroTestOnEveryFixture) {
  const auto data = imualign::testing::read_datasets();
  const auto rows = imualign::testing::read_fixture("shapiro_wilk.csv");
  ASSERT_GE(rows.size(), 17u);
  imualign::testing::WorstRelative worst_w("Shapiro-Wilk W"), worst_p("Shapiro-Wilk p");
  for (const auto& row : rows) {
    SCOPED_TRACE(row.at("dataset"));
    const std::vector<double>& x = data.at(row.at("dataset")).at(0);
    ASSERT_EQ(static_cast<double>(x.size()), num(row, "n"));
    const ShapiroWilkResult r = shapiro_wilk(x);
    EXPECT_TRUE(near_relative(r.w, num(row, "w"), kWRelTol));
    worst_w.add(r.w, num(row, "w"));
    worst_p.add(r.p_value, num(row, "p"));
    EXPECT_TRUE(near_relative(r.p_value, num(row, "p"), kPRelTol));
  }
}

TEST(ShapiroWilk, UsesTheBranchForItsSampleSize) {
  EXPECT_NE(shapiro_wilk(std::vector<double>{1, 2, 4}).method.find("exact"), std::string::npos);
  EXPECT_NE(shapiro_wilk(std::vector<double>{1, 2, 4, 8, 9}).method.find("4 <= n <= 11"), std::string::npos);
  std::vector<double> twelve;
  for (int i = 0; i < 12; ++i) twelve.push_back(i * i);
  EXPECT_NE(shapiro_wilk(twelve).method.find("n >= 12"), std::string::npos);
}

TEST(ShapiroWilk, ExactForThreeEquallySpacedValuesIsOne) {
  // W = 1 for equally spaced triples, and p = (6/pi)(asin(1) - asin(sqrt(3/4))) = 1.
  const ShapiroWilkResult r = shapiro_wilk(std::vector<double>{-1.0, 0.0, 1.0});
  EXPECT_NEAR(r.w, 1.0, kAffineTol);
  EXPECT_NEAR(r.p_value, 1.0, 1e-6);  // sqrt(W) near 1 amplifies rounding of W through asin
}

TEST(ShapiroWilk, InvariantUnderPositiveAffineMapsAndOrder) {
  const auto data = imualign::testing::read_datasets();
  const std::vector<double>& x = data.at("sw_n50_exp").at(0);
  std::vector<double> mapped;
  for (auto it = x.rbegin(); it != x.rend(); ++it) mapped.push_back(3.5 * *it - 20.0);
  const ShapiroWilkResult a = shapiro_wilk(x);
  const ShapiroWilkResult b = shapiro_wilk(mapped);
  EXPECT_NEAR(a.w, b.w, kAffineTol);
  EXPECT_TRUE(near_relative(b.p_value, a.p_value, 1e-9));
}

TEST(ShapiroWilk, RejectsInputsOutsideItsDomain) {
  EXPECT_THROW(shapiro_wilk(std::vector<double>{}), InputError);
  EXPECT_THROW(shapiro_wilk(std::vector<double>{1.0}), InputError);
  EXPECT_THROW(shapiro_wilk(std::vector<double>{1.0, 2.0}), InputError);
  EXPECT_THROW(shapiro_wilk(std::vector<double>(10, 4.2)), InputError);
  EXPECT_THROW(shapiro_wilk(std::vector<double>{1.0, std::nan(""), 3.0, 4.0}), InputError);
  EXPECT_THROW(shapiro_wilk(std::vector<double>{1.0, std::numeric_limits<double>::infinity(), 3.0}), InputError);
  std::vector<double> too_many(5001);
  for (std::size_t i = 0; i < too_many.size(); ++i) too_many[i] = std::sin(static_cast<double>(i));
  EXPECT_THROW(shapiro_wilk(too_many), InputError);
  too_many.pop_back();
  EXPECT_NO_THROW(shapiro_wilk(too_many));
}

}  // namespace
}  // namespace imualign::stats
