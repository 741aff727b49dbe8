// `imualign estimate` on two real Xsens walking recordings of the thigh and shank (../shared/real-data; skipped
// when absent), and on bad input. What can be checked without truth: windows without motion carry no axis, the
// models' low-pass narrows the spread of the per-window axes (the skin-wobble failure of the IMU-only issue), active
// windows leave the standing out and narrow it again, Eq. (3) on the IMU-only relative orientation agrees with
// Eq. (2), and the sign ambiguity of straight gait is reported rather than hidden.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "support/command.h"
#include "support/real_data.h"
#include "support/study_copy.h"
#include "support/xsens_export.h"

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
/// Eq. (2)'s and the two-axes model's consensus femur axes on the IMU-only relative orientation: measured 2.0 deg
/// apart; bound with 2 deg of margin.
constexpr double kEq2TwoAxesAgreementDeg = 4.0;
/// Eq. (3)'s femur axis is further from Eq. (2)'s (measured 17.7 deg; its tibia axis 3.5 deg): the knee in gait is no
/// pure hinge and the two residuals weigh its off-axis motion differently. The bound achieved, with 2.3 deg margin.
constexpr double kEq2Eq3FemurAgreementDeg = 20.0;
/// Walking from standing: the flexion relative to the standing first sample stays above about -5 deg (measured
/// p1 -4.1 deg) and its swing peaks reach 60-75 deg (measured p99 68.4 deg); bounds a walking knee keeps.
constexpr double kMinWalkingFlexionDeg = -10.0;
constexpr double kSwingPeakMinDeg = 50.0, kSwingPeakMaxDeg = 90.0;
/// Swing peaks (flexion above 40 deg) come once per stride: 1.3-1.5 s apart here, one 2.9 s gap around a turn.
constexpr double kSwingLevelDeg = 40.0, kMinStrideS = 0.8, kMaxStrideGapS = 3.5;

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
  // Straight gait turns the knee about a horizontal axis only: the off-axis residuals cannot tell the tibia axis's
  // sign (within 10 %), the knee's one-sided range can.
  EXPECT_FALSE(low["tibia_sign_ambiguous"].get<bool>());
  EXPECT_EQ(low["tibia_sign_rule"], "one-sided range");
  EXPECT_EQ(low["tibia_sign"], 1);
  // Windows of 400 put the residuals 10.8 % apart, past the 10 % margin, for the mirrored knee: residuals so close
  // are no evidence against the one-sided range, which keeps the sign.
  const auto long_windows =
      run_estimate(thigh, shank, dir.path() / "long", "--windows consecutive --window-length 400 --lowpass-hz 4");
  EXPECT_EQ(long_windows["tibia_sign"], 1);
  EXPECT_EQ(long_windows["tibia_sign_rule"], "one-sided range");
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
  EXPECT_LT(eq3["agreement_with_hinge_norm_deg"]["femur"].get<double>(), kEq2Eq3FemurAgreementDeg);
  EXPECT_LT(model_of(active, "two_axes")["agreement_with_hinge_norm_deg"]["femur"].get<double>(),
            kEq2TwoAxesAgreementDeg);
  // The flexion of a walking knee: one-sided from standing, a swing peak per stride.
  const auto flexion_rows = testing::split_csv_rows(testing::read_text(dir.path() / "active" / "angles.csv"));
  ASSERT_EQ(flexion_rows[0][1], "time_s");
  ASSERT_EQ(flexion_rows[0][2], "flexion_deg");
  std::vector<double> time_s, flexion;
  for (std::size_t r = 1; r < flexion_rows.size(); ++r) {
    if (flexion_rows[r][2].empty()) continue;
    time_s.push_back(std::stod(flexion_rows[r][1]));
    flexion.push_back(std::stod(flexion_rows[r][2]));
  }
  std::vector<double> sorted = flexion;
  std::sort(sorted.begin(), sorted.end());
  ASSERT_GT(sorted.size(), 2000u);
  EXPECT_GT(sorted[sorted.size() / 100], kMinWalkingFlexionDeg);
  EXPECT_GT(sorted[sorted.size() * 99 / 100], kSwingPeakMinDeg);
  EXPECT_LT(sorted.back(), kSwingPeakMaxDeg);
  std::vector<double> peak_times;
  for (std::size_t i = 0; i < flexion.size();) {
    if (flexion[i] <= kSwingLevelDeg) {
      ++i;
      continue;
    }
    std::size_t j = i, top = i;
    for (; j < flexion.size() && flexion[j] > kSwingLevelDeg; ++j) top = flexion[j] > flexion[top] ? j : top;
    peak_times.push_back(time_s[top]);
    i = j;
  }
  ASSERT_GE(peak_times.size(), 4u);
  for (std::size_t k = 1; k < peak_times.size(); ++k) {
    EXPECT_GT(peak_times[k] - peak_times[k - 1], kMinStrideS);
    EXPECT_LT(peak_times[k] - peak_times[k - 1], kMaxStrideGapS);
  }
  // The trust thresholds, calibrated on the phantom, call every gait window model_mismatch (residual 100-400
  // times what the low-passed gyroscope noise alone gives: the knee in gait is no pure hinge, and the skin moves):
  // the consensus falls back to the identifiable windows, and says so.
  EXPECT_FALSE(eq2["femur"]["trusted"].get<bool>());
  EXPECT_EQ(eq2["femur"]["windows_ok"], 0);
}

TEST(Estimate, XsensFilesThatStartAtDifferentPacketsArePairedByPacketCounter) {
  // A phantom trial's two IMUs as Xsens exports, the femur's starting 37 packets earlier (other motion) and the
  // counter wrapping inside: paired by PacketCounter, the windows are those of the study CSVs themselves.
  testing::TempDir dir("estimate-pairing");
  testing::copy_sample_trials(dir.path() / "study");
  const fs::path trial = dir.path() / "study" / "trials" / "T01";
  testing::write_xsens_export(trial / "imu_femur.csv", trial / "femur.txt", 65500, 37);
  testing::write_xsens_export(trial / "imu_tibia.csv", trial / "tibia.txt", 65500);
  run_estimate(trial / "imu_femur.csv", trial / "imu_tibia.csv", dir.path() / "csv", "--windows consecutive");
  const auto r = testing::run_imualign("estimate '" + (trial / "femur.txt").string() + "' '" +
                                       (trial / "tibia.txt").string() + "' -o '" + (dir.path() / "xsens").string() +
                                       "' --windows consecutive");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("paired by PacketCounter from PacketCounter = 65500: 3000 common samples; femur file "
                               "drops 37 + 0, tibia file 0 + 0 samples"));
  EXPECT_EQ(testing::read_text(dir.path() / "xsens" / "windows.csv"),
            testing::read_text(dir.path() / "csv" / "windows.csv"));
  const auto estimate = nlohmann::json::parse(testing::read_text(dir.path() / "xsens" / "estimate.json"));
  EXPECT_EQ(estimate["pairing"]["rule"], "sample counter");
  EXPECT_EQ(estimate["pairing"]["femur_first_sample"], 37);
  EXPECT_EQ(estimate["pairing"]["tibia_first_sample"], 0);
  // Files that share no packet are refused, and nothing is written.
  testing::write_xsens_export(trial / "imu_tibia.csv", trial / "tibia.txt", 20000);
  const auto refused = testing::run_imualign("-q estimate '" + (trial / "femur.txt").string() + "' '" +
                                             (trial / "tibia.txt").string() + "' -o '" +
                                             (dir.path() / "none").string() + "'");
  EXPECT_EQ(refused.exit_code, 2);
  EXPECT_THAT(refused.err, HasSubstr("no sample in common"));
  EXPECT_FALSE(fs::exists(dir.path() / "none"));
}

TEST(Estimate, AValueNoMotionImuRecordsIsAnErrorOrWithImplausibleGapACountedGap) {
  testing::TempDir dir("estimate-limits");
  testing::copy_sample_trials(dir.path() / "study");
  const fs::path trial = dir.path() / "study" / "trials" / "T01";
  // Sample 101 of the tibia file turns at 1000 rad/s (57,000 deg/s): a corrupt value.
  testing::edit_file(trial, "imu_tibia.csv", [](std::string& t) {
    std::size_t row = 0;
    for (int line = 0; line < 101; ++line) row = t.find('\n', row) + 1;  // the header and 100 samples
    const std::size_t gyr_x = t.find(',', row) + 1;
    t.replace(gyr_x, t.find(',', gyr_x) - gyr_x, "1000");
  });
  const std::string args = "estimate '" + (trial / "imu_femur.csv").string() + "' '" +
                           (trial / "imu_tibia.csv").string() + "' -o '" + (dir.path() / "out").string() +
                           "' --windows consecutive";
  auto r = testing::run_imualign("-q " + args);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("imu_tibia.csv"));
  EXPECT_THAT(r.err, HasSubstr("sample 101 of 3000: angular rate 1000 rad/s is outside the plausible range"));
  EXPECT_FALSE(fs::exists(dir.path() / "out"));
  r = testing::run_imualign(args + " --implausible gap");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("0 femur and 1 tibia samples outside the physical limits read as gaps"));
  const auto estimate = nlohmann::json::parse(testing::read_text(dir.path() / "out" / "estimate.json"));
  EXPECT_EQ(estimate["implausible"]["tibia_samples"], 1);
  EXPECT_EQ(estimate["implausible"]["on_implausible"], "gap");
}

// A 1e150 gyroscope value on one line of a study IMU CSV (its square does not overflow, so nothing downstream
// would notice): exit 2 with the file and the line, before any output. The error used to name the sample only.
TEST(Estimate, AHugeGyroscopeValueIsAnErrorNamingFileAndLine) {
  testing::TempDir dir("estimate-huge");
  testing::copy_sample_trials(dir.path() / "study");
  const fs::path trial = dir.path() / "study" / "trials" / "T01";
  // Line 501 (the header is line 1) is sample 500: its gyr_y becomes 1e150 rad/s.
  testing::edit_file(trial, "imu_femur.csv", [](std::string& t) {
    std::size_t row = 0;
    for (int line = 1; line < 501; ++line) row = t.find('\n', row) + 1;
    const std::size_t gyr_x = t.find(',', row) + 1, gyr_y = t.find(',', gyr_x) + 1;
    t.replace(gyr_y, t.find(',', gyr_y) - gyr_y, "1e150");
  });
  const std::string femur = (trial / "imu_femur.csv").string();
  const auto r = testing::run_imualign("-q estimate '" + femur + "' '" + (trial / "imu_tibia.csv").string() +
                                       "' -o '" + (dir.path() / "out").string() + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("imualign: error: " + femur +
                               ":501: sample 500 of 3000: angular rate 1e+150 rad/s is outside the plausible range"));
  EXPECT_FALSE(fs::exists(dir.path() / "out"));
}

// Rewrites a study IMU CSV (time_s, gyr_x..z, acc_x..z) cell by cell, each column group times its factor.
void rescale_imu_csv(std::string& t, double time_factor, double gyr_factor, double acc_factor) {
  std::istringstream in(t);
  std::string line, out;
  std::getline(in, line);
  out = line + "\n";
  while (std::getline(in, line)) {
    std::istringstream cells(line);
    std::string cell;
    for (int c = 0; std::getline(cells, cell, ','); ++c) {
      const double factor = c == 0 ? time_factor : c <= 3 ? gyr_factor : acc_factor;
      out += (c ? "," : "") + (factor == 1.0 ? cell : fmt::format("{:.9g}", std::stod(cell) * factor));
    }
    out += "\n";
  }
  t = out;
}

TEST(Estimate, AnAccelerometerInAnotherUnitIsAnError) {
  testing::TempDir dir("estimate-gravity");
  testing::copy_sample_trials(dir.path() / "study");
  const fs::path trial = dir.path() / "study" / "trials" / "T01";
  // The femur file's accelerometer columns in g (the study CSV declares m/s^2): median |a| about 1.
  testing::edit_file(trial, "imu_femur.csv", [](std::string& t) { rescale_imu_csv(t, 1.0, 1.0, 1.0 / 9.80665); });
  const auto r = testing::run_imualign("-q estimate '" + (trial / "imu_femur.csv").string() + "' '" +
                                       (trial / "imu_tibia.csv").string() + "' -o '" + (dir.path() / "out").string() +
                                       "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("imu_femur.csv"));
  EXPECT_THAT(r.err, HasSubstr("the median |acceleration| over the recording is 0.999 m/s^2, expected about gravity"));
  EXPECT_FALSE(fs::exists(dir.path() / "out"));
}

TEST(Estimate, AGyroscopeInALargerUnitIsAnError) {
  testing::TempDir dir("estimate-gyro-unit");
  testing::copy_sample_trials(dir.path() / "study");
  const fs::path trial = dir.path() / "study" / "trials" / "T01";
  // The same motion three times slower (every sample 0.03 s apart, the rates a third), so that at 57.3 times
  // (deg/s declared rad/s) the tibia gyroscope stays inside the 4000 deg/s range: peak 1.9 / 3 * 57.3 = 36 rad/s.
  const double slower = 3.0;
  for (const char* file : {"imu_femur.csv", "imu_tibia.csv"})
    testing::edit_file(trial, file, [&](std::string& t) { rescale_imu_csv(t, slower, 1.0 / slower, 1.0); });
  const std::string args = "-q estimate '" + (trial / "imu_femur.csv").string() + "' '" +
                           (trial / "imu_tibia.csv").string() + "' -o '" + (dir.path() / "out").string() +
                           "' --windows consecutive";
  // Slowed, in the right unit: accepted.
  auto r = testing::run_imualign(args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  fs::remove_all(dir.path() / "out");
  testing::edit_file(trial, "imu_tibia.csv", [](std::string& t) { rescale_imu_csv(t, 1.0, 57.29577951308232, 1.0); });
  r = testing::run_imualign(args);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("imu_tibia.csv"));
  EXPECT_THAT(r.err, HasSubstr("turned by the gyroscope, gravity's direction misses where the accelerometer finds it"));
  EXPECT_THAT(r.err, HasSubstr("deg/s read as rad/s is 57.3 times too large"));
  EXPECT_FALSE(fs::exists(dir.path() / "out"));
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
