// The report's CSV reader (parse_text_csv) reads what imualign's writers write, RFC 4180 quoting included:
// trial ids with commas, quotes and line breaks, in windows.csv and alignment.csv.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "imualign/core/error.h"
#include "imualign/io/tables/results_writer.h"
#include "imualign/report/results_tables.h"

namespace imualign::report {
namespace {

using ::testing::HasSubstr;

const std::vector<std::string> kTrickyIds = {"T01", "knee,left", "say \"hi\"", "two\nlines", " padded ", ",\",\n"};

TEST(ResultsTablesText, WindowsAndAlignmentRoundTripTrickyIds) {
  PipelineResult result;
  for (std::size_t i = 0; i < kTrickyIds.size(); ++i) {
    WindowRecord r;
    r.trial.id = kTrickyIds[i];
    r.window = 1;
    r.error.axis_in_anat = Eigen::Vector3d::UnitX();
    r.axis_in_sensor = Eigen::Vector3d::UnitZ();
    r.termination = "a, \"b\"\nc";
    result.windows.push_back(r);
    AlignmentRecord a;
    a.label = kTrickyIds[i];
    result.alignments.push_back(a);
  }
  const TextTable windows = parse_text_csv(windows_csv(result), "windows.csv");
  const TextTable alignment = parse_text_csv(alignment_csv(result), "alignment.csv");
  ASSERT_EQ(windows.rows.size(), kTrickyIds.size());
  ASSERT_EQ(alignment.rows.size(), kTrickyIds.size());
  const int trial = windows.column("trial");
  const int termination = windows.column("termination");
  const int label = alignment.column("trial");
  ASSERT_GE(trial, 0);
  ASSERT_GE(label, 0);
  long line = 2;
  for (std::size_t i = 0; i < kTrickyIds.size(); ++i) {
    EXPECT_EQ(windows.rows[i][static_cast<std::size_t>(trial)], kTrickyIds[i]);
    EXPECT_EQ(windows.rows[i][static_cast<std::size_t>(termination)], "a, \"b\"\nc");
    EXPECT_EQ(alignment.rows[i][static_cast<std::size_t>(label)], kTrickyIds[i]);
    EXPECT_EQ(windows.line(i), line);
    for (char c : kTrickyIds[i]) line += c == '\n';
    line += 2;  // the row's own line end and the one in its termination text
  }
}

TEST(ResultsTablesText, InvalidUtf8AndBrokenQuotesNameTheLine) {
  try {
    parse_text_csv("a,b\n1,2\n3,\xC3(\n", "t.csv");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 3);
    EXPECT_THAT(e.message(), HasSubstr("invalid UTF-8"));
  }
  try {
    parse_text_csv("a,b\n1,2\n3,\"open\n4,5\n", "t.csv");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 3);
    EXPECT_THAT(e.message(), HasSubstr("unterminated"));
  }
}

}  // namespace
}  // namespace imualign::report
