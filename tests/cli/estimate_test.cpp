// `imualign estimate` on two real Xsens walking recordings of the thigh and shank (../shared/real-data; skipped
// when absent), and on bad input. What can be checked without truth: windows without motion carry no axis, the
// models' low-pass narrows the spread of the per-window axes (the skin-wobble failure of the IMU-only issue), and
// the sign ambiguity of straight gait is reported rather than hidden.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "support/command.h"
#include "support/real_data.h"
#include "support/study_copy.h"

namespace imualign {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

constexpr const char* kThigh = "xsens/gaittoolbox-neura-sparse/S02-Trial-Walk-1-000_00B40C3C.txt";
constexpr const char* kShank = "xsens/gaittoolbox-neura-sparse/S02-Trial-Walk-1-000_00B40C35.txt";

nlohmann::json run_estimate(const fs::path& thigh, const fs::path& shank, const fs::path& out,
                            const std::string& options) {
  const auto r = testing::run_imualign("-q estimate '" + thigh.string() + "' '" + shank.string() + "' -o '" +
                                       out.string() + "' " + options);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return nlohmann::json::parse(testing::read_text(out / "estimate.json"));
}

TEST(Estimate, RealWalkingRecordingsOfThighAndShank) {
  IMUALIGN_REAL_DATA_OR_SKIP(thigh, kThigh);
  IMUALIGN_REAL_DATA_OR_SKIP(shank, kShank);
  testing::TempDir dir("estimate");
  const auto raw = run_estimate(thigh, shank, dir.path() / "raw", "--window-length 200");
  const auto low = run_estimate(thigh, shank, dir.path() / "low", "--window-length 200 --lowpass-hz 4");
  EXPECT_EQ(raw["samples"], 2503);
  EXPECT_EQ(raw["windows"], 12);  // 2503 samples in windows of 200
  // The recording starts and ends standing: those windows have no axis, not a placeholder.
  EXPECT_GE(low["windows_without_motion"].get<int>(), 4);
  const auto rows = testing::split_csv_rows(testing::read_text(dir.path() / "low" / "windows.csv"));
  ASSERT_EQ(rows.size(), 13u);
  int still = 0;
  for (std::size_t r = 1; r < rows.size(); ++r)
    if (rows[r][2] == "0") {
      ++still;
      for (std::size_t c = 4; c <= 9; ++c) EXPECT_EQ(rows[r][c], "") << "window " << r;
    }
  EXPECT_EQ(still, low["windows_without_motion"].get<int>());
  // The 4 Hz low-pass of the models' gyroscopes halves the spread of the femur axes (measured 21.3 -> 11.0 deg
  // median angle to the consensus); the target of <= 5 deg is not reached on this recording.
  EXPECT_LT(low["femur"]["median_angle_to_consensus_deg"].get<double>(),
            0.75 * raw["femur"]["median_angle_to_consensus_deg"].get<double>());
  // Straight gait turns the knee about a horizontal axis only: the tibia axis's sign is not determined, and said.
  EXPECT_TRUE(low["tibia_sign_ambiguous"].get<bool>());
  const auto angles = testing::split_csv_rows(testing::read_text(dir.path() / "low" / "angles.csv"));
  EXPECT_EQ(angles.size(), 1u + 2503u);
}

TEST(Estimate, BadInputIsRefusedAndNothingWritten) {
  testing::TempDir dir("estimate");
  testing::copy_sample_trials(dir.path() / "study");
  const fs::path femur = dir.path() / "study" / "trials" / "T01" / "imu_femur.csv";
  const fs::path markers = dir.path() / "study" / "trials" / "T01" / "markers.csv";
  auto r = testing::run_imualign("-q estimate '" + femur.string() + "' '" + markers.string() + "' -o '" +
                                 (dir.path() / "out").string() + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("markers.csv:1: wrong IMU header"));
  EXPECT_FALSE(fs::exists(dir.path() / "out"));
  // An output folder that estimate did not write is not replaced.
  r = testing::run_imualign("-q estimate '" + femur.string() + "' '" + femur.string() + "' -o '" +
                            (dir.path() / "study").string() + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("imualign estimate did not write"));
  r = testing::run_imualign("-q estimate '" + femur.string() + "' '" + femur.string() + "' -o '" +
                            (dir.path() / "out").string() + "' --lowpass-hz 80");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("lowpass_hz must be 0 (off) or below fs/2"));
  EXPECT_FALSE(fs::exists(dir.path() / "out"));
}

}  // namespace
}  // namespace imualign
