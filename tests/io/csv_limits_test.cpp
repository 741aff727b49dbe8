// The CSV reader's bounds (header width, line length, memory of ignored columns), its UTF-8 check, and the one
// RFC 4180 field writer / record reader shared by every text table.
#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "imualign/core/error.h"
#include "imualign/io/csv.h"

namespace imualign {
namespace {

using ::testing::HasSubstr;

CsvHeaderPlan all(CsvColumn kind) {
  return [kind](const std::vector<std::string>& header) { return std::vector<CsvColumn>(header.size(), kind); };
}

InputError parse_error(const std::string& text, const CsvHeaderPlan& plan) {
  try {
    parse_csv(text, "t.csv", plan);
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "t.csv");
    return e;
  }
  ADD_FAILURE() << "no error";
  return InputError("no error");
}

// A header 100,000 columns wide (0.7 MB) is rejected by its width before anything is stored per column; the
// reader used to allocate rows x columns doubles first (2.4 GB for such a file).
TEST(CsvLimits, VeryWideHeaderIsRejectedByItsWidth) {
  std::string text = "time_s";
  for (int c = 0; c < 100000; ++c) text += fmt::format(",c{}", c);
  text += "\n";
  for (int r = 0; r < 10; ++r) text += "0" + std::string(100000, ',') + "\n";
  bool plan_called = false;
  const InputError e = parse_error(text, [&](const std::vector<std::string>& header) {
    plan_called = true;
    return std::vector<CsvColumn>(header.size(), CsvColumn::ignore);
  });
  EXPECT_FALSE(plan_called);
  EXPECT_EQ(e.line(), 1);
  EXPECT_EQ(e.message(), fmt::format("header has 100001 columns, more than the {} a table may have", kMaxCsvColumns));
}

TEST(CsvLimits, HeaderAtTheWidthLimitIsRead) {
  std::string text = "c0";
  for (std::size_t c = 1; c < kMaxCsvColumns; ++c) text += fmt::format(",c{}", c);
  text += "\n1" + std::string(kMaxCsvColumns - 1, ',') + "\n";
  const CsvTable t = parse_csv(text, "t.csv", [](const std::vector<std::string>& header) {
    std::vector<CsvColumn> kinds(header.size(), CsvColumn::ignore);
    kinds[0] = CsvColumn::number;
    return kinds;
  });
  EXPECT_EQ(t.cols(), kMaxCsvColumns);
  EXPECT_EQ(t.values.size(), 1u);
  EXPECT_EQ(t.at(0, 0), 1.0);
}

TEST(CsvLimits, OverlongLineIsRejected) {
  const std::string text = "a,b\n1,2\n1," + std::string(kMaxCsvLineBytes, '2') + "\n";
  const InputError e = parse_error(text, all(CsvColumn::number));
  EXPECT_EQ(e.line(), 3);
  EXPECT_THAT(e.message(), HasSubstr(fmt::format("more than the {} bytes", kMaxCsvLineBytes)));
  const InputError h = parse_error(std::string(kMaxCsvLineBytes + 1, 'a') + "\n", all(CsvColumn::number));
  EXPECT_EQ(h.line(), 1);
  EXPECT_THAT(h.message(), HasSubstr("header line is"));
}

TEST(CsvLimits, StoresOnlyColumnsThatAreRead) {
  const CsvTable t = parse_csv("a,x1,x2,b,x3\n1,p,q,2,r\n3,,,4,\n", "t.csv", [](const std::vector<std::string>&) {
    return std::vector<CsvColumn>{CsvColumn::number, CsvColumn::ignore, CsvColumn::ignore, CsvColumn::number,
                                  CsvColumn::ignore};
  });
  ASSERT_EQ(t.rows, 2u);
  EXPECT_EQ(t.stored, 2u);
  EXPECT_EQ(t.values.size(), 4u);  // rows x used columns, not rows x 5
  EXPECT_EQ(t.at(0, 0), 1.0);
  EXPECT_EQ(t.at(0, 3), 2.0);
  EXPECT_EQ(t.at(1, 3), 4.0);
  EXPECT_TRUE(std::isnan(t.at(0, 2)));
  EXPECT_TRUE(std::isnan(t.at(1, 4)));
}

TEST(CsvLimits, ManyBlankLinesDoNotReserveMemoryPerColumn) {
  // 1 MB of line ends after a 1,000-column header: the reader reserves at most the file's size, not
  // 1M lines x 1,000 columns x 8 bytes = 8 GB.
  std::string text = "c0";
  for (int c = 1; c < 1000; ++c) text += fmt::format(",c{}", c);
  text += "\n" + std::string(1 << 20, '\n');
  const CsvTable t = parse_csv(text, "t.csv", all(CsvColumn::number));
  EXPECT_EQ(t.rows, 0u);
  EXPECT_LE(t.values.capacity() * sizeof(double), text.size() + 1000 * sizeof(double));
}

TEST(CsvLimits, InvalidUtf8NamesTheLine) {
  InputError e = parse_error(
      "time_s,l\xFF"
      "abel\n1,x\n",
      all(CsvColumn::ignore));
  EXPECT_EQ(e.line(), 1);
  EXPECT_THAT(e.message(), HasSubstr("invalid UTF-8 byte 0xFF"));
  // In a text field of an ignored column too.
  e = parse_error("time_s,label\n1,left\n2,r\xC3ght\n", [](const std::vector<std::string>&) {
    return std::vector<CsvColumn>{CsvColumn::number, CsvColumn::ignore};
  });
  EXPECT_EQ(e.line(), 3);
  EXPECT_THAT(e.message(), HasSubstr("invalid UTF-8 byte 0xC3"));
}

// RFC 4180: what csv_field writes, read_csv_record reads back, whatever the text holds.
TEST(CsvText, FieldsRoundTripThroughRecords) {
  const std::vector<std::string> fields = {"plain",
                                           "a,b",
                                           "say \"hi\"",
                                           "two\nlines",
                                           "cr\r\nlf",
                                           "",
                                           " padded ",
                                           "\"",
                                           ",",
                                           "Kn\xC3\xA9"
                                           "e"};
  std::string text;
  for (std::size_t i = 0; i < fields.size(); ++i) text += (i ? "," : "") + csv_field(fields[i]);
  text += "\nnext,row\n";
  std::size_t pos = 0;
  long line = 1;
  EXPECT_EQ(read_csv_record(text, pos, line, "t.csv"), fields);
  EXPECT_EQ(line, 4);  // the record spans lines 1-3 (two quoted line breaks)
  EXPECT_EQ(read_csv_record(text, pos, line, "t.csv"), (std::vector<std::string>{"next", "row"}));
  EXPECT_EQ(pos, text.size());
  EXPECT_EQ(line, 5);
}

TEST(CsvText, QuotesOnlyWhereNeeded) {
  EXPECT_EQ(csv_field("T01"), "T01");
  EXPECT_EQ(csv_field("a,b"), "\"a,b\"");
  EXPECT_EQ(csv_field("a\"b"), "\"a\"\"b\"");
  EXPECT_EQ(csv_field("a\nb"), "\"a\nb\"");
  EXPECT_EQ(csv_field("a\rb"), "\"a\rb\"");
}

TEST(CsvText, UnquotedFieldsAreTrimmedAndCrlfEndsARecord) {
  std::size_t pos = 0;
  long line = 1;
  EXPECT_EQ(read_csv_record(" a , \"b\" ,c\r\nd", pos, line, "t.csv"), (std::vector<std::string>{"a", "b", "c"}));
  EXPECT_EQ(read_csv_record(" a , \"b\" ,c\r\nd", pos, line, "t.csv"), (std::vector<std::string>{"d"}));
}

TEST(CsvText, MalformedQuotingNamesTheLine) {
  std::size_t pos = 0;
  long line = 7;
  try {
    read_csv_record("a,\"open\nstill open", pos, line, "t.csv");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 7);
    EXPECT_THAT(e.message(), HasSubstr("unterminated quoted field"));
  }
  pos = 0;
  line = 2;
  try {
    read_csv_record("\"closed\"junk,b\n", pos, line, "t.csv");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 2);
    EXPECT_THAT(e.message(), HasSubstr("after the closing quote"));
  }
}

}  // namespace
}  // namespace imualign
