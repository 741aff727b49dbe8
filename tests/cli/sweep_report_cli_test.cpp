// `imualign report SWEEP_OUT` writes the sweep report; `imualign stats SWEEP_OUT/sweep.csv` refuses a sweep table
// (the paper's plan would mix its cells) and points to `report`; a broken sweep.json is exit 2 naming the file.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "report/sweep_fixture.h"
#include "support/command.h"

namespace imualign {
namespace {
namespace fs = std::filesystem;
using imualign::testing::run_imualign;

class SweepReportCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("imualign-sweep-report-cli-" + std::to_string(::getpid()) + "-" +
                                         ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(root_);
    const std::string err = imualign::testing::run_tiny_sweep(root_);
    ASSERT_TRUE(err.empty()) << err;
  }
  void TearDown() override { fs::remove_all(root_); }
  fs::path out() const { return root_ / "out"; }
  fs::path root_;
};

TEST_F(SweepReportCliTest, ReportWritesTheSweepReport) {
  const auto r = run_imualign("report '" + out().string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("sweep report:"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("largest effect: knee.femur_frontal_offset_deg"), std::string::npos) << r.out;
  for (const char* f : {"sweep-report.html", "sweep-summary.md", "sweep-effects.csv"})
    EXPECT_TRUE(fs::is_regular_file(out() / f)) << f;
  EXPECT_FALSE(fs::exists(out() / "report.html")) << "not the study report";
  // The table itself may be named instead of its folder.
  EXPECT_EQ(run_imualign("--quiet report '" + (out() / "sweep.csv").string() + "'").exit_code, 0);
}

TEST_F(SweepReportCliTest, StatsRefusesASweepTableAndPointsToReport) {
  const auto r = run_imualign("stats '" + (out() / "sweep.csv").string() + "'");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("sweep.csv:1: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("sweep table"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("imualign report " + out().string()), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out() / "stats.csv"));
}

TEST_F(SweepReportCliTest, BrokenSweepJsonIsExitTwoNamingTheFile) {
  std::ofstream(out() / "sweep.json", std::ios::trunc) << "{\n  \"format\": \"imualign-sweep-output/1\",\n  oops\n}\n";
  const auto r = run_imualign("report '" + out().string() + "'");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("sweep.json:3: not valid JSON"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out() / "sweep-report.html"));
}

}  // namespace
}  // namespace imualign
