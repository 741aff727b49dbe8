// `imualign run` writes results/angles.csv (IMU-only and optical knee angles per sample), the per-trial comparison
// in run.json, and the report's knee-angle table and figure; marker gaps leave the optical cells empty.
#include <fmt/format.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include <gtest/gtest.h>

#include "support/command.h"

namespace imualign {
namespace {

namespace fs = std::filesystem;
using testing::run_imualign;
using testing::TempDir;

/// The target for the IMU-only flexion angle (RMSE after removing a constant, 30 s trial).
constexpr double kFlexionRmseDeg = 2.0;
constexpr long kSamplesPerTrial = 3000;  // 30 s at 100 Hz
constexpr int kTrials = 18;
constexpr long kGapFirst = 1000, kGapLast = 1049;  // 0-based samples of T01 without any femur marker

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream s(line);
  std::string cell;
  while (std::getline(s, cell, ',')) cells.push_back(cell);
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

// Blanks the femur markers (F1..F3: the 9 columns after time_s) of samples [first, last] of a study marker CSV.
void blank_femur_markers(const fs::path& markers_csv, long first, long last) {
  std::ifstream in(markers_csv);
  std::string text, line;
  long row = -1;  // the header is row -1
  while (std::getline(in, line)) {
    if (row >= first && row <= last) {
      std::vector<std::string> cells = split(line);
      for (std::size_t c = 1; c <= 9; ++c) cells[c].clear();
      line = cells[0];
      for (std::size_t c = 1; c < cells.size(); ++c) line += "," + cells[c];
    }
    text += line + "\n";
    ++row;
  }
  in.close();
  std::ofstream(markers_csv) << text;
}

TEST(RunAngles, AnglesCsvRunJsonAndReport) {
  TempDir dir("angles");
  const fs::path study = dir.path() / "study";
  ASSERT_EQ(run_imualign(fmt::format("simulate '{}' --preset hinge --seed 4", study.string())).exit_code, 0);
  blank_femur_markers(study / "trials" / "T01" / "markers.csv", kGapFirst, kGapLast);
  const auto r = run_imualign(fmt::format("--quiet run '{}'", (study / "study.yaml").string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const fs::path results = study / "results";

  std::ifstream in(results / "angles.csv");
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  EXPECT_EQ(line,
            "trial,sample,time_s,flexion_deg,rotation_deg,adduction_deg,optical_flexion_deg,optical_rotation_deg,"
            "optical_adduction_deg");
  long rows = 0, t01_empty_optical = 0, finite_imu = 0;
  while (std::getline(in, line)) {
    const std::vector<std::string> c = split(line);
    ASSERT_EQ(c.size(), 9u) << line;
    EXPECT_TRUE(c[4].empty() && c[5].empty()) << "a hinge gives no rotation or adduction: " << line;
    finite_imu += c[3].empty() ? 0 : 1;
    const long sample = std::stol(c[1]);
    EXPECT_EQ(sample, rows % kSamplesPerTrial);
    if (c[0] == "T01" && sample >= kGapFirst && sample <= kGapLast) {
      const bool empty = c[6].empty() && c[7].empty() && c[8].empty();
      EXPECT_TRUE(empty) << "optical cells of a marker gap are empty, never a placeholder: " << line;
      t01_empty_optical += empty ? 1 : 0;
    } else {
      EXPECT_FALSE(c[6].empty()) << line;
      EXPECT_NO_THROW((void)std::stod(c[6])) << line;
    }
    ++rows;
  }
  EXPECT_EQ(rows, kTrials * kSamplesPerTrial);
  EXPECT_EQ(t01_empty_optical, kGapLast - kGapFirst + 1);
  EXPECT_GT(finite_imu, rows * 9 / 10);

  const nlohmann::json run = nlohmann::json::parse(testing::read_text(results / "run.json"));
  ASSERT_TRUE(run.contains("knee_angles"));
  ASSERT_EQ(run["knee_angles"].size(), static_cast<std::size_t>(kTrials));
  for (const auto& t : run["knee_angles"]) {
    ASSERT_TRUE(t["sign_corrected"]["rmse_deg"].is_number()) << t.dump();
    EXPECT_LT(t["sign_corrected"]["rmse_deg"].get<double>(), kFlexionRmseDeg) << t.dump();
    EXPECT_EQ(t["sign_agrees"].get<bool>(), t["as_produced"]["correlation"].get<double>() > 0.0) << t.dump();
  }
  EXPECT_EQ(run["knee_angles"][0]["as_produced"]["samples"].get<long>(),
            kSamplesPerTrial - (kGapLast - kGapFirst + 1));
  bool timed = false;
  for (const auto& s : run["timing"]) timed = timed || s["stage"] == "knee_angles";
  EXPECT_TRUE(timed);

  EXPECT_TRUE(fs::exists(results / "figures" / "knee_angles.svg"));
  const std::string html = testing::read_text(results / "report.html");
  EXPECT_NE(html.find("id=\"knee-angles\""), std::string::npos);
  EXPECT_NE(html.find("data-key=\"angles-rmse-corrected:T01\""), std::string::npos);
}

TEST(RunAngles, TheStageCanBeSwitchedOff) {
  TempDir dir("angles_off");
  const fs::path study = dir.path() / "study";
  ASSERT_EQ(run_imualign(fmt::format("simulate '{}' --preset hinge --seed 4", study.string())).exit_code, 0);
  std::string yaml = testing::read_text(study / "study.yaml");
  const std::string from = "pipeline: {}";
  ASSERT_NE(yaml.find(from), std::string::npos);
  yaml.replace(yaml.find(from), from.size(), "pipeline: {angles: {enabled: false}}");
  std::ofstream(study / "study.yaml") << yaml;
  const auto r = run_imualign(fmt::format("--quiet run '{}' --no-report", (study / "study.yaml").string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_FALSE(fs::exists(study / "results" / "angles.csv"));
  const nlohmann::json run = nlohmann::json::parse(testing::read_text(study / "results" / "run.json"));
  EXPECT_FALSE(run.contains("knee_angles"));
}

}  // namespace
}  // namespace imualign
