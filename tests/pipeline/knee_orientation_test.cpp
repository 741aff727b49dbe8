// The check of specimen.yaml's `side:` and condyle labels from a trial's optical knee angles
// (pipeline/knee_orientation.h), on angle samples whose verdict is known; the whole path (tracking, anatomical
// frames, the error naming the trial) is tested on the sample study in tests/cli/bad_input_test.cpp.
#include "imualign/pipeline/knee_orientation.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace imualign {
namespace {

using ::testing::HasSubstr;

/// n samples from lo to hi degrees (a flexion sweep), rotation constant.
std::vector<double> ramp(double lo, double hi, std::size_t n) {
  std::vector<double> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = lo + (hi - lo) * static_cast<double>(i) / static_cast<double>(n - 1);
  return v;
}

TEST(KneeOrientation, AKneeFlexingForwardWithSmallRotationPasses) {
  EXPECT_EQ(knee_orientation_problem(ramp(2, 113, 300), std::vector<double>(300, 3.0), Side::left), "");
  // A few degrees of hyperextension, and a knee held at 60 deg.
  EXPECT_EQ(knee_orientation_problem(ramp(-8, 5, 300), std::vector<double>(300, -4.0), Side::right), "");
  EXPECT_EQ(knee_orientation_problem(std::vector<double>(300, 60.0), std::vector<double>(300, 0.0), Side::left), "");
  // Too few samples to judge anything.
  EXPECT_EQ(knee_orientation_problem(ramp(-113, -2, kKneeCheckMinFrames - 1),
                                     std::vector<double>(kKneeCheckMinFrames - 1, 180.0), Side::left),
            "");
}

TEST(KneeOrientation, FlexionBackwardsNamesTheSide) {
  const std::string p = knee_orientation_problem(ramp(-113, -2, 300), std::vector<double>(300, -2.0), Side::right);
  EXPECT_THAT(p, HasSubstr("runs from -108 to -8 deg (5th to 95th percentile)"));
  EXPECT_THAT(p, HasSubstr("check `side:` (right here)"));
  // Held flexed at -60 deg: no range, but no knee hyperextends so far.
  EXPECT_THAT(knee_orientation_problem(std::vector<double>(300, -60.0), std::vector<double>(300, 0.0), Side::left),
              HasSubstr("a knee flexes the other way"));
}

TEST(KneeOrientation, HalfATurnNamesTheBoneWhoseCondylesAreSwapped) {
  EXPECT_THAT(knee_orientation_problem(ramp(3, 62, 300), std::vector<double>(300, -177.0), Side::left),
              HasSubstr("(TMCC, TLCC) are not swapped"));
  EXPECT_THAT(knee_orientation_problem(ramp(-62, -3, 300), std::vector<double>(300, 178.0), Side::left),
              HasSubstr("(FMCC, FLCC) are not swapped"));
}

TEST(KneeOrientation, RejectsSeriesOfDifferentLengths) {
  EXPECT_THROW((void)knee_orientation_problem(ramp(0, 10, 40), ramp(0, 10, 39), Side::left), std::invalid_argument);
}

}  // namespace
}  // namespace imualign
