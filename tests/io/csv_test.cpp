#include "imualign/io/csv.h"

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

}  // namespace
}  // namespace imualign
