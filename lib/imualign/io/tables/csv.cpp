#include "imualign/io/tables/csv.h"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <system_error>

#include "imualign/core/error.h"
#include "imualign/core/text.h"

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
  require_utf8(text, file);

  const std::size_t header_end = std::min(text.find('\n'), text.size());
  if (header_end > kMaxCsvLineBytes)
    throw InputError(
        file, 1,
        fmt::format("header line is {} bytes, more than the {} bytes a line may have", header_end, kMaxCsvLineBytes));
  const std::string_view header_line = trim(text.substr(0, header_end));
  if (header_line.empty()) throw InputError(file, 1, "empty header line: expected comma-separated column names");
  // Counted before splitting, so that a huge header costs nothing per column.
  const auto header_columns = static_cast<std::size_t>(std::count(header_line.begin(), header_line.end(), ',')) + 1;
  if (header_columns > kMaxCsvColumns)
    throw InputError(
        file, 1,
        fmt::format("header has {} columns, more than the {} a table may have", header_columns, kMaxCsvColumns));
  table.header = split_header(header_line);
  const std::vector<CsvColumn> kinds = plan(table.header);
  require(kinds.size() == table.header.size(), "CSV header plan must give one entry per column");
  const std::size_t cols = table.header.size();
  table.slot.assign(cols, -1);
  for (std::size_t c = 0; c < cols; ++c)
    if (kinds[c] != CsvColumn::ignore) table.slot[c] = static_cast<int>(table.stored++);
  const std::size_t stored = table.stored;

  const char* p = text.data() + std::min(header_end + 1, text.size());
  const char* const end = text.data() + text.size();
  // Rows are estimated at 8 bytes per column (real tables print 10+ characters per number), so the reservation
  // is at most the file's size in bytes whatever its line count; shorter rows just grow the vector.
  const auto newlines = static_cast<std::size_t>(std::count(p, end, '\n')) + 1;
  table.values.reserve((std::min(newlines, static_cast<std::size_t>(end - p) / (8 * cols)) + 1) * stored);

  std::size_t row = 0;
  long line = 2;
  long first_blank_line = 0;  // a blank line seen; valid only if nothing but blank lines follows
  for (; p < end; ++line) {
    const char* eol = static_cast<const char*>(std::memchr(p, '\n', static_cast<std::size_t>(end - p)));
    if (eol == nullptr) eol = end;
    if (static_cast<std::size_t>(eol - p) > kMaxCsvLineBytes)
      throw InputError(file, line, fmt::format("line is more than the {} bytes a line may have", kMaxCsvLineBytes));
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

    table.values.resize(table.values.size() + stored);
    double* out = table.values.data() + row * stored;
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
      if (kind != CsvColumn::ignore) {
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
        out[table.slot[c]] = value;
      }
      field = field_end + 1;
    }
    ++row;
    p = eol + 1;
  }
  table.rows = row;
  return table;
}

std::string csv_field(std::string_view text) {
  const bool needs_quotes =
      text.find_first_of(",\"\r\n") != std::string_view::npos ||
      (!text.empty() && (text.front() == ' ' || text.front() == '\t' || text.back() == ' ' || text.back() == '\t'));
  if (!needs_quotes) return std::string(text);
  std::string quoted = "\"";
  for (char c : text) {
    if (c == '"') quoted += '"';
    quoted += c;
  }
  return quoted + '"';
}

std::vector<std::string> read_csv_record(std::string_view text, std::size_t& pos, long& line, const std::string& file) {
  const auto blank = [](char c) { return c == ' ' || c == '\t'; };
  const long first_line = line;
  std::vector<std::string> fields;
  while (true) {
    while (pos < text.size() && blank(text[pos])) ++pos;
    std::string field;
    if (pos < text.size() && text[pos] == '"') {
      const long quote_line = line;
      ++pos;
      while (true) {
        if (pos >= text.size())
          throw InputError(file, quote_line, "unterminated quoted field: a '\"' opens it and none closes it");
        const char c = text[pos++];
        if (c == '"') {
          if (pos < text.size() && text[pos] == '"') {
            field += '"';
            ++pos;
          } else {
            break;
          }
        } else {
          if (c == '\n') ++line;
          field += c;
        }
      }
      while (pos < text.size() && (blank(text[pos]) || text[pos] == '\r')) ++pos;
      if (pos < text.size() && text[pos] != ',' && text[pos] != '\n')
        throw InputError(file, line,
                         fmt::format("text after the closing quote of a quoted field (record of line {})", first_line));
    } else {
      const std::size_t start = pos;
      while (pos < text.size() && text[pos] != ',' && text[pos] != '\n') ++pos;
      std::string_view raw = text.substr(start, pos - start);
      while (!raw.empty() && (blank(raw.back()) || raw.back() == '\r')) raw.remove_suffix(1);
      field.assign(raw);
    }
    fields.push_back(std::move(field));
    if (pos >= text.size()) break;
    if (text[pos] == '\n') {
      ++pos;
      ++line;
      break;
    }
    ++pos;  // the comma
  }
  return fields;
}

CsvTable read_csv(const std::filesystem::path& path, const CsvHeaderPlan& plan, const std::string& display_name) {
  const std::string name = display_name.empty() ? path.string() : display_name;
  const FileBytes text = read_file_bytes(path, name);
  return parse_csv(text.view(), name, plan);
}

}  // namespace imualign
