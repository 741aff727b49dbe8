// Trial ids and free text in the tables imualign writes survive its own readers: windows.csv written by
// windows_csv() is read back by parse_windows_table() with the same ids, whatever commas, quotes or line breaks
// they hold (RFC 4180 quoting on both sides).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "imualign/core/error.h"
#include "imualign/io/tables/results_writer.h"
#include "imualign/io/tables/windows_table.h"

namespace imualign {
namespace {

using ::testing::HasSubstr;

const std::vector<std::string> kTrickyIds = {"T01",
                                             "knee,left",
                                             "say \"hi\"",
                                             "two\nlines",
                                             "cr\r\nlf",
                                             " padded ",
                                             "Kn\xC3\xA9"
                                             "e \xE2\x82\xAC",
                                             ",\",\n"};

PipelineResult result_with_ids(const std::vector<std::string>& ids) {
  PipelineResult result;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    WindowRecord r;
    r.trial_index = i;
    r.trial.id = ids[i];
    r.window = static_cast<int>(i) + 1;
    r.error.axis_in_anat = Eigen::Vector3d::UnitX();
    r.error.err_deg = 1.5 + static_cast<double>(i);
    r.error.frontal_deg = 0.5;
    r.axis_in_sensor = Eigen::Vector3d::UnitY();
    r.converged = true;
    r.termination = i % 2 ? "stopped: \"tolerance\", after 3 steps\nsecond line" : "converged";
    result.windows.push_back(r);
  }
  return result;
}

TEST(TextTables, WindowsCsvRoundTripsTrickyTrialIds) {
  const std::string text = windows_csv(result_with_ids(kTrickyIds));
  const stats::WindowsTable table = parse_windows_table(text, "windows.csv");
  ASSERT_EQ(table.rows.size(), kTrickyIds.size());
  long expected_line = 2;
  for (std::size_t i = 0; i < kTrickyIds.size(); ++i) {
    EXPECT_EQ(table.rows[i].trial, kTrickyIds[i]) << "row " << i;
    EXPECT_EQ(table.rows[i].window, static_cast<int>(i) + 1);
    EXPECT_EQ(table.rows[i].err_deg, 1.5 + static_cast<double>(i));
    EXPECT_EQ(table.rows[i].line, expected_line) << "row " << i;
    // Every quoted line break in the id and in the termination text moves the next row down a line.
    for (char c : kTrickyIds[i]) expected_line += c == '\n';
    expected_line += 1 + (i % 2);
  }
}

TEST(TextTables, WindowsTableRejectsInvalidUtf8AtItsLine) {
  std::string text = windows_csv(result_with_ids({"T01", "T02"}));
  text.replace(text.rfind("T02"), 3,
               "T\xFF"
               "2");
  try {
    parse_windows_table(text, "windows.csv");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 3);
    EXPECT_THAT(e.message(), HasSubstr("invalid UTF-8 byte 0xFF"));
  }
}

TEST(TextTables, WindowsTableNamesAnUnterminatedQuote) {
  // Row 2 (T03) starts on line 5: row 1's termination text holds a quoted line break.
  std::string text = windows_csv(result_with_ids({"T01", "T02", "T03"}));
  text.replace(text.rfind("T03"), 3, "\"T03");
  try {
    parse_windows_table(text, "windows.csv");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 5);
    EXPECT_THAT(e.message(), HasSubstr("unterminated quoted field"));
  }
}

}  // namespace
}  // namespace imualign
