#include "imualign/pipeline/window_selection.h"

#include <gtest/gtest.h>

#include <stdexcept>

namespace imualign {
namespace {

// Rates that move (1 rad/s on both bones) in [begin, end) and rest (0.01 rad/s) elsewhere.
Series3 rate_with_motion(int n, int begin, int end) {
  Series3 w = Series3::Constant(n, 3, 0.01 / std::sqrt(3.0));
  for (int i = begin; i < end; ++i) w.row(i) << 1.0, 0.0, 0.0;
  return w;
}

TEST(ActiveWindows, PlacedOnlyWhereBothBonesMove) {
  // Rest 0-299, motion 300-1499, rest 1500-1999.
  const Series3 w = rate_with_motion(2000, 300, 1500);
  ActiveWindowOptions o;
  o.length = 400;
  o.min_active_fraction = 1.0;
  EXPECT_EQ(select_active_windows(w, w, o), (std::vector<int>{300, 700, 1100}));
  // 80 %: a window may start 80 samples before the motion.
  o.min_active_fraction = 0.8;
  EXPECT_EQ(select_active_windows(w, w, o), (std::vector<int>{220, 620, 1020}));
}

TEST(ActiveWindows, BothBonesMustMove) {
  const Series3 moving = rate_with_motion(1000, 0, 1000);
  const Series3 still = rate_with_motion(1000, 0, 0);
  ActiveWindowOptions o;
  o.length = 200;
  EXPECT_TRUE(select_active_windows(moving, still, o).empty());
  EXPECT_TRUE(select_active_windows(still, moving, o).empty());
  EXPECT_EQ(select_active_windows(moving, moving, o).size(), 5u);
}

TEST(ActiveWindows, GapAndCountAreHonoured) {
  const Series3 w = rate_with_motion(1000, 0, 1000);
  ActiveWindowOptions o;
  o.length = 100;
  o.min_gap = 50;
  EXPECT_EQ(select_active_windows(w, w, o), (std::vector<int>{0, 150, 300, 450, 600, 750, 900}));
  o.max_count = 2;
  EXPECT_EQ(select_active_windows(w, w, o), (std::vector<int>{0, 150}));
}

TEST(ActiveWindows, GapsInTheRecordingAreNotActive) {
  Series3 w = rate_with_motion(600, 0, 600);
  for (int i = 100; i < 200; ++i) w.row(i).setConstant(std::nan(""));
  ActiveWindowOptions o;
  o.length = 100;
  o.min_active_fraction = 1.0;
  EXPECT_EQ(select_active_windows(w, w, o), (std::vector<int>{0, 200, 300, 400, 500}));
}

TEST(ActiveWindows, ShortRecordingHasNone) {
  const Series3 w = rate_with_motion(99, 0, 99);
  ActiveWindowOptions o;
  o.length = 100;
  EXPECT_TRUE(select_active_windows(w, w, o).empty());
}

TEST(ActiveWindows, InvalidOptionsAndInputsAreRefused) {
  const Series3 w = rate_with_motion(100, 0, 100);
  ActiveWindowOptions o;
  o.min_active_fraction = 0.0;
  EXPECT_THROW(select_active_windows(w, w, o), std::invalid_argument);
  o = {};
  o.min_rate_rad_s = -1.0;
  EXPECT_THROW(select_active_windows(w, w, o), std::invalid_argument);
  o = {};
  o.min_gap = -1;
  EXPECT_THROW(select_active_windows(w, w, o), std::invalid_argument);
  EXPECT_THROW(select_active_windows(w, rate_with_motion(99, 0, 99), ActiveWindowOptions{}), std::invalid_argument);
}

}  // namespace
}  // namespace imualign
