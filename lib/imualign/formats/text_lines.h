#pragma once
// Line and field handling shared by the text readers (Xsens, APDM, TRC, STO): a UTF-8 BOM is skipped, LF, CRLF and
// lone CR all end a line, lines and column counts are capped, invalid UTF-8 is refused with file:line, and numbers
// are parsed with std::from_chars (finite only; NaN or an empty field is a gap where the caller allows one).
// Lines are views into the caller's text: nothing is copied per line.
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace imualign::text {

/// Longest accepted line (1 MiB): the widest real export seen (APDM, 6 sensors x 14 numbers) is under 2 kB a line;
/// the cap only stops a binary or corrupt file from being split into one gigantic "line".
inline constexpr std::size_t kMaxLineBytes = std::size_t{1} << 20;
/// Most fields accepted on a line (10,000): 1,000 markers x 3 coordinates plus time columns fit.
inline constexpr std::size_t kMaxColumns = 10000;

/// ASCII case-insensitive equality (header names, units and keywords of the text formats; locale-independent).
bool iequals(std::string_view a, std::string_view b);

struct Line {
  std::string_view text;  ///< without its line ending
  long number = 0;        ///< 1-based line number in the file
};

/// The text of a file as UTF-8: `text` itself when it is valid UTF-8; UTF-16 (see utf16_byte_order) transcoded into
/// `storage`; else its bytes read as ISO 8859-1 (Latin-1, the code page of the Windows exports of the field)
/// re-encoded into `storage`, and `converted` set (the reader then warns with kNotUtf8Warning). Numbers are ASCII
/// either way; only names and comments change. Throws InputError(file, line) on UTF-16 that is cut inside a
/// character or holds an unpaired surrogate.
std::string_view utf8_text(std::string_view text, std::string& storage, bool& converted, const std::string& file);
inline constexpr const char* kNotUtf8Warning = "the file is not UTF-8: its names were read as ISO 8859-1 (Latin-1)";

enum class Utf16 { none, little_endian, big_endian };
/// UTF-16 as Windows tools write it ("Unicode text" in Excel, PowerShell redirection): a byte-order mark FF FE or
/// FE FF, or none and an ASCII first character, whose other byte is then NUL ("P\0a\0..." or "\0P\0a...").
Utf16 utf16_byte_order(std::string_view text);
/// UTF-16 text (without or with its byte-order mark) as UTF-8. Throws InputError(file, line) as utf8_text.
std::string utf16_to_utf8(std::string_view text, Utf16 order, const std::string& file);

/// Iterates over the lines of `text`; checks each line's length and UTF-8 validity as it is reached.
class LineReader {
 public:
  LineReader(std::string_view text, std::string file);

  /// The next line, or false at the end of the text. Throws InputError(file, line) on a line over kMaxLineBytes or
  /// invalid UTF-8.
  bool next(Line& line);
  /// Like next() but skips lines that are empty or only blanks.
  bool next_nonblank(Line& line);
  /// The line number of the last line returned (0 before the first).
  long line_number() const { return line_; }
  const std::string& file() const { return file_; }

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  long line_ = 0;
  std::string file_;
};

/// `space` is one space per separator (empty fields kept); `whitespace` is runs of blanks (no empty fields).
enum class Delimiter { tab, comma, semicolon, space, whitespace };

/// Guesses the field delimiter of a header line: tab, else comma, else semicolon, else runs of spaces.
Delimiter detect_delimiter(std::string_view header_line);
/// "tab", "comma", "semicolon", "whitespace".
const char* delimiter_name(Delimiter delimiter);

/// Splits `line` into fields (not trimmed). With `whitespace`, runs of spaces and tabs separate fields and leading or
/// trailing runs give no empty field; with the others every delimiter separates, so "a,,b," has four fields.
/// Throws InputError(file, line_number) when there are more than kMaxColumns fields.
void split_fields(std::string_view line, Delimiter delimiter, std::vector<std::string_view>& fields,
                  const std::string& file, long line_number);

bool is_blank(char c);
std::string_view trim(std::string_view s);
/// True when `s` is empty or blanks only.
bool is_blank_line(std::string_view s);

/// A field for an error message: control and non-ASCII bytes as \xNN, cut to `max_chars` with "...".
std::string escaped(std::string_view s, std::size_t max_chars = 40);

/// Parses a trimmed field as a finite number. Returns false (with `value` unchanged) when it is not a number at all;
/// sets `value` to NaN for "NaN"/"nan"/"-nan"; `out_of_range` / `infinite` flag the cases the caller reports.
struct NumberParse {
  bool ok = false;  ///< a number (possibly NaN) was read and filled the whole field
  bool out_of_range = false;
  bool infinite = false;
  double value = 0.0;
};
NumberParse try_parse_number(std::string_view field);

/// A required or optional number in column `column`: trims the field; empty or NaN gives NaN when `gap_allowed`,
/// else throws. inf, out-of-range and non-numbers throw InputError(file, line, "column '<column>': ...").
/// With `decimal_comma` (semicolon-separated exports from a comma-decimal locale) one ',' is read as '.'.
double parse_number(std::string_view field, const std::string& file, long line, std::string_view column,
                    bool gap_allowed, bool decimal_comma = false);

/// Joins names for messages: "a, b, c" (at most `max_names`, then ", ...").
std::string join_names(const std::vector<std::string>& names, std::size_t max_names = 50);

}  // namespace imualign::text
