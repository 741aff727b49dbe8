#include "imualign/core/text.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "imualign/core/error.h"

namespace imualign {
namespace {

using ::testing::HasSubstr;
constexpr std::size_t npos = std::string_view::npos;

TEST(Utf8, ValidTextHasNoInvalidByte) {
  EXPECT_EQ(find_invalid_utf8(""), npos);
  EXPECT_EQ(find_invalid_utf8("plain ASCII, longer than eight bytes"), npos);
  EXPECT_EQ(find_invalid_utf8("Kn\xC3\xA9"
                              "e \xE2\x82\xAC \xF0\x9F\xA6\xB5"),
            npos);  // é, €, U+1F9B5
  EXPECT_EQ(find_invalid_utf8("\xEF\xBB\xBF"
                              "bom"),
            npos);
  EXPECT_EQ(find_invalid_utf8("\xF4\x8F\xBF\xBF"), npos);  // U+10FFFF, the last code point
}

TEST(Utf8, AppendEncodesOneToFourBytes) {
  std::string out;
  for (const char32_t cp : {U'A', U'\u00E9', U'\u20AC', U'\U0001F600', U'\U0010FFFF'}) append_utf8(out, cp);
  EXPECT_EQ(out, "A\xC3\xA9\xE2\x82\xAC\xF0\x9F\x98\x80\xF4\x8F\xBF\xBF");
  EXPECT_EQ(find_invalid_utf8(out), std::string::npos);
  EXPECT_EQ(latin1_to_utf8("caf\xE9"), "caf\xC3\xA9");
}

TEST(Utf8, FindsTheFirstInvalidByte) {
  EXPECT_EQ(find_invalid_utf8("abc\xFF"), 3u);
  EXPECT_EQ(find_invalid_utf8("0123456789\x80"), 10u);   // lone continuation byte after the fast path
  EXPECT_EQ(find_invalid_utf8("a\xC0\xAF"), 1u);         // overlong '/'
  EXPECT_EQ(find_invalid_utf8("a\xE0\x80\xAF"), 1u);     // overlong 3-byte form
  EXPECT_EQ(find_invalid_utf8("\xED\xA0\x80"), 0u);      // surrogate U+D800
  EXPECT_EQ(find_invalid_utf8("\xF4\x90\x80\x80"), 0u);  // above U+10FFFF
  EXPECT_EQ(find_invalid_utf8("ok \xE2\x82"), 3u);       // truncated sequence at the end
  EXPECT_EQ(find_invalid_utf8("\xC3\xA9\xC3(x"), 2u);    // second byte not a continuation
}

TEST(Utf8, RequireNamesFileAndLine) {
  const std::string text = "line one\nline two\nbad \xFE here\n";
  EXPECT_EQ(line_of_offset(text, 0), 1);
  EXPECT_EQ(line_of_offset(text, 9), 2);
  try {
    require_utf8(text, "f.yaml");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "f.yaml");
    EXPECT_EQ(e.line(), 3);
    EXPECT_THAT(e.message(), HasSubstr("invalid UTF-8 byte 0xFE"));
  }
  EXPECT_NO_THROW(require_utf8("fine\n", "f.yaml"));
}

TEST(EscapeForTerminal, EscapesControlsAndInvalidBytesKeepsUtf8) {
  EXPECT_EQ(escape_for_terminal("plain: text, 'quoted'"), "plain: text, 'quoted'");
  EXPECT_EQ(escape_for_terminal("Kn\xC3\xA9"
                                "e \xE2\x82\xAC"),
            "Kn\xC3\xA9"
            "e \xE2\x82\xAC");
  EXPECT_EQ(escape_for_terminal("a\x1B[31mred"), "a\\x1B[31mred");
  EXPECT_EQ(escape_for_terminal("x\ny\rz\tw"), "x\\x0Ay\\x0Dz\\x09w");
  EXPECT_EQ(escape_for_terminal(std::string("nul\0end", 7)), "nul\\x00end");
  EXPECT_EQ(escape_for_terminal("del\x7F"), "del\\x7F");
  EXPECT_EQ(escape_for_terminal("bad\xFF\xC3"), "bad\\xFF\\xC3");
  // A literal backslash-x in the text is doubled so it cannot be mistaken for an escape.
  EXPECT_EQ(escape_for_terminal("C:\\x41"), "C:\\\\x41");
  EXPECT_EQ(escape_for_terminal("a\\b"), "a\\b");
  // The result never holds a control byte or invalid UTF-8.
  std::string all;
  for (int c = 0; c < 256; ++c) all += static_cast<char>(c);
  const std::string escaped = escape_for_terminal(all);
  EXPECT_EQ(find_invalid_utf8(escaped), npos);
  for (char c : escaped) EXPECT_FALSE(is_control(static_cast<unsigned char>(c)));
}

TEST(Identifier, RestrictsWhatBecomesFileContent) {
  EXPECT_EQ(identifier_problem("T01"), "");
  EXPECT_EQ(identifier_problem("knee, left \"A\""), "");  // commas and quotes are quoted by the CSV writers
  EXPECT_EQ(identifier_problem("Kn\xC3\xA9"
                               "e"),
            "");
  EXPECT_THAT(identifier_problem(""), HasSubstr("empty"));
  EXPECT_THAT(identifier_problem("a\nb"), HasSubstr("control character 0x0A"));
  EXPECT_THAT(identifier_problem("a\x7F"), HasSubstr("control character 0x7F"));
  EXPECT_THAT(identifier_problem("a\xFF"), HasSubstr("invalid UTF-8 byte 0xFF"));
  EXPECT_EQ(identifier_problem(std::string(kMaxIdentifierBytes, 'x')), "");
  EXPECT_THAT(identifier_problem(std::string(kMaxIdentifierBytes + 1, 'x')), HasSubstr("at most 128"));
}

}  // namespace
}  // namespace imualign
