// `imualign run` on marker-free studies: the sample study's IMUs with the specimen and markers left out, and the
// real Xsens walking recordings of thigh and shank (../shared/real-data; skipped when absent). What a marker-free
// run must give: axes without errors, consensus.csv, angles.csv with the IMU-only flexion, no statistics computed on
// placeholders (stats.json says why), and a report that says there is no truth.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include <fstream>

#include "support/command.h"
#include "support/real_data.h"
#include "support/study_copy.h"

namespace imualign {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing::run_imualign;

/// The target for a consensus axis's spread over gait windows (median angle of the windows to it) with the
/// models' 4 Hz low-pass: <= 5 deg. On this 25 s recording (4 active windows of 200 samples, selected on the
/// low-passed rates) Eq. (3) on the IMU-only relative orientation meets it (measured femur 2.37 deg), asserted as
/// the target itself; Eq. (2) does not (measured 7.47 deg, docs/imu-only.md): the bound achieved, 1.5 deg of margin.
constexpr double kEq3FemurSpreadDeg = 5.0;
constexpr double kEq2FemurSpreadDeg = 9.0;

// Every occurrence of `from` in `s` replaced by `to`.
void replace_all(std::string& s, const std::string& from, const std::string& to) {
  for (std::size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size()))
    s.replace(at, from.size(), to);
}

// The sample study without its specimen and markers: a marker-free study of the same IMU recordings.
void make_marker_free(const fs::path& dir) {
  testing::edit_file(dir, "study.yaml", [](std::string& s) {
    replace_all(s, "specimen: specimen.yaml\n", "");
    replace_all(s, ", markers: mm}", "}");
    for (int trial = 1; trial <= 18; ++trial)
      replace_all(s, fmt::format("    markers: trials/T{:02d}/markers.csv\n", trial), "");
  });
}

std::vector<std::vector<std::string>> csv_of(const fs::path& path) {
  return testing::split_csv_rows(testing::read_text(path));
}

TEST(RunMarkerFree, SampleStudyWithoutMarkers) {
  testing::TempDir dir("marker-free");
  testing::copy_sample_trials(dir.path());
  make_marker_free(dir.path());
  const auto check = run_imualign(fmt::format("check '{}'", (dir.path() / "study.yaml").string()));
  ASSERT_EQ(check.exit_code, 0) << check.err;
  EXPECT_THAT(check.out, HasSubstr("marker-free study"));
  const auto r = run_imualign(fmt::format("-q run '{}'", (dir.path() / "study.yaml").string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const fs::path out = dir.path() / "results";
  for (const char* f : {"windows.csv", "consensus.csv", "angles.csv", "run.json", "stats.json", "report.html",
                        "summary.md"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  for (const char* f : {"stats.csv", "descriptives.csv", "alignment.csv"}) EXPECT_FALSE(fs::exists(out / f)) << f;

  // windows.csv: no error in any row; an axis in the sensor frame wherever the window moved.
  const auto rows = csv_of(out / "windows.csv");
  ASSERT_GT(rows.size(), 1u);
  const auto& h = rows[0];
  const auto col = [&](const char* name) {
    return static_cast<std::size_t>(std::find(h.begin(), h.end(), name) - h.begin());
  };
  int with_axis = 0;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i][col("err_deg")], "") << "line " << i + 1;
    EXPECT_EQ(rows[i][col("x")], "") << "line " << i + 1;
    with_axis += rows[i][col("sensor_x")].empty() ? 0 : 1;
  }
  EXPECT_GT(with_axis, static_cast<int>(rows.size()) / 2);

  const auto consensus = csv_of(out / "consensus.csv");
  EXPECT_EQ(consensus[0][0], "trial");
  EXPECT_EQ(consensus.size(), 1u + 18u * 3u * 2u);  // trials x models x (femur, tibia)

  const auto run = nlohmann::json::parse(testing::read_text(out / "run.json"));
  EXPECT_EQ(run["truth"], false);
  EXPECT_EQ(run["configuration"]["optical"], false);
  EXPECT_TRUE(run["configuration"]["side"].is_null());
  EXPECT_EQ(run["imu_only"].size(), 18u);
  const auto stats = nlohmann::json::parse(testing::read_text(out / "stats.json"));
  EXPECT_EQ(stats["skipped"], true);
  EXPECT_THAT(stats["reason"].get<std::string>(), HasSubstr("no truth available"));
  const std::string summary = testing::read_text(out / "summary.md");
  EXPECT_THAT(summary, HasSubstr("No truth available"));
  EXPECT_THAT(summary, HasSubstr("Consensus axes per trial"));
  EXPECT_THAT(summary, ::testing::Not(HasSubstr("Kruskal")));
}

TEST(RunMarkerFree, RealWalkingRecordingsAsAStudy) {
  IMUALIGN_REAL_DATA_OR_SKIP(thigh, "xsens/gaittoolbox-neura-sparse/S02-Trial-Walk-1-000_00B40C3C.txt");
  IMUALIGN_REAL_DATA_OR_SKIP(shank, "xsens/gaittoolbox-neura-sparse/S02-Trial-Walk-1-000_00B40C35.txt");
  testing::TempDir dir("marker-free-walk");
  std::ofstream(dir.path() / "study.yaml") << fmt::format(
      "format: imualign-study/1\n"
      "name: neura-walk\n"
      "sample_rate_hz: 100\n"
      "units: {{gyroscope: rad/s, accelerometer: m/s^2}}\n"
      "windows: {{length: 200, select: active}}\n"
      "models: [hinge_norm, hinge_rotation, two_axes]\n"
      "pipeline: {{models: {{lowpass_hz: 4}}}}\n"
      "trials:\n"
      "  - {{id: W1, plane: mixed, excitation: mixed, rom_deg: 60, imu_femur: '{}', imu_tibia: '{}'}}\n",
      thigh.string(), shank.string());
  const auto check = run_imualign(fmt::format("check '{}'", (dir.path() / "study.yaml").string()));
  ASSERT_EQ(check.exit_code, 0) << check.err;
  EXPECT_THAT(check.out, HasSubstr("4 active windows found in 1 trials"));
  const auto r = run_imualign(fmt::format("-q run '{}'", (dir.path() / "study.yaml").string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto consensus = csv_of(dir.path() / "results/consensus.csv");
  double eq2 = -1, eq3 = -1;
  for (std::size_t i = 1; i < consensus.size(); ++i) {
    if (consensus[i][2] != "femur_flexion") continue;
    if (consensus[i][1] == "hinge_norm") eq2 = std::stod(consensus[i][9]);
    if (consensus[i][1] == "hinge_rotation") eq3 = std::stod(consensus[i][9]);
  }
  EXPECT_GE(eq2, 0.0);
  EXPECT_LT(eq2, kEq2FemurSpreadDeg);
  EXPECT_GE(eq3, 0.0);
  EXPECT_LT(eq3, kEq3FemurSpreadDeg);
  // One row per input sample in angles.csv (2503 samples of the common span).
  EXPECT_EQ(csv_of(dir.path() / "results/angles.csv").size(), 1u + 2503u);
  auto run = nlohmann::json::parse(testing::read_text(dir.path() / "results/run.json"));
  EXPECT_EQ(run["imu_only"][0]["tibia_sign"], 1);
  EXPECT_EQ(run["imu_only"][0]["tibia_sign_rule"], "one-sided range");
  // The signs can be given for recordings the rules cannot decide.
  testing::replace_text(dir.path(), "study.yaml", "pipeline: {models: {lowpass_hz: 4}}",
                        "pipeline: {models: {lowpass_hz: 4}, angles: {tibia_sign: -1, flexion_sign: 1}}");
  ASSERT_EQ(run_imualign(fmt::format("-q run '{}'", (dir.path() / "study.yaml").string())).exit_code, 0);
  run = nlohmann::json::parse(testing::read_text(dir.path() / "results/run.json"));
  EXPECT_EQ(run["imu_only"][0]["tibia_sign"], -1);
  EXPECT_EQ(run["imu_only"][0]["tibia_sign_rule"], "given");
  EXPECT_EQ(run["imu_only"][0]["flexion_sign"], 1);
}

}  // namespace
}  // namespace imualign
