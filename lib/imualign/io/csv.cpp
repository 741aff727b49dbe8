#include "imualign/io/csv.h"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <system_error>

#include "imualign/core/error.h"

namespace imualign {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r'; }

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_blank(s.back())) s.remove_suffix(1);
  return s;
}

/// Shortened copy of a field for an error message.
std::string shown(std::string_view field) {
  constexpr std::size_t kMaxShown = 40;
  if (field.size() <= kMaxShown) return std::string(field);
  return std::string(field.substr(0, kMaxShown)) + "...";
}

std::vector<std::string> split_header(std::string_view line) {
  std::vector<std::string> names;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    names.emplace_back(trim(line.substr(start, comma == std::string_view::npos ? line.npos : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return names;
}

}  // namespace

int CsvTable::column(std::string_view name) const {
  for (std::size_t i = 0; i < header.size(); ++i)
    if (header[i] == name) return static_cast<int>(i);
  return -1;
}

CsvTable parse_csv(std::string_view text, const std::string& file, const CsvHeaderPlan& plan) {
  CsvTable table;
  table.file = file;
  if (text.size() >= 3 && text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);

  const std::size_t header_end = std::min(text.find('\n'), text.size());
  const std::string_view header_line = trim(text.substr(0, header_end));
  if (header_line.empty()) throw InputError(file, 1, "empty header line: expected comma-separated column names");
  table.header = split_header(header_line);
  const std::vector<CsvColumn> kinds = plan(table.header);
  require(kinds.size() == table.header.size(), "CSV header plan must give one entry per column");
  const std::size_t cols = table.header.size();

  const char* p = text.data() + std::min(header_end + 1, text.size());
  const char* const end = text.data() + text.size();
  // A data row takes at least `cols` bytes (cols - 1 commas and a line end or a character), so the file's size
  // bounds the table as well as its line count does: a wide header over many short lines cannot ask for more
  // cells than there are bytes.
  const auto remaining = static_cast<std::size_t>(end - p);
  const std::size_t row_estimate =
      std::min(static_cast<std::size_t>(std::count(p, end, '\n')) + 1, remaining / cols + 1);
  table.values.resize(row_estimate * cols);

  std::size_t row = 0;
  long line = 2;
  long first_blank_line = 0;  // a blank line seen; valid only if nothing but blank lines follows
  for (; p < end; ++line) {
    const char* eol = static_cast<const char*>(std::memchr(p, '\n', static_cast<std::size_t>(end - p)));
    if (eol == nullptr) eol = end;
    const char* line_end = eol;
    while (line_end > p && is_blank(line_end[-1])) --line_end;
    const char* q = p;
    while (q < line_end && is_blank(*q)) ++q;
    if (q == line_end) {
      if (first_blank_line == 0) first_blank_line = line;
      p = eol + 1;
      continue;
    }
    if (first_blank_line != 0)
      throw InputError(file, first_blank_line, "blank line between data rows: expected one row of numbers per line");

    double* out = table.values.data() + row * cols;
    const char* field = p;
    for (std::size_t c = 0; c < cols; ++c) {
      const char* field_end =
          static_cast<const char*>(std::memchr(field, ',', static_cast<std::size_t>(line_end - field)));
      const bool last = c + 1 == cols;
      if (field_end == nullptr) {
        if (!last)
          throw InputError(file, line,
                           fmt::format("expected {} comma-separated fields (as in the header), found {}", cols, c + 1));
        field_end = line_end;
      } else if (last) {
        const auto found = cols + static_cast<std::size_t>(std::count(field_end, line_end, ','));
        throw InputError(file, line,
                         fmt::format("expected {} comma-separated fields (as in the header), found {}", cols, found));
      }

      const CsvColumn kind = kinds[c];
      if (kind == CsvColumn::ignore) {
        out[c] = kNaN;
      } else {
        const char* b = field;
        const char* e = field_end;
        while (b < e && is_blank(*b)) ++b;
        while (e > b && is_blank(e[-1])) --e;
        double value = kNaN;
        bool gap = b == e;
        if (!gap) {
          const char* start = (*b == '+' && e - b > 1 && b[1] != '-' && b[1] != '+') ? b + 1 : b;
          const auto [ptr, ec] = std::from_chars(start, e, value);
          if (ec == std::errc::result_out_of_range)
            throw InputError(file, line,
                             fmt::format("column '{}': number out of range: '{}'", table.header[c],
                                         shown(std::string_view(b, static_cast<std::size_t>(e - b)))));
          if (ec != std::errc() || ptr != e)
            throw InputError(file, line,
                             fmt::format("column '{}': expected a number, found '{}'", table.header[c],
                                         shown(std::string_view(b, static_cast<std::size_t>(e - b)))));
          if (std::isnan(value)) gap = true;
          else if (std::isinf(value))
            throw InputError(file, line,
                             fmt::format("column '{}': expected a finite number, found '{}'", table.header[c],
                                         shown(std::string_view(b, static_cast<std::size_t>(e - b)))));
        }
        if (gap) {
          if (kind != CsvColumn::number_or_gap)
            throw InputError(file, line,
                             fmt::format("column '{}': expected a number, found {} (gaps are not allowed in this column)",
                                         table.header[c], b == e ? "an empty field" : "NaN"));
          value = kNaN;
        }
        out[c] = value;
      }
      field = field_end + 1;
    }
    ++row;
    p = eol + 1;
  }
  table.rows = row;
  table.values.resize(row * cols);
  return table;
}

CsvTable read_csv(const std::filesystem::path& path, const CsvHeaderPlan& plan, const std::string& display_name) {
  const std::string name = display_name.empty() ? path.string() : display_name;
  const std::string text = read_text_file(path, name);
  return parse_csv(text, name, plan);
}

}  // namespace imualign
