#pragma once
// CSV in imualign: numeric input tables (one header line of column names, then one row of numbers per line), read
// in one pass with std::from_chars, every problem an InputError(file, 1-based line, what was expected); and the
// one RFC 4180 field writer and record reader that every text table (windows.csv, stats.csv, sweep.csv, ...) uses.
#include <cstddef>
#include <filesystem>
#include <functional>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "imualign/core/file_read.h"

namespace imualign {

/// How the reader treats one column.
enum class CsvColumn {
  ignore,         ///< not parsed; stored as NaN
  number,         ///< a finite number; an empty field or NaN is an error
  number_or_gap,  ///< a finite number, or a gap (empty field or NaN), stored as NaN
};

/// Decides, from the header, how each column is read; throws InputError (line 1) for an unacceptable header.
/// Returns one entry per header column.
using CsvHeaderPlan = std::function<std::vector<CsvColumn>(const std::vector<std::string>& header)>;

/// Widest header accepted (columns). Trial tables have tens of columns (time + 3 per marker); a cap keeps a
/// malformed or hostile header (say 100,000 columns) from costing memory per column before it is rejected.
inline constexpr std::size_t kMaxCsvColumns = 4096;
/// Longest line accepted (bytes): 4,096 numbers of ~25 characters fit in 100 KiB, so 1 MiB is generous.
inline constexpr std::size_t kMaxCsvLineBytes = std::size_t{1} << 20;

struct CsvTable {
  std::string file;                 ///< file name as used in error messages
  std::vector<std::string> header;  ///< column names, trimmed
  std::size_t rows = 0;             ///< data rows
  std::vector<int> slot;            ///< per header column: its index among the stored columns, or -1 (ignored)
  std::size_t stored = 0;           ///< columns stored (not ignored)
  std::vector<double> values;       ///< rows x stored, row-major; NaN for gaps

  std::size_t cols() const { return header.size(); }
  /// The value of a column in a row; NaN for an ignored column.
  double at(std::size_t row, std::size_t col) const {
    const int s = slot[col];
    return s < 0 ? std::numeric_limits<double>::quiet_NaN() : values[row * stored + static_cast<std::size_t>(s)];
  }
  /// Sets a stored value (a reader turning an implausible value into a gap); `col` must not be ignored.
  void set(std::size_t row, std::size_t col, double value) {
    values[row * stored + static_cast<std::size_t>(slot[col])] = value;
  }
  /// Index of a column by name, or -1.
  int column(std::string_view name) const;
  /// 1-based line number of a data row (the header is line 1; blank lines are not allowed between rows).
  static long line_of_row(std::size_t row) { return static_cast<long>(row) + 2; }
};

/// Parses CSV text. `file` names the source in error messages. Accepts LF or CRLF line ends, a UTF-8 byte-order
/// mark, spaces around fields, and blank lines at the end only. Rejects invalid UTF-8 anywhere, a header wider
/// than kMaxCsvColumns and a line longer than kMaxCsvLineBytes. Memory is rows x non-ignored columns.
CsvTable parse_csv(std::string_view text, const std::string& file, const CsvHeaderPlan& plan);

/// Reads a whole file and parses it; `display_name` (default: the path) names it in error messages.
/// Throws InputError when the file cannot be read.
CsvTable read_csv(const std::filesystem::path& path, const CsvHeaderPlan& plan, const std::string& display_name = {});

/// One text field of a CSV record per RFC 4180: in double quotes, with "" for a quote, when it holds a comma, a
/// double quote, CR or LF, or starts or ends with a space or tab (which readers trim from unquoted fields);
/// as is otherwise.
std::string csv_field(std::string_view text);

/// Reads the RFC 4180 record starting at text[pos] (fields quoted or not; a quoted field may hold commas, ""
/// and line breaks; spaces and tabs around a field and a CR before the line end are dropped) and advances `pos`
/// past its line end. `line` is the record's first line on entry and the next record's on return. Throws
/// InputError(file, line) for an unterminated quote or text after a closing quote.
std::vector<std::string> read_csv_record(std::string_view text, std::size_t& pos, long& line, const std::string& file);

}  // namespace imualign
