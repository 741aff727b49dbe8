// `imualign estimate` on two real Xsens walking recordings of the thigh and shank (../shared/real-data; skipped
// when absent), and on bad input. What can be checked without truth: windows without motion carry no axis, the
// models' low-pass narrows the spread of the per-window axes (the skin-wobble failure of the IMU-only issue), active
// windows leave the standing out and narrow it again, Eq. (3) on the IMU-only relative orientation agrees with
// Eq. (2), and the sign ambiguity of straight gait is reported rather than hidden.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <stdexcept>

#include "support/command.h"
#include "support/real_data.h"
#include "support/study_copy.h"

namespace imualign {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

constexpr const char* kThigh = "xsens/gaittoolbox-neura-sparse/S02-Trial-Walk-1-000_00B40C3C.txt";
constexpr const char* kShank = "xsens/gaittoolbox-neura-sparse/S02-Trial-Walk-1-000_00B40C35.txt";

/// The target for the consensus spread on gait windows (median angle of the windows to the consensus,
/// 4 Hz low-pass). Met by Eq. (3) on the IMU-only relative orientation with active windows of 200 samples
/// (measured femur 4.3 deg, tibia 3.3 deg over 4 windows), asserted as the target itself.
constexpr double kGaitSpreadTargetDeg = 5.0;
/// Eq. (2) alone does not meet it on this recording (measured femur 7.5 deg, tibia 4.6 deg over the same 4 active
/// windows; 11.0 and 14.9 deg over consecutive ones): the bound achieved, with about 1.5 deg of margin.
constexpr double kEq2GaitSpreadDeg = 9.0;
/// Eq. (2)'s and Eq. (3)'s consensus femur axes: measured 6.0 deg apart (the knee in gait is not a pure hinge, and
/// the two residuals weigh its off-axis motion differently); bound with 2 deg of margin.
constexpr double kEq2Eq3AgreementDeg = 8.0;

const nlohmann::json& model_of(const nlohmann::json& estimate, const std::string& name) {
  for (const auto& m : estimate["models"])
    if (m["model"] == name) return m;
  throw std::runtime_error("estimate.json has no model " + name);
}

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
  const auto raw = run_estimate(thigh, shank, dir.path() / "raw", "--windows consecutive --window-length 200");
  const auto low =
      run_estimate(thigh, shank, dir.path() / "low", "--windows consecutive --window-length 200 --lowpass-hz 4");
  EXPECT_EQ(raw["samples"], 2503);
  EXPECT_EQ(raw["windows"], 12);  // 2503 samples in windows of 200
  // The recording starts and ends standing: those windows have no axis, not a placeholder.
  EXPECT_GE(low["windows_without_motion"].get<int>(), 4);
  const auto rows = testing::split_csv_rows(testing::read_text(dir.path() / "low" / "windows.csv"));
  ASSERT_GE(rows.size(), 13u);
  ASSERT_EQ(rows[0][0], "model");
  ASSERT_EQ(rows[0][16], "trust");
  int still = 0;
  for (std::size_t r = 1; r < rows.size(); ++r) {
    if (rows[r][0] != "hinge_norm") continue;
    EXPECT_THAT(rows[r][16], ::testing::AnyOf("ok", "weak_excitation", "model_mismatch", "ambiguous", "no_motion"));
    if (rows[r][3] == "0") {
      ++still;
      EXPECT_EQ(rows[r][16], "no_motion") << "window " << r;
      for (std::size_t c = 5; c <= 10; ++c) {
        EXPECT_EQ(rows[r][c], "") << "window " << r;
      }
    }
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

  // Active windows (the default) leave out the standing at both ends and the slow steps around it.
  const auto active = run_estimate(thigh, shank, dir.path() / "active", "--window-length 200 --lowpass-hz 4");
  EXPECT_EQ(active["window_selection"], "active");
  EXPECT_EQ(active["windows_without_motion"], 0);
  ASSERT_GE(active["windows"].get<int>(), 3);
  const auto& eq2 = model_of(active, "hinge_norm");
  const auto& eq3 = model_of(active, "hinge_rotation");
  ASSERT_FALSE(eq2["femur"].is_null());
  ASSERT_FALSE(eq3["femur"].is_null());
  EXPECT_LT(eq2["femur"]["median_angle_to_consensus_deg"].get<double>(),
            low["femur"]["median_angle_to_consensus_deg"].get<double>());
  EXPECT_LT(eq2["femur"]["median_angle_to_consensus_deg"].get<double>(), kEq2GaitSpreadDeg);
  EXPECT_LT(eq2["tibia"]["median_angle_to_consensus_deg"].get<double>(), kEq2GaitSpreadDeg);
  EXPECT_LT(eq3["femur"]["median_angle_to_consensus_deg"].get<double>(), kGaitSpreadTargetDeg);
  EXPECT_LT(eq3["tibia"]["median_angle_to_consensus_deg"].get<double>(), kGaitSpreadTargetDeg);
  EXPECT_LT(eq3["agreement_with_hinge_norm_deg"]["femur"].get<double>(), kEq2Eq3AgreementDeg);
  // The trust thresholds, calibrated on the phantom, call every gait window model_mismatch (residual 100-400
  // times what the low-passed gyroscope noise alone gives: the knee in gait is no pure hinge, and the skin moves):
  // the consensus falls back to the identifiable windows, and says so.
  EXPECT_FALSE(eq2["femur"]["trusted"].get<bool>());
  EXPECT_EQ(eq2["femur"]["windows_ok"], 0);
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
