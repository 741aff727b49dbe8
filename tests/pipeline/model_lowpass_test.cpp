#include "imualign/pipeline/model_lowpass.h"

#include <gtest/gtest.h>

#include <cmath>

namespace imualign {
namespace {

// A gap stays a gap, and each run either side is filtered as if it were alone: the same numbers, bit for bit, as
// filtering that run by itself (the filter never reaches across the gap).
TEST(ModelLowPass, GapsSplitTheRunsAndStayGaps) {
  constexpr int kRun = 200;
  Series3 x(2 * kRun + 1, 3);
  for (Eigen::Index i = 0; i < x.rows(); ++i)
    x.row(i) << std::sin(0.3 * i), std::cos(0.05 * i), (i % 7) * 0.1;
  x.row(kRun).setConstant(std::nan(""));
  const LowPassOptions lp{4.0, 2};
  const Series3 y = lowpass_finite_runs(x, 100.0, lp);
  EXPECT_FALSE(y.row(kRun).allFinite());
  const Series3 first = filtfilt_lowpass(x.topRows(kRun), 100.0, lp);
  const Series3 second = filtfilt_lowpass(x.bottomRows(kRun), 100.0, lp);
  EXPECT_EQ(y.topRows(kRun), first);
  EXPECT_EQ(y.bottomRows(kRun), second);
  // And it does filter: the unit 4.8 Hz sine of the x column (0.3 rad/sample at 100 Hz) passes forward and backward
  // with |H|^2 = 1 / (1 + (tan(0.048 pi) / tan(0.04 pi))^4) = 0.33 of its amplitude; 0.4 allows the ends' transient
  // nothing (the check is on the middle of the run).
  constexpr double kPassedAmplitude = 0.4, kMinPassedAmplitude = 0.25;  // about 0.33 either way
  EXPECT_LT(y.col(0).head(kRun).segment(50, 100).cwiseAbs().maxCoeff(), kPassedAmplitude);
  EXPECT_GT(y.col(0).head(kRun).segment(50, 100).cwiseAbs().maxCoeff(), kMinPassedAmplitude);
}

}  // namespace
}  // namespace imualign
