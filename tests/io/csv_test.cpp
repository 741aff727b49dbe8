#include "imualign/io/tables/csv.h"

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "imualign/core/error.h"
#include "io/study_fixture.h"
#include "support/matchers.h"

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
  ADD_FAILURE() << "no error for:\n" << text;
  return InputError("no error");
}

TEST(Csv, ParsesHeaderAndRows) {
  const CsvTable t = parse_csv("a,b , c\n1,2.5,-3e-2\n+4, 5 ,6\n", "t.csv", all(CsvColumn::number));
  EXPECT_EQ(t.header, (std::vector<std::string>{"a", "b", "c"}));
  ASSERT_EQ(t.rows, 2u);
  EXPECT_EQ(t.at(0, 1), 2.5);
  EXPECT_EQ(t.at(0, 2), -0.03);
  EXPECT_EQ(t.at(1, 0), 4.0);
  EXPECT_EQ(t.at(1, 1), 5.0);
  EXPECT_EQ(t.column("c"), 2);
  EXPECT_EQ(t.column("d"), -1);
  EXPECT_EQ(CsvTable::line_of_row(0), 2);
}

TEST(Csv, AcceptsCrLfByteOrderMarkAndTrailingBlankLines) {
  const CsvTable t = parse_csv("\xEF\xBB\xBFx,y\r\n1,2\r\n3,4\r\n\r\n\n", "t.csv", all(CsvColumn::number));
  EXPECT_EQ(t.header, (std::vector<std::string>{"x", "y"}));
  ASSERT_EQ(t.rows, 2u);
  EXPECT_EQ(t.at(1, 1), 4.0);
}

TEST(Csv, LastRowWithoutNewline) {
  const CsvTable t = parse_csv("x\n1\n2", "t.csv", all(CsvColumn::number));
  ASSERT_EQ(t.rows, 2u);
  EXPECT_EQ(t.at(1, 0), 2.0);
}

TEST(Csv, HeaderOnlyHasNoRows) {
  EXPECT_EQ(parse_csv("x,y\n", "t.csv", all(CsvColumn::number)).rows, 0u);
}

TEST(Csv, EmptyFileIsAnError) {
  const InputError e = parse_error("", all(CsvColumn::number));
  EXPECT_EQ(e.line(), 1);
  EXPECT_THAT(e.message(), HasSubstr("empty header line"));
}

TEST(Csv, BlankLineBetweenRowsIsAnError) {
  const InputError e = parse_error("x\n1\n\n2\n", all(CsvColumn::number));
  EXPECT_EQ(e.line(), 3);
  EXPECT_THAT(e.message(), HasSubstr("blank line between data rows"));
}

// Found auditing parse_csv for tests/fuzz/fuzz_csv: the reader sized its table as (lines x header columns)
// before reading a row, so a 200 kB file of a 100001-column header and 100000 newlines asked for 1e10 doubles
// (80 GB) and threw std::bad_alloc instead of reporting the file. A table holds no more cells than the file bytes.
// (Such a header is now refused by the column cap; 4000 columns, under the cap, over 100000 lines still asks the
// old sizing for 3.2 GB.)
TEST(Csv, WideHeaderOverManyLinesIsAnInputErrorNotAnAllocation) {
  constexpr std::size_t kColumns = 3999;
  const std::string wide = std::string(kColumns, ',') + "\n" + std::string(100000, '\n') + "1\n";
  const InputError e0 = parse_error(wide, all(CsvColumn::number_or_gap));
  EXPECT_EQ(e0.line(), 2);
  EXPECT_THAT(e0.message(), HasSubstr("blank line between data rows"));
}

TEST(Csv, HundredThousandColumnHeaderIsRefusedAtLineOne) {
  constexpr std::size_t kColumns = 100000;
  const std::string text = std::string(kColumns, ',') + "\n" + std::string(kColumns, '\n') + "1\n";
  const InputError e = parse_error(text, all(CsvColumn::number_or_gap));
  EXPECT_EQ(e.line(), 1);
  EXPECT_THAT(e.message(), HasSubstr("more than the 4096 a table may have"));
}

TEST(Csv, WrongFieldCountNamesTheLine) {
  InputError e = parse_error("a,b,c\n1,2,3\n1,2\n", all(CsvColumn::number));
  EXPECT_EQ(e.line(), 3);
  EXPECT_THAT(e.message(), HasSubstr("expected 3 comma-separated fields (as in the header), found 2"));
  e = parse_error("a,b,c\n1,2,3,4,5\n", all(CsvColumn::number));
  EXPECT_EQ(e.line(), 2);
  EXPECT_THAT(e.message(), HasSubstr("found 5"));
}

TEST(Csv, GapsOnlyWhereAllowed) {
  const CsvTable t = parse_csv("a,b\n1,\n2,NaN\n3,nan\n4, \n", "t.csv", [](const std::vector<std::string>&) {
    return std::vector<CsvColumn>{CsvColumn::number, CsvColumn::number_or_gap};
  });
  ASSERT_EQ(t.rows, 4u);
  for (std::size_t r = 0; r < 4; ++r) EXPECT_TRUE(std::isnan(t.at(r, 1))) << r;
  InputError e = parse_error("a,b\n1,2\n,3\n", all(CsvColumn::number));
  EXPECT_EQ(e.line(), 3);
  EXPECT_THAT(e.message(), HasSubstr("column 'a': expected a number, found an empty field (gaps are not allowed"));
  e = parse_error("a,b\n1,NaN\n", all(CsvColumn::number));
  EXPECT_EQ(e.line(), 2);
  EXPECT_THAT(e.message(), HasSubstr("column 'b': expected a number, found NaN"));
}

TEST(Csv, NonFiniteAndMalformedNumbers) {
  InputError e = parse_error("a\n1\n-inf\n", all(CsvColumn::number_or_gap));
  EXPECT_EQ(e.line(), 3);
  EXPECT_THAT(e.message(), HasSubstr("column 'a': expected a finite number, found '-inf'"));
  e = parse_error("a\n1e999\n", all(CsvColumn::number));
  EXPECT_THAT(e.message(), HasSubstr("number out of range: '1e999'"));
  for (const char* bad : {"1.2.3", "abc", "5x", "--1", "0x10", "+-1", "1 2"}) {
    e = parse_error(fmt::format("a,b\n{},0\n", bad), all(CsvColumn::number));
    EXPECT_EQ(e.line(), 2) << bad;
    EXPECT_THAT(e.message(), HasSubstr("expected a number")) << bad;
  }
}

TEST(Csv, IgnoredColumnsAreNotParsed) {
  const CsvTable t = parse_csv("a,label,b\n1,left knee,2\n3,,4\n", "t.csv", [](const std::vector<std::string>&) {
    return std::vector<CsvColumn>{CsvColumn::number, CsvColumn::ignore, CsvColumn::number};
  });
  ASSERT_EQ(t.rows, 2u);
  EXPECT_TRUE(std::isnan(t.at(0, 1)));
  EXPECT_EQ(t.at(1, 2), 4.0);
}

TEST(Csv, HeaderPlanMayRejectTheHeader) {
  const InputError e = parse_error("a,b\n1,2\n", [](const std::vector<std::string>& header) -> std::vector<CsvColumn> {
    throw InputError("t.csv", 1, "wrong header " + header[0]);
  });
  EXPECT_EQ(e.line(), 1);
  EXPECT_EQ(e.message(), "wrong header a");
}

// Throughput sanity (correctness only; speed is measured in bench/csv_reader_bench.cpp): a large table of
// random values printed in shortest round-trip form reads back bit-exactly.
TEST(Csv, LargeTableReadsBackExactly) {
  testing::SeededRng rng(20211);
  constexpr int kRows = 50000;
  constexpr int kCols = 7;
  std::vector<double> expected;
  expected.reserve(kRows * kCols);
  std::string text = "time_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n";
  for (int r = 0; r < kRows; ++r) {
    for (int c = 0; c < kCols; ++c) {
      const double v = c == 0 ? r / 100.0 : rng.normal(3.0) * std::pow(10.0, rng.uniform(-6.0, 3.0));
      expected.push_back(v);
      text += c == 0 ? fmt::format("{}", v) : fmt::format(",{}", v);
    }
    text += '\n';
  }
  const CsvTable t = parse_csv(text, "big.csv", all(CsvColumn::number));
  ASSERT_EQ(t.rows, static_cast<std::size_t>(kRows));
  ASSERT_EQ(t.values.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) ASSERT_EQ(t.values[i], expected[i]) << "value " << i;
}

TEST(Csv, ReadCsvFromFileAndMissingFile) {
  testing::TempDir dir;
  testing::write_text(dir.path() / "x.csv", "a\n1\n2\n");
  const CsvTable t = read_csv(dir.path() / "x.csv", all(CsvColumn::number), "shown.csv");
  EXPECT_EQ(t.file, "shown.csv");
  EXPECT_EQ(t.rows, 2u);
  try {
    read_csv(dir.path() / "y.csv", all(CsvColumn::number), "y.csv");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "y.csv");
    EXPECT_THAT(e.message(), HasSubstr("file not found"));
  }
  try {
    read_csv(dir.path(), all(CsvColumn::number), "dir");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.message(), HasSubstr("is a directory"));
  }
}

// ---- bounds (header width, line length, memory of ignored columns), UTF-8, and the RFC 4180 field
// writer / record reader shared by every text table ----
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
