#include "imualign/formats/text_lines.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "input_error_matchers.h"
#include "support/utf16.h"

namespace imualign::text {
namespace {

std::vector<std::string> all_lines(std::string_view s) {
  LineReader r(s, "f.txt");
  std::vector<std::string> out;
  Line line;
  while (r.next(line)) out.emplace_back(line.text);
  return out;
}

TEST(TextLines, SkipsBomAndAcceptsLfCrlfAndCr) {
  EXPECT_EQ(all_lines("\xEF\xBB\xBF"
                      "a\nb\r\nc\rd"),
            (std::vector<std::string>{"a", "b", "c", "d"}));
  EXPECT_EQ(all_lines("a\n\nb\n"), (std::vector<std::string>{"a", "", "b"}));
  EXPECT_TRUE(all_lines("").empty());
}

TEST(TextLines, LineNumbersCountEveryLineEnding) {
  LineReader r("x\r\n\r\n  \ny\rz", "f.txt");
  Line line;
  ASSERT_TRUE(r.next_nonblank(line));
  EXPECT_EQ(line.number, 1);
  ASSERT_TRUE(r.next_nonblank(line));
  EXPECT_EQ(line.text, "y");
  EXPECT_EQ(line.number, 4);
  ASSERT_TRUE(r.next_nonblank(line));
  EXPECT_EQ(line.number, 5);
  EXPECT_FALSE(r.next_nonblank(line));
}

TEST(TextLines, RejectsInvalidUtf8WithLineAndEscapedBytes) {
  LineReader r("ok\nb\xC3\x28x\n", "f.txt");
  Line line;
  ASSERT_TRUE(r.next(line));
  EXPECT_INPUT_ERROR(r.next(line), "f.txt", 2, "invalid UTF-8");
  LineReader surrogate("\xED\xA0\x80", "f.txt");
  EXPECT_INPUT_ERROR(surrogate.next(line), "f.txt", 1, "\\xED");
  LineReader overlong("\xC0\xAF", "f.txt");
  EXPECT_INPUT_ERROR(overlong.next(line), "f.txt", 1, "invalid UTF-8");
  LineReader fine("\xC2\xB5T \xE2\x82\xAC \xF0\x9F\x98\x80", "f.txt");  // µT, euro sign, emoji
  EXPECT_TRUE(fine.next(line));
}

TEST(TextLines, Utf16WithOrWithoutByteOrderMarkIsReadAsUtf8) {
  // UTF-16 was read as Latin-1: every other byte a NUL, so no reader found its header.
  const std::string utf8 = "Frame#\tTime\tKn\xC3\xB6" "chel\r\n1\t0.5\n";
  for (const bool big_endian : {false, true})
    for (const bool bom : {true, false}) {
      std::string storage;
      bool latin1 = true;
      const std::string utf16 = testing::to_utf16(utf8, big_endian, bom);
      EXPECT_EQ(utf8_text(utf16, storage, latin1, "f.txt"), utf8) << big_endian << bom;
      EXPECT_FALSE(latin1);
    }
  std::string storage;
  bool latin1 = false;
  EXPECT_EQ(utf8_text(utf8, storage, latin1, "f.txt"), utf8);  // UTF-8 as it is
  // A surrogate pair (U+1F600) and the damaged forms.
  EXPECT_EQ(utf16_to_utf8(std::string("\x3D\xD8\x00\xDE", 4), Utf16::little_endian, "f.txt"), "\xF0\x9F\x98\x80");
  EXPECT_INPUT_ERROR(utf8_text(testing::to_utf16("a\nb\n") + "\x3D\xD8" + "c", storage, latin1, "f.txt"), "f.txt", 3,
                     "unpaired surrogate 0xD83D");
  EXPECT_INPUT_ERROR(utf8_text(testing::to_utf16("a\nb") + "x", storage, latin1, "f.txt"), "f.txt", 2,
                     "odd number of bytes");
}

TEST(TextLines, CapsLineLength) {
  const std::string text = "a\n" + std::string(kMaxLineBytes + 1, 'x');
  LineReader r(text, "f.txt");
  Line line;
  ASSERT_TRUE(r.next(line));
  EXPECT_INPUT_ERROR(r.next(line), "f.txt", 2, "longer than");
}

TEST(TextLines, CapsColumnCount) {
  std::vector<std::string_view> fields;
  const std::string wide(kMaxColumns, ',');  // kMaxColumns + 1 fields
  EXPECT_INPUT_ERROR(split_fields(wide, Delimiter::comma, fields, "f.txt", 7), "f.txt", 7, "more than 10000 fields");
  const std::string ok(kMaxColumns - 1, ',');
  split_fields(ok, Delimiter::comma, fields, "f.txt", 7);
  EXPECT_EQ(fields.size(), kMaxColumns);
}

TEST(TextLines, DetectsDelimitersAndSplits) {
  EXPECT_EQ(detect_delimiter("a\tb,c"), Delimiter::tab);
  EXPECT_EQ(detect_delimiter("a,b;c"), Delimiter::comma);
  EXPECT_EQ(detect_delimiter("a;b"), Delimiter::semicolon);
  EXPECT_EQ(detect_delimiter("a  b"), Delimiter::whitespace);
  std::vector<std::string_view> f;
  split_fields("a,,b,", Delimiter::comma, f, "f", 1);
  EXPECT_EQ(f, (std::vector<std::string_view>{"a", "", "b", ""}));
  split_fields("  a \t b  ", Delimiter::whitespace, f, "f", 1);
  EXPECT_EQ(f, (std::vector<std::string_view>{"a", "b"}));
  split_fields("a\t\t", Delimiter::tab, f, "f", 1);
  EXPECT_EQ(f.size(), 3u);
}

TEST(TextLines, ParsesNumbersGapsAndRefusesInfinities) {
  EXPECT_DOUBLE_EQ(parse_number(" +1.5e3 ", "f", 3, "Acc_X", false), 1500.0);
  EXPECT_DOUBLE_EQ(parse_number("-0.25", "f", 3, "Acc_X", false), -0.25);
  EXPECT_TRUE(std::isnan(parse_number("", "f", 3, "Acc_X", true)));
  EXPECT_TRUE(std::isnan(parse_number("NaN", "f", 3, "Acc_X", true)));
  EXPECT_TRUE(std::isnan(parse_number("-nan", "f", 3, "Acc_X", true)));
  EXPECT_INPUT_ERROR(parse_number("inf", "f", 3, "Acc_X", true), "f", 3, "column 'Acc_X': expected a finite number");
  EXPECT_INPUT_ERROR(parse_number("-Infinity", "f", 3, "Acc_X", true), "f", 3, "finite");
  EXPECT_INPUT_ERROR(parse_number("1e400", "f", 3, "Acc_Y", true), "f", 3, "column 'Acc_Y': number out of range");
  EXPECT_INPUT_ERROR(parse_number("1.5x", "f", 3, "Acc_Z", true), "f", 3, "expected a number, found '1.5x'");
  EXPECT_INPUT_ERROR(parse_number("++1", "f", 3, "Acc_Z", true), "f", 3, "expected a number");
  EXPECT_INPUT_ERROR(parse_number("", "f", 4, "Time", false), "f", 4, "empty field");
  EXPECT_INPUT_ERROR(parse_number("nan", "f", 4, "Time", false), "f", 4, "NaN");
}

// redteam-imu: both threw "expected a number" / "number out of range" before.
TEST(TextLines, OldMicrosoftNaNAndInfinitySpellings) {
  for (const char* nan : {"1.#QNAN", "-1.#QNAN", "-1.#IND", "1.#IND00", "1.#QNAN0"})
    EXPECT_TRUE(std::isnan(parse_number(nan, "f", 3, "Acc_X", true))) << nan;
  EXPECT_INPUT_ERROR(parse_number("1.#INF", "f", 3, "Acc_X", true), "f", 3, "expected a finite number");
  EXPECT_INPUT_ERROR(parse_number("-1.#IND", "f", 3, "Time", false), "f", 3, "NaN");
  EXPECT_INPUT_ERROR(parse_number("1.#QNANx", "f", 3, "Acc_X", true), "f", 3, "expected a number");
}

TEST(TextLines, UnderflowIsZeroOverflowIsOutOfRange) {
  EXPECT_EQ(parse_number("4.9e-400", "f", 3, "Fx", false), 0.0);
  EXPECT_TRUE(std::signbit(parse_number("-1e-400", "f", 3, "Fx", false)));
  EXPECT_INPUT_ERROR(parse_number("1e400", "f", 3, "Fx", true), "f", 3, "out of range");
  EXPECT_INPUT_ERROR(parse_number("-1.5e+400", "f", 3, "Fx", true), "f", 3, "out of range");
}

TEST(TextLines, EscapesControlBytesInMessages) {
  EXPECT_EQ(escaped("a\x01\x1b[2Jb"), "a\\x01\\x1B[2Jb");
  EXPECT_EQ(escaped(std::string(50, 'x'), 4), "xxxx...");
  EXPECT_INPUT_ERROR(parse_number("1\x07", "f", 2, "c\x1b", true), "f", 2,
                     "column 'c\\x1B': expected a number, found '1\\x07'");
}

}  // namespace
}  // namespace imualign::text
