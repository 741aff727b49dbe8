#pragma once
// Text checks shared by every reader and by the CLI's error lines: UTF-8 validation (RFC 3629: no overlong forms,
// no surrogates, nothing above U+10FFFF) and escaping of bytes that must not reach a terminal.
#include <cstddef>
#include <string>
#include <string_view>

namespace imualign {

/// Offset of the first byte of `text` that does not start a valid UTF-8 sequence, or npos when all is valid.
std::size_t find_invalid_utf8(std::string_view text);

/// Appends code point `cp` (U+0000..U+10FFFF, not a surrogate: the caller's to ensure) to `out` as UTF-8, 1-4 bytes.
void append_utf8(std::string& out, char32_t cp);

/// `text` read as ISO 8859-1 (Latin-1: one byte, one character U+0000..U+00FF), re-encoded as UTF-8: how a reader
/// takes the names of a file that is not UTF-8 (old DOS and Windows writers used that code page).
std::string latin1_to_utf8(std::string_view text);

/// 1-based line of byte `offset`: 1 + the number of '\n' before it.
long line_of_offset(std::string_view text, std::size_t offset);

/// Throws InputError(file, line, "invalid UTF-8 byte 0xNN ...") at the first invalid byte of `text`;
/// `what` names the content ("text", "a header field") in the message.
void require_utf8(std::string_view text, const std::string& file, std::string_view what = "text");

/// True for the C0 controls U+0000..U+001F and DEL (U+007F).
constexpr bool is_control(unsigned char c) {
  return c < 0x20 || c == 0x7F;
}

/// `text` with every control byte and every byte of invalid UTF-8 written as `\xNN` (a backslash becomes `\\`
/// only when it would be ambiguous, i.e. before an 'x'); valid UTF-8 is kept as is. For text echoed to a terminal.
std::string escape_for_terminal(std::string_view text);

/// 'A'-'Z' to 'a'-'z', every other byte as is (the C locale's tolower, without depending on the locale).
constexpr char ascii_lower(char c) { return c >= 'A' && c <= 'Z' ? static_cast<char>(c - 'A' + 'a') : c; }
/// The string with ascii_lower applied to every byte.
std::string ascii_lower(std::string s);

/// Why `id` cannot be an identifier written into output files, or empty when it can: non-empty, valid UTF-8, no
/// control characters, at most kMaxIdentifierBytes bytes.
std::string identifier_problem(std::string_view id);

/// Longest trial id or study name (bytes): room for descriptive names, short enough for a table column.
inline constexpr std::size_t kMaxIdentifierBytes = 128;

}  // namespace imualign
