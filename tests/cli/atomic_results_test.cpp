// The results folder is replaced whole or not at all: a failure injected at every stage of `imualign run` and at
// every step of the swap leaves the previous results byte-identical and no staging folder behind; a run that
// succeeds (also on the fallback path without RENAME_EXCHANGE) replaces every file, report included.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <stdlib.h>

#include "support/command.h"
#include "support/matchers.h"
#include "support/study_copy.h"

namespace imualign {
namespace {

namespace fs = std::filesystem;

class AtomicResultsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    testing::copy_sample_trials(dir_.path());
    // Two trials keep each run short; the swap does not depend on the size of the study.
    testing::edit_file(dir_.path(), "study.yaml", [](std::string& t) { t = t.substr(0, t.find("  - id: T03")); });
    const auto r = run("", "");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    previous_ = testing::snapshot_tree(dir_.path());
    ASSERT_TRUE(fs::exists(dir_.path() / "results" / "report.html"));
    // A changed study: every table and the report of the next run differ from the previous ones.
    testing::replace_text(dir_.path(), "study.yaml", "count: 4", "count: 3");
    previous_ = testing::snapshot_tree(dir_.path());
  }

  testing::CommandResult run(const std::string& faults, const std::string& extra) {
    if (faults.empty()) ::unsetenv("IMUALIGN_FAULT_INJECTION");
    else ::setenv("IMUALIGN_FAULT_INJECTION", faults.c_str(), 1);
    auto r = testing::run_imualign("-q run '" + (dir_.path() / "study.yaml").string() + "' " + extra);
    ::unsetenv("IMUALIGN_FAULT_INJECTION");
    return r;
  }

  testing::TempDir dir_{"atomic-results"};
  std::vector<std::string> previous_;
};

TEST_F(AtomicResultsTest, EveryInjectedFailureLeavesThePreviousResults) {
  for (const char* point : {"pipeline", "tables", "statistics", "report", "commit", "commit.exchange",
                            "commit.no_exchange,commit.aside", "commit.no_exchange,commit.fallback"}) {
    SCOPED_TRACE(point);
    const auto r = run(point, "");
    EXPECT_EQ(r.exit_code, 3) << r.err;
    EXPECT_THAT(r.err, ::testing::StartsWith("imualign: error: "));
    EXPECT_EQ(testing::snapshot_tree(dir_.path()), previous_) << "previous results changed or a staging folder was left";
  }
}

TEST_F(AtomicResultsTest, ASuccessfulRunReplacesEveryFile) {
  int count = 3;
  for (const char* faults : {"", "commit.no_exchange"}) {  // the exchange, then the rename-aside fallback
    SCOPED_TRACE(faults);
    testing::replace_text(dir_.path(), "study.yaml", "count: " + std::to_string(count),
                          "count: " + std::to_string(count - 1));
    --count;
    const auto old_windows = testing::read_text(dir_.path() / "results" / "windows.csv");
    const auto old_report = testing::read_text(dir_.path() / "results" / "report.html");
    const auto r = run(faults, "");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(testing::read_text(dir_.path() / "results" / "windows.csv"), old_windows);
    EXPECT_NE(testing::read_text(dir_.path() / "results" / "report.html"), old_report);
    for (const auto& e : fs::directory_iterator(dir_.path()))
      EXPECT_NE(e.path().filename().string().front(), '.') << "left behind: " << e.path();
  }
}

TEST_F(AtomicResultsTest, NoReportRunLeavesNoStaleReport) {
  const auto r = run("", "--no-report");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir_.path() / "results" / "windows.csv"));
  EXPECT_FALSE(fs::exists(dir_.path() / "results" / "report.html")) << "a report of the previous run would not match";
}

TEST(RunAnywhere, WorksFromAnotherFolderWithoutConfigFiles) {
  // The binary needs no file beside it: run from a folder with no config/, with IMUALIGN_CONFIG_DIR unset.
  testing::TempDir dir("run-anywhere");
  testing::copy_sample_trials(dir.path() / "study");
  testing::edit_file(dir.path() / "study", "study.yaml", [](std::string& t) { t = t.substr(0, t.find("  - id: T02")); });
  const fs::path cwd = fs::current_path();
  fs::current_path(dir.path());
  ::unsetenv("IMUALIGN_CONFIG_DIR");
  const auto r = testing::run_imualign("-q run study/study.yaml -o elsewhere/results");
  fs::current_path(cwd);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string html = testing::read_text(dir.path() / "elsewhere" / "results" / "report.html");
  EXPECT_THAT(html, ::testing::HasSubstr("built-in config/paper-values.yaml"));
  EXPECT_EQ(html.find(dir.path().string()), std::string::npos) << "an absolute path of this machine in the report";
}

}  // namespace
}  // namespace imualign
