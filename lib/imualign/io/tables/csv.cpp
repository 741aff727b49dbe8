#include "imualign/io/tables/csv.h"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <system_error>

#include "imualign/core/error.h"
#include "imualign/core/text.h"
#include "imualign/core/numeric_constants.h"

namespace imualign {
namespace {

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

/// Exact powers of ten as doubles: 10^22 is the largest that a double holds exactly.
constexpr double kExactPow10[] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
                                  1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

/// Clinger's fast path (Clinger 1990, "How to read floating point numbers accurately", Sec. 3): a decimal
/// [-]ddd[.ddd][e[+-]dd] whose digits form an integer w <= 2^53 and whose exponent e10 lies within +-22 is
/// w * 10^e10 or w / 10^-e10, one correctly rounded IEEE operation on two exact doubles, so the double is the one
/// std::from_chars gives. scan_decimal_fast reads such a number from p and returns where it ends (e, or the first
/// character after it); it returns nullptr, leaving the field to std::from_chars, for any other form or size (more
/// digits, larger exponents, "inf", "nan", ".5", "5.", a malformed exponent). parse_decimal_fast takes a whole field.
const char* scan_decimal_fast(const char* p, const char* const e, double& value) {
  const bool negative = p < e && *p == '-';
  if (negative) ++p;
  std::uint64_t w = 0;
  int digits = 0;       // significant digits in w (leading zeros not counted)
  int frac_digits = 0;  // digits after the point
  const char* const int_begin = p;
  for (; p < e && static_cast<unsigned>(*p - '0') < 10; ++p) {
    if (w == 0 && *p == '0') continue;
    if (++digits > 19) return nullptr;
    w = 10 * w + static_cast<unsigned>(*p - '0');
  }
  if (p == int_begin) return nullptr;  // no digit before the point
  if (p < e && *p == '.') {
    ++p;
    const char* const frac_begin = p;
    for (; p < e && static_cast<unsigned>(*p - '0') < 10; ++p) {
      ++frac_digits;
      if (w == 0 && *p == '0') continue;
      if (++digits > 19) return nullptr;
      w = 10 * w + static_cast<unsigned>(*p - '0');
    }
    if (p == frac_begin) return nullptr;  // no digit after the point
  }
  int exponent = 0;
  if (p < e && (*p == 'e' || *p == 'E')) {
    ++p;
    const bool negative_exponent = p < e && *p == '-';
    if (p < e && (*p == '-' || *p == '+')) ++p;
    const char* const exp_begin = p;
    for (; p < e && static_cast<unsigned>(*p - '0') < 10; ++p) {
      if (p - exp_begin >= 4) return nullptr;
      exponent = 10 * exponent + (*p - '0');
    }
    if (p == exp_begin) return nullptr;
    if (negative_exponent) exponent = -exponent;
  }
  if (w == 0) {
    value = negative ? -0.0 : 0.0;
    return p;
  }
  if (w > (std::uint64_t{1} << 53)) return nullptr;
  const int e10 = exponent - frac_digits;
  if (e10 < -22 || e10 > 22) return nullptr;
  const double m = static_cast<double>(w);
  const double v = e10 >= 0 ? m * kExactPow10[e10] : m / kExactPow10[-e10];
  value = negative ? -v : v;
  return p;
}

bool parse_decimal_fast(const char* p, const char* const e, double& value) {
  return scan_decimal_fast(p, e, value) == e;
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

namespace {

/// Reads the header line (without its line end, after any byte-order mark) into `table` and returns the plan's
/// column kinds.
std::vector<CsvColumn> parse_header(std::string_view header_raw, CsvTable& table, const std::string& file,
                                    const CsvHeaderPlan& plan) {
  if (header_raw.size() > kMaxCsvLineBytes)
    throw InputError(file, 1,
                     fmt::format("header line is {} bytes, more than the {} bytes a line may have", header_raw.size(),
                                 kMaxCsvLineBytes));
  const std::string_view header_line = trim(header_raw);
  if (header_line.empty()) throw InputError(file, 1, "empty header line: expected comma-separated column names");
  // Counted before splitting, so that a huge header costs nothing per column.
  const auto header_columns = static_cast<std::size_t>(std::count(header_line.begin(), header_line.end(), ',')) + 1;
  if (header_columns > kMaxCsvColumns)
    throw InputError(
        file, 1,
        fmt::format("header has {} columns, more than the {} a table may have", header_columns, kMaxCsvColumns));
  table.header = split_header(header_line);
  std::vector<CsvColumn> kinds = plan(table.header);
  require(kinds.size() == table.header.size(), "CSV header plan must give one entry per column");
  table.slot.assign(table.header.size(), -1);
  for (std::size_t c = 0; c < table.header.size(); ++c)
    if (kinds[c] != CsvColumn::ignore) table.slot[c] = static_cast<int>(table.stored++);
  return kinds;
}

/// The data rows after the header, fed as pieces of text that each end at a line end (the last piece may end
/// without one); the state (line number, a pending blank line) carries from piece to piece, so that pieces give
/// the table, and the errors, of the whole text.
class RowParser {
 public:
  RowParser(CsvTable& table, std::vector<CsvColumn> kinds, const std::string& file)
      : table_(table),
        kinds_(std::move(kinds)),
        file_(file),
        all_stored_(std::none_of(kinds_.begin(), kinds_.end(), [](CsvColumn k) { return k == CsvColumn::ignore; })) {}

  void parse(const char* p, const char* const end) {
    const std::size_t cols = table_.header.size();
    const std::size_t stored = table_.stored;
    for (; p < end; ++line_) {
      const char* eol = static_cast<const char*>(std::memchr(p, '\n', static_cast<std::size_t>(end - p)));
      if (eol == nullptr) eol = end;
      if (static_cast<std::size_t>(eol - p) > kMaxCsvLineBytes)
        throw InputError(file_, line_, fmt::format("line is more than the {} bytes a line may have", kMaxCsvLineBytes));
      const char* line_end = eol;
      while (line_end > p && is_blank(line_end[-1])) --line_end;
      const char* q = p;
      while (q < line_end && is_blank(*q)) ++q;
      if (q == line_end) {
        if (first_blank_line_ == 0) first_blank_line_ = line_;
        p = eol + 1;
        continue;
      }
      if (first_blank_line_ != 0)
        throw InputError(file_, first_blank_line_,
                         "blank line between data rows: expected one row of numbers per line");

      table_.values.resize(table_.values.size() + stored);
      double* out = table_.values.data() + row_ * stored;
      if (all_stored_ && parse_plain_row(p, line_end, cols, out)) {
        ++row_;
        p = eol + 1;
        continue;
      }
      const char* field = p;
      for (std::size_t c = 0; c < cols; ++c) {
        const char* field_end =
            static_cast<const char*>(std::memchr(field, ',', static_cast<std::size_t>(line_end - field)));
        const bool last = c + 1 == cols;
        if (field_end == nullptr) {
          if (!last)
            throw InputError(
                file_, line_,
                fmt::format("expected {} comma-separated fields (as in the header), found {}", cols, c + 1));
          field_end = line_end;
        } else if (last) {
          const auto found = cols + static_cast<std::size_t>(std::count(field_end, line_end, ','));
          throw InputError(file_, line_,
                           fmt::format("expected {} comma-separated fields (as in the header), found {}", cols, found));
        }

        const CsvColumn kind = kinds_[c];
        if (kind != CsvColumn::ignore) {
          const char* b = field;
          const char* e = field_end;
          while (b < e && is_blank(*b)) ++b;
          while (e > b && is_blank(e[-1])) --e;
          double value = kNaN;
          bool gap = b == e;
          if (!gap) {
            const char* start = (*b == '+' && e - b > 1 && b[1] != '-' && b[1] != '+') ? b + 1 : b;
            if (parse_decimal_fast(start, e, value)) {
              out[table_.slot[c]] = value;
              field = field_end + 1;
              continue;
            }
            const auto [ptr, ec] = std::from_chars(start, e, value);
            if (ec == std::errc::result_out_of_range)
              throw InputError(file_, line_,
                               fmt::format("column '{}': number out of range: '{}'", table_.header[c],
                                           shown(std::string_view(b, static_cast<std::size_t>(e - b)))));
            if (ec != std::errc() || ptr != e)
              throw InputError(file_, line_,
                               fmt::format("column '{}': expected a number, found '{}'", table_.header[c],
                                           shown(std::string_view(b, static_cast<std::size_t>(e - b)))));
            if (std::isnan(value)) gap = true;
            else if (std::isinf(value))
              throw InputError(file_, line_,
                               fmt::format("column '{}': expected a finite number, found '{}'", table_.header[c],
                                           shown(std::string_view(b, static_cast<std::size_t>(e - b)))));
          }
          if (gap) {
            if (kind != CsvColumn::number_or_gap)
              throw InputError(
                  file_, line_,
                  fmt::format("column '{}': expected a number, found {} (gaps are not allowed in this column)",
                              table_.header[c], b == e ? "an empty field" : "NaN"));
            value = kNaN;
          }
          out[table_.slot[c]] = value;
        }
        field = field_end + 1;
      }
      ++row_;
      p = eol + 1;
    }
    table_.rows = row_;
  }

 private:
  /// The common row, every field a plain number for scan_decimal_fast with no blanks around it, read in one scan
  /// into out[0..cols) (every column stored, so a column's slot is its index). Returns false, having stored what
  /// the general path then overwrites, for any other row: the general path gives its values or its error.
  static bool parse_plain_row(const char* p, const char* const line_end, std::size_t cols, double* out) {
    for (std::size_t c = 0; c < cols; ++c) {
      const char* q = scan_decimal_fast(p, line_end, out[c]);
      if (q == nullptr) return false;
      if (c + 1 == cols) return q == line_end;
      if (q == line_end || *q != ',') return false;
      p = q + 1;
    }
    return false;  // cols == 0 does not occur: a header has at least one column
  }

  CsvTable& table_;
  const std::vector<CsvColumn> kinds_;
  const std::string& file_;
  const bool all_stored_;  // no column ignored
  std::size_t row_ = 0;
  long line_ = 2;
  long first_blank_line_ = 0;  // a blank line seen; valid only if nothing but blank lines follows
};

constexpr std::string_view kUtf8Bom = "\xEF\xBB\xBF";

/// Bytes read from a file at a time by read_csv: larger than the longest line accepted, so that a piece always
/// holds a whole line; small enough that the text of a large file is never held whole (a one-hour trial's marker
/// file is ~60 MB).
constexpr std::size_t kCsvChunkBytes = std::size_t{4} << 20;
static_assert(kCsvChunkBytes > 2 * (kMaxCsvLineBytes + kUtf8Bom.size()));

/// read_csv in pieces of kCsvChunkBytes. Gives the table parse_csv gives on the whole text, or throws an InputError
/// for a file parse_csv would reject; that error's wording and line need not be parse_csv's, since read_csv then
/// reads the file whole and lets parse_csv report it (the first invalid UTF-8 byte anywhere, say, comes before a
/// bad number on an earlier line).
CsvTable read_csv_in_chunks(const std::filesystem::path& path, const CsvHeaderPlan& plan, const std::string& name) {
  FileChunks in(path, name);
  std::unique_ptr<char[]> buffer(new char[kCsvChunkBytes]);
  std::size_t used = 0;  // bytes in buffer
  bool eof = false;
  const auto fill = [&] {
    while (!eof && used < kCsvChunkBytes) {
      const std::size_t n = in.read(buffer.get() + used, kCsvChunkBytes - used);
      if (n == 0) eof = true;
      used += n;
    }
  };
  fill();
  std::string_view head(buffer.get(), used);
  std::size_t skip = head.substr(0, 3) == kUtf8Bom ? 3 : 0;
  const std::size_t header_nl = head.find('\n', skip);
  if (header_nl == std::string_view::npos && !eof)
    throw InputError(name, 1, "header line longer than a read piece");  // parse_csv reports it
  const std::size_t header_end = std::min(header_nl, used);
  require_utf8(head.substr(skip, header_end - skip), name);
  CsvTable table;
  table.file = name;
  RowParser rows(table, parse_header(head.substr(skip, header_end - skip), table, name, plan), name);
  // Rows reserved at 8 bytes per column, as parse_csv does: at most the file's size in bytes.
  const std::size_t cols = table.header.size();
  table.values.reserve((in.size() / (8 * cols) + 1) * table.stored);
  std::size_t pos = std::min(header_end + 1, used);
  while (true) {
    const std::string_view rest(buffer.get() + pos, used - pos);
    // Complete lines only, unless the file has ended.
    const std::size_t last_nl = rest.rfind('\n');
    const std::size_t take = eof ? rest.size() : (last_nl == std::string_view::npos ? 0 : last_nl + 1);
    if (take == 0 && !eof && rest.size() > kMaxCsvLineBytes)
      throw InputError(name, 0, "line longer than a read piece");  // parse_csv reports it
    require_utf8(rest.substr(0, take), name);
    rows.parse(rest.data(), rest.data() + take);
    pos += take;
    if (eof) break;
    std::memmove(buffer.get(), buffer.get() + pos, used - pos);
    used -= pos;
    pos = 0;
    fill();
  }
  return table;
}

}  // namespace

CsvTable parse_csv(std::string_view text, const std::string& file, const CsvHeaderPlan& plan) {
  CsvTable table;
  table.file = file;
  if (text.size() >= 3 && text.substr(0, 3) == kUtf8Bom) text.remove_prefix(3);
  require_utf8(text, file);

  const std::size_t header_end = std::min(text.find('\n'), text.size());
  RowParser rows(table, parse_header(text.substr(0, header_end), table, file, plan), file);
  const char* p = text.data() + std::min(header_end + 1, text.size());
  const char* const end = text.data() + text.size();
  // Rows are estimated at 8 bytes per column (real tables print 10+ characters per number), so the reservation
  // is at most the file's size in bytes whatever its line count; shorter rows just grow the vector.
  const std::size_t cols = table.header.size();
  const auto newlines = static_cast<std::size_t>(std::count(p, end, '\n')) + 1;
  table.values.reserve((std::min(newlines, static_cast<std::size_t>(end - p) / (8 * cols)) + 1) * table.stored);
  rows.parse(p, end);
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
  try {
    return read_csv_in_chunks(path, plan, name);
  } catch (const InputError&) {
    // A rejected file is read whole, so that its error is exactly parse_csv's (or read_file_bytes').
  }
  const FileBytes text = read_file_bytes(path, name);
  return parse_csv(text.view(), name, plan);
}

}  // namespace imualign
