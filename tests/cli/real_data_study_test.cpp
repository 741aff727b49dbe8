// The study of docs/examples/real-data: a Vicon C3D and two Xsens exports of other labs, read in place, resampled
// onto the IMU clock, tracked and run end to end; and the data-driven sync refusing two recordings that do not
// share their motion. Skips when ../shared/real-data is absent.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>

#include "support/command.h"
#include "support/real_data.h"
#include "support/study_copy.h"

namespace imualign {
namespace {

namespace fs = std::filesystem;

constexpr double kImuRateHz = 100.0;
constexpr double kC3dRateHz = 250.0;
/// Median RMS of the rigid fit of a skin-marker cluster to its frame-500 shape: walking deforms thigh and shank
/// clusters by a few millimetres; more would mean markers mixed up or units wrong.
constexpr double kMaxMedianFitMm = 5.0;

/// IMU samples i (time i / 100 s) whose instant lies within a run of C3D frames where all `names` are seen: the
/// tracked samples after resampling, counted from the converted C3D independently of the study reader.
int tracked_imu_samples(const std::vector<std::vector<std::string>>& rows, const std::vector<std::string>& names,
                        int imu_samples) {
  std::vector<std::size_t> columns;
  for (const std::string& n : names)
    columns.push_back(static_cast<std::size_t>(std::find(rows[0].begin(), rows[0].end(), n + "_x") - rows[0].begin()));
  const auto seen = [&](long frame) {
    if (frame < 0 || frame + 1 >= static_cast<long>(rows.size())) return false;
    for (std::size_t c : columns)
      if (rows[static_cast<std::size_t>(frame) + 1][c].empty()) return false;
    return true;
  };
  int tracked = 0;
  for (int i = 0; i < imu_samples; ++i) {
    const double u = i / kImuRateHz * kC3dRateHz;  // frame position, from frame 0
    const long a = static_cast<long>(std::floor(u + 1e-9));
    const bool on_frame = std::abs(u - std::round(u)) < 1e-6;
    tracked += on_frame ? seen(std::lround(u)) : (seen(a) && seen(a + 1));
  }
  return tracked;
}

TEST(RealDataStudy, ALabC3dAndXsensExportsRunEndToEnd) {
  IMUALIGN_REAL_DATA_OR_SKIP(c3d, "c3d/opensim/walking2.c3d");
  IMUALIGN_REAL_DATA_OR_SKIP(thigh, "xsens/gaittoolbox-neura-sparse/S02-Trial-Walk-1-000_00B40C3C.txt");
  IMUALIGN_REAL_DATA_OR_SKIP(shank, "xsens/gaittoolbox-neura-sparse/S02-Trial-Walk-1-000_00B40C35.txt");
  testing::TempDir tmp("real-study");
  const fs::path study = tmp.path() / "study";
  const std::string script = std::string(IMUALIGN_SOURCE_DIR) + "/docs/examples/real-data/make-study.sh";
  const std::string make = "'" + script + "' '" + testing::real_data_dir()->string() + "' '" + study.string() + "' '" +
                           testing::imualign_binary() + "' > /dev/null";
  ASSERT_EQ(std::system(make.c_str()), 0) << make;

  const auto check = testing::run_imualign("check '" + (study / "study.yaml").string() + "'");
  ASSERT_EQ(check.exit_code, 0) << check.err;
  EXPECT_THAT(check.out, ::testing::HasSubstr("(c3d): 250 Hz, 5.00 s, 6 cluster markers of 44 labels, units mm"));
  EXPECT_THAT(check.out, ::testing::HasSubstr("(xsens): 100 Hz, 25.03 s, sensor 00B40C3C: gyr, acc"));

  const auto run = testing::run_imualign("-q run '" + (study / "study.yaml").string() + "' --no-report");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const auto windows = testing::split_csv_rows(testing::read_text(study / "results" / "windows.csv"));
  EXPECT_EQ(windows.size(), 1u + 4u);  // one window x (2 hinge models + two_axes' two axes)

  // Tracked samples match the C3D's own gaps, counted from the converted file.
  const auto converted = testing::run_imualign("-q convert '" + c3d.string() + "' '" +
                                               (tmp.path() / "markers.csv").string() + "'");
  ASSERT_EQ(converted.exit_code, 0) << converted.err;
  const auto rows = testing::split_csv_rows(testing::read_text(tmp.path() / "markers.csv"));
  const auto run_json = nlohmann::json::parse(testing::read_text(study / "results" / "run.json"));
  const auto& tracking = run_json["tracking"][0];
  const int samples = tracking["samples"].get<int>();
  EXPECT_EQ(samples, 2503);  // the Xsens files' packets 27626-30128
  EXPECT_EQ(samples - tracking["invalid_frames_femur"].get<int>(),
            tracked_imu_samples(rows, {"RTH1", "RTH2", "RTH3"}, samples));
  EXPECT_EQ(samples - tracking["invalid_frames_tibia"].get<int>(),
            tracked_imu_samples(rows, {"RTB1", "RTB2", "RTB3"}, samples));
  EXPECT_LT(tracking["median_fit_rms_femur_mm"].get<double>(), kMaxMedianFitMm);
  EXPECT_LT(tracking["median_fit_rms_tibia_mm"].get<double>(), kMaxMedianFitMm);
  EXPECT_EQ(run_json["configuration"]["trials"][0]["sync"]["mode"], "offset");

  // The two recordings are of different people: an estimated clock offset is refused, not made up.
  testing::replace_text(study, "study.yaml", "sync: {offset_s: 0}", "sync: estimate");
  const auto estimate = testing::run_imualign("-q check '" + (study / "study.yaml").string() + "'");
  EXPECT_EQ(estimate.exit_code, 2);
  EXPECT_THAT(estimate.err, ::testing::HasSubstr("trial T01: sync: estimate: the correlation peak"));
  EXPECT_THAT(estimate.err, ::testing::HasSubstr("do not show the same motion"));
}

}  // namespace
}  // namespace imualign
