// `imualign simulate --duration-s --trials`: a partial or long phantom study, whose trials are those of the whole
// study (same seed, same bytes), and the options' bad values.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "support/command.h"
#include "support/study_copy.h"

namespace imualign {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

TEST(SimulateOptions, SelectedTrialsOfAnyLengthEqualThoseOfTheWholeStudy) {
  testing::TempDir dir("simulate-options");
  const auto whole = testing::run_imualign("-q simulate '" + (dir.path() / "whole").string() + "' --seed 3");
  ASSERT_EQ(whole.exit_code, 0) << whole.err;
  const auto some = testing::run_imualign("-q simulate '" + (dir.path() / "some").string() +
                                          "' --seed 3 --trials T05,T02");
  ASSERT_EQ(some.exit_code, 0) << some.err;
  EXPECT_TRUE(fs::exists(dir.path() / "some" / "trials" / "T02"));
  EXPECT_TRUE(fs::exists(dir.path() / "some" / "trials" / "T05"));
  EXPECT_FALSE(fs::exists(dir.path() / "some" / "trials" / "T01"));
  for (const char* file : {"T02/imu_femur.csv", "T05/markers.csv"})
    EXPECT_EQ(testing::read_text(dir.path() / "some" / "trials" / file),
              testing::read_text(dir.path() / "whole" / "trials" / file))
        << file;
  EXPECT_EQ(testing::read_text(dir.path() / "some" / "specimen.yaml"),
            testing::read_text(dir.path() / "whole" / "specimen.yaml"));

  const auto longer = testing::run_imualign("-q simulate '" + (dir.path() / "long").string() +
                                            "' --seed 3 --trials T01 --duration-s 45");
  ASSERT_EQ(longer.exit_code, 0) << longer.err;
  const auto rows = testing::split_csv_rows(testing::read_text(dir.path() / "long" / "trials" / "T01" / "imu_tibia.csv"));
  EXPECT_EQ(rows.size(), 1u + 4500u);  // 45 s at 100 Hz
  const auto run = testing::run_imualign("-q run '" + (dir.path() / "long" / "study.yaml").string() + "' --no-report");
  EXPECT_EQ(run.exit_code, 0) << run.err;
}

TEST(SimulateOptions, BadValuesAreRefusedAndNothingIsWritten) {
  testing::TempDir dir("simulate-options");
  const fs::path out = dir.path() / "out";
  auto r = testing::run_imualign("-q simulate '" + out.string() + "' --trials T01,T19");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("--trials: no trial 'T19' in the design of preset paper (T01 to T18)"));
  r = testing::run_imualign("-q simulate '" + out.string() + "' --duration-s 15");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("--duration-s: 15 s gives 1500 samples at 100 Hz; the preset's windows need 2000"));
  r = testing::run_imualign("-q simulate '" + out.string() + "' --duration-s 4000");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("--duration-s"));
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace imualign
