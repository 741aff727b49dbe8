#pragma once
// Numeric CSV tables: one header line of column names, then one row of numbers per line.
// The reader parses the whole file in one pass with std::from_chars (no allocation per cell) and reports
// every problem as InputError(file, 1-based line, what was expected).
#include <cstddef>
#include <filesystem>
#include <functional>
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

struct CsvTable {
  std::string file;                 ///< file name as used in error messages
  std::vector<std::string> header;  ///< column names, trimmed
  std::size_t rows = 0;             ///< data rows
  std::vector<double> values;       ///< rows x header.size(), row-major; NaN for gaps and ignored columns

  std::size_t cols() const { return header.size(); }
  double at(std::size_t row, std::size_t col) const { return values[row * header.size() + col]; }
  /// Index of a column by name, or -1.
  int column(std::string_view name) const;
  /// 1-based line number of a data row (the header is line 1; blank lines are not allowed between rows).
  static long line_of_row(std::size_t row) { return static_cast<long>(row) + 2; }
};

/// Parses CSV text. `file` names the source in error messages. Accepts LF or CRLF line ends, a UTF-8 byte-order
/// mark, spaces around fields, and blank lines at the end only.
CsvTable parse_csv(std::string_view text, const std::string& file, const CsvHeaderPlan& plan);

/// Reads a whole file and parses it; `display_name` (default: the path) names it in error messages.
/// Throws InputError when the file cannot be read.
CsvTable read_csv(const std::filesystem::path& path, const CsvHeaderPlan& plan, const std::string& display_name = {});

}  // namespace imualign
