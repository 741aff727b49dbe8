// limits.on_implausible: gap turns an implausible sample into a gap that the models skip, counted in run.json:
// one 1000 rad/s gyroscope sample then moves no result by more than a sample's share, where accepting it moved
// err_deg by up to 47 degrees.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <sstream>

#include "support/command.h"
#include "support/matchers.h"
#include "support/study_copy.h"

namespace imualign {
namespace {

namespace fs = std::filesystem;

/// Largest change of err_deg from one dropped sample in a 500-sample window, degrees: the models are least-squares
/// fits over ~500 samples, so one sample less moves an axis by a small fraction of a degree (measured: < 0.05).
constexpr double kOneSampleEffectDeg = 0.5;

std::vector<double> err_deg_column(const std::string& csv) {
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  int column = 0;
  for (std::size_t at = 0; at < line.find("err_deg"); at = line.find(',', at) + 1) ++column;
  std::vector<double> values;
  while (std::getline(in, line)) {
    std::size_t at = 0;
    for (int c = 1; c < column; ++c) at = line.find(',', at) + 1;
    values.push_back(std::stod(line.substr(at, line.find(',', at) - at)));
  }
  return values;
}

TEST(Plausibility, GapPolicyDropsTheSampleAndCountsIt) {
  testing::TempDir clean("plausible-clean"), gapped("plausible-gap");
  for (const auto* d : {&clean, &gapped}) {
    testing::copy_sample_trials(d->path());
    testing::edit_file(d->path(), "study.yaml", [](std::string& t) { t = t.substr(0, t.find("  - id: T03")); });
  }
  testing::set_csv_field(gapped.path(), "trials/T01/imu_femur.csv", 900, 1, "1000");
  testing::replace_text(gapped.path(), "study.yaml", "trials:\n", "limits: {on_implausible: gap}\ntrials:\n");
  for (const auto* d : {&clean, &gapped}) {
    const auto r = testing::run_imualign("-q run '" + (d->path() / "study.yaml").string() + "' --no-report");
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  const auto run = nlohmann::json::parse(testing::read_text(gapped.path() / "results" / "run.json"));
  EXPECT_EQ(run["configuration"]["trials"][0]["implausible_imu_samples"], 1);
  EXPECT_EQ(run["configuration"]["trials"][1]["implausible_imu_samples"], 0);
  EXPECT_EQ(run["configuration"]["limits"]["on_implausible"], "gap");

  const auto a = err_deg_column(testing::read_text(clean.path() / "results" / "windows.csv"));
  const auto b = err_deg_column(testing::read_text(gapped.path() / "results" / "windows.csv"));
  ASSERT_EQ(a.size(), b.size());
  ASSERT_FALSE(a.empty());
  double largest = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) largest = std::max(largest, std::abs(a[i] - b[i]));
  EXPECT_LT(largest, kOneSampleEffectDeg);
  EXPECT_THAT(testing::read_text(gapped.path() / "results" / "run.json"),
              ::testing::HasSubstr("1 of 500 frames without a valid gyroscope sample"));
}

}  // namespace
}  // namespace imualign
