#include "imualign/core/first_use.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace imualign {
namespace {

TEST(FirstUse, ReportsTheFirstIndexOfEveryRepeat) {
  FirstUse seen;
  EXPECT_FALSE(seen.add("a", 0));
  EXPECT_FALSE(seen.add("b", 1));
  EXPECT_EQ(seen.add("a", 2), 0u);
  EXPECT_EQ(seen.add("a", 3), 0u) << "the first use stays the one recorded";
  EXPECT_EQ(seen.add("b", 4), 1u);
  EXPECT_FALSE(seen.add("", 5));
  EXPECT_EQ(seen.add("", 6), 5u);
  EXPECT_FALSE(seen.add("A", 7)) << "names are compared exactly";
}

// The same answers as comparing every pair, on many names with repeats.
TEST(FirstUse, AgreesWithThePairwiseCheck) {
  std::vector<std::string> names;
  for (int i = 0; i < 3000; ++i) names.push_back("m" + std::to_string((i * 7919) % 2003));
  FirstUse seen;
  for (std::size_t i = 0; i < names.size(); ++i) {
    std::optional<std::size_t> pairwise;
    for (std::size_t j = 0; j < i && !pairwise; ++j)
      if (names[j] == names[i]) pairwise = j;
    EXPECT_EQ(seen.add(names[i], i), pairwise) << i;
  }
}

}  // namespace
}  // namespace imualign
