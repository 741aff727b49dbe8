#include "imualign/stats/spearman.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <vector>

#include "imualign/core/error.h"
#include "stats/fixtures.h"

namespace imualign::stats {
namespace {

using imualign::testing::near_relative;
using imualign::testing::num;

constexpr double kRhoRelTol = 1e-12;        // Pearson on the same mid-ranks as R's cor(rank(x), rank(y))
constexpr double kSRelTol = 1e-12;          // S = (n^3 - n)(1 - rho)/6, relative to (n^3 - n)/6: rho's rounding only
constexpr double kExactPRelTol = 1e-12;     // counts over n! permutations, exact in doubles
constexpr double kEdgeworthPRelTol = 1e-9;  // same series as R; Boost's normal tail against R's pnorm
constexpr double kTPRelTol = 1e-6;          // Student t tail by Boost vs R's pt
constexpr double kZeroPAbsTol = 1e-300;     // R's p of exactly 0 for a perfect correlation
// A perfect rank correlation: R's cor() of the ranks may come out 1 - 1 ulp, so its t-approximation p is a
// rounding artefact (about 1e-24) where ours, with rho exactly 1, is 0; both are below any p of interest.
constexpr double kPerfectRhoTol = 1e-12;
constexpr double kPerfectPAbsTol = 1e-20;

struct Pairs {
  std::vector<double> x, y;
};

std::map<std::string, Pairs> read_pairs() {
  std::map<std::string, Pairs> out;
  for (const auto& row : imualign::testing::read_fixture("spearman_data.csv")) {
    out[row.at("dataset")].x.push_back(num(row, "x"));
    out[row.at("dataset")].y.push_back(num(row, "y"));
  }
  return out;
}

TEST(Spearman, MatchesRCorTestOnEveryFixture) {
  const auto data = read_pairs();
  const auto rows = imualign::testing::read_fixture("spearman.csv");
  ASSERT_GE(rows.size(), 100u);
  imualign::testing::WorstRelative worst_exact("Spearman p, AS 89"), worst_t("Spearman p, t approximation");
  for (const auto& row : rows) {
    const std::string& name = row.at("dataset");
    SCOPED_TRACE(name + " " + row.at("alternative") + " exact=" + row.at("exact"));
    const Pairs& d = data.at(name);
    ASSERT_EQ(static_cast<double>(d.x.size()), num(row, "n"));
    SpearmanOptions o;
    o.alternative = *parse_alternative(row.at("alternative"));
    o.exact = row.at("exact") == "TRUE";
    const SpearmanResult r = spearman(d.x, d.y, o);
    EXPECT_TRUE(near_relative(r.rho, num(row, "rho"), kRhoRelTol));
    // S relative to its scale (n^3 - n)/6: near rho = 1, R's S is a rounding residue of 1 - rho.
    const double s_scale = (std::pow(r.n, 3) - r.n) / 6.0;
    EXPECT_NEAR(r.s, num(row, "s"), kSRelTol * s_scale);
    const double p = num(row, "p");
    if (p == 0.0) {
      EXPECT_NEAR(r.p_value, 0.0, kZeroPAbsTol);
    } else if (!r.exact && std::abs(std::abs(num(row, "rho")) - 1.0) < kPerfectRhoTol && p < kPerfectPAbsTol) {
      EXPECT_LT(r.p_value, kPerfectPAbsTol);
    } else if (r.exact) {
      EXPECT_TRUE(near_relative(r.p_value, p, r.n <= 9 ? kExactPRelTol : kEdgeworthPRelTol));
      worst_exact.add(r.p_value, p);
    } else {
      EXPECT_TRUE(near_relative(r.p_value, p, kTPRelTol));
      worst_t.add(r.p_value, p);
    }
    // R falls back to the t approximation with ties and beyond n = 1290, whatever `exact` says.
    EXPECT_EQ(r.exact, o.exact && !r.ties && r.n <= kSpearmanAs89MaxN);
  }
}

TEST(Spearman, InvariantUnderMonotoneTransformationAndSignFlipsRho) {
  const auto data = read_pairs();
  const Pairs& d = data.at("n50");
  std::vector<double> x_exp, y_neg;
  for (double v : d.x) x_exp.push_back(std::exp(3.0 * v));
  for (double v : d.y) y_neg.push_back(-v);
  const SpearmanResult r = spearman(d.x, d.y);
  EXPECT_DOUBLE_EQ(spearman(x_exp, d.y).rho, r.rho);
  EXPECT_DOUBLE_EQ(spearman(d.x, y_neg).rho, -r.rho);
  EXPECT_NEAR(spearman(d.x, y_neg).p_value, r.p_value, 1e-12);
}

TEST(Spearman, BadInputThrows) {
  const std::vector<double> three{1, 2, 3}, two{1, 2}, constant{4, 4, 4}, with_nan{1, NAN, 3};
  EXPECT_THROW(spearman(three, two), InputError);
  EXPECT_THROW(spearman(two, two), InputError);
  EXPECT_THROW(spearman(three, constant), InputError);
  EXPECT_THROW(spearman(with_nan, three), InputError);
}

TEST(Spearman, TailsOfSSumToOne) {
  for (int n : {5, 9, 12, 100})
    for (double s : {2.0, 20.0, 60.0}) {
      SCOPED_TRACE(n);
      EXPECT_NEAR(spearman_s_tail(n, s, true) + spearman_s_tail(n, s, false), 1.0, 1e-12);
    }
}

}  // namespace
}  // namespace imualign::stats
